"""Actuator bounds ``u_min ≤ u ≤ u_max`` (torques, or muscle forces that only pull)."""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError, ShapeError
from ..linalg import as_real
from ..robot import Robot, RobotState
from .base import Constraint, Rows


class TorqueBounds(Constraint):
    """``u_min ≤ u ≤ u_max``; defaults to the robot's limits (URDF effort limits ``|u| ≤ u_max``,
    or a shipped muscle arm's ``0 ≤ u ≤ f_max``).

    ``u_min=0`` gives muscles that only pull. Scalars broadcast to every actuator.
    """

    name = "torque bounds"

    def __init__(self, u_min=None, u_max=None) -> None:
        self._u_min, self._u_max = u_min, u_max

    def bind(self, robot: Robot) -> None:
        """Read the actuator limits (the robot's, or those given), one per actuator."""
        hi = robot.u_max if self._u_max is None else _per_actuator(self._u_max, robot.nu, "u_max")
        lo = robot.u_min if self._u_min is None else _per_actuator(self._u_min, robot.nu, "u_min")
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
            raise DefinitionError(f"torque bounds: need u_min <= u_max for every actuator, got {lo} and {hi}")
        unit = robot.actuator_unit
        self._rows = Rows(None, "identity", np.array(lo, float), np.array(hi, float),
                          [f"actuator {name!r} [{unit}]" for name in robot.actuator_names])

    def rows(self, state: RobotState) -> Rows:
        """The box ``u_min ≤ u ≤ u_max`` (N·m or N)."""
        return self._rows


def _per_actuator(value, nu: int, name: str) -> np.ndarray:
    """A scalar or an ``nu``-vector of bounds as ``nu`` values, or :class:`ShapeError`."""
    a = as_real(value, f"torque bounds: {name}")
    if a.ndim > 1 or a.size not in (1, nu):
        raise ShapeError(f"torque bounds: {name} must be a scalar or {nu} values (one per actuator), got shape {a.shape}")
    return np.broadcast_to(a.reshape(-1), (nu,))

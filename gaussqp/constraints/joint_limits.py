"""Joint position and velocity limits turned into acceleration bounds over a horizon."""

from __future__ import annotations

import numpy as np

from ..errors import ScenarioError
from ..robot import Robot, RobotState
from .base import Constraint, Rows


class JointLimits(Constraint):
    """Bounds on ``q̈`` that keep ``q`` and ``q̇`` inside their limits over ``horizon`` seconds.

    With constant acceleration over ``h``: ``q + h q̇ + ½ h² q̈ ∈ [q_min, q_max]`` and
    ``q̇ + h q̈ ∈ [−v_max, v_max]``, i.e. ``q̈ ≤ min(2(q_max − q − h q̇)/h², (v_max − q̇)/h)``
    and the mirror image below. Joints without finite limits are left free. Needs ``nq = nv``.
    """

    name = "joint limits"

    def __init__(self, horizon: float = 0.05, position: bool = True, velocity: bool = True) -> None:
        if not horizon > 0:
            raise ScenarioError(f"joint limits: horizon must be > 0 s, got {horizon}")
        self.horizon, self.position, self.velocity = float(horizon), position, velocity

    def bind(self, robot: Robot) -> None:
        if robot.nq != robot.nv:
            raise ScenarioError(f"joint limits need nq = nv; robot {robot.name!r} has {robot.nq} ≠ {robot.nv}")
        m = robot.model
        self._q_lo = np.where(m.lowerPositionLimit > -1e10, m.lowerPositionLimit, -np.inf)
        self._q_hi = np.where(m.upperPositionLimit < 1e10, m.upperPositionLimit, np.inf)
        self._v_max = np.where((m.velocityLimit > 0) & (m.velocityLimit < 1e10), m.velocityLimit, np.inf)
        self._labels = [f"acceleration of {name!r} [rad/s²] (joint limits, {self.horizon:g} s horizon)"
                        for name in robot.joint_names]

    def rows(self, state: RobotState) -> Rows:
        h, q, v = self.horizon, state.q, state.v
        hi = np.full(q.size, np.inf)
        lo = np.full(q.size, -np.inf)
        if self.position:
            hi = np.minimum(hi, 2.0 * (self._q_hi - q - h * v) / h**2)
            lo = np.maximum(lo, 2.0 * (self._q_lo - q - h * v) / h**2)
        if self.velocity:
            hi = np.minimum(hi, (self._v_max - v) / h)
            lo = np.maximum(lo, (-self._v_max - v) / h)
        return Rows("identity", None, lo, hi, self._labels)

"""Joint position and velocity limits turned into acceleration bounds over a horizon."""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError, ScenarioError
from ..linalg import as_scalar
from ..robot import Robot, RobotState
from .base import Constraint, Rows


class JointLimits(Constraint):
    """Bounds on ``q̈`` that keep ``q`` and ``q̇`` inside their limits over ``horizon`` seconds.

    With constant acceleration over ``h``: ``q + h q̇ + ½ h² q̈ ∈ [q_min, q_max]`` and
    ``q̇ + h q̈ ∈ [−v_max, v_max]``, i.e. ``q̈ ≤ min(2(q_max − q − h q̇)/h², (v_max − q̇)/h)``
    and the mirror image below. Joints without finite limits are left free. Needs ``nq = nv``.

    Recovery: a joint already past a position limit gets, on that side, the bound of a joint at
    the limit, ``q̈ ≤ −q̇/h`` (its outward velocity brought to zero over the horizon; it may move
    back in, and nothing forces it further out). Where the position and velocity bounds still
    contradict (a joint moving faster than its velocity limit towards a position limit), the row
    keeps the interval between the two demands. No row is ever empty, so a robot outside its
    limits always has an answer (``on_infeasible="relax"`` if its hard tasks ask otherwise).
    """

    name = "joint limits"

    def __init__(self, horizon: float = 0.05, position: bool = True, velocity: bool = True) -> None:
        self.horizon = as_scalar(horizon, "joint limits: horizon [s]", lo=0.0, lo_open=True)
        if not (isinstance(position, bool) and isinstance(velocity, bool)):
            raise DefinitionError(f"joint limits: position and velocity must be True or False, got {position!r}, "
                                  f"{velocity!r}")
        self.position, self.velocity = position, velocity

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
        with np.errstate(invalid="ignore"):  # inf − inf where a joint has no limit: no bound there
            if self.position:
                hi = np.where(q > self._q_hi, -v / h, 2.0 * (self._q_hi - q - h * v) / h**2)
                lo = np.where(q < self._q_lo, -v / h, 2.0 * (self._q_lo - q - h * v) / h**2)
                hi, lo = np.nan_to_num(hi, nan=np.inf), np.nan_to_num(lo, nan=-np.inf)
            if self.velocity:
                hi = np.minimum(hi, (self._v_max - v) / h)
                lo = np.maximum(lo, (-self._v_max - v) / h)
        return Rows("identity", None, np.minimum(lo, hi), np.maximum(lo, hi), self._labels)

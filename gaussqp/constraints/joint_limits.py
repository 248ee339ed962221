"""Joint position and velocity limits turned into acceleration bounds over a horizon."""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError
from ..linalg import as_scalar
from ..robot import Robot, RobotState
from .base import Constraint, Rows


class JointLimits(Constraint):
    """Bounds on ``q̈`` that keep ``q`` and ``q̇`` inside their limits over ``horizon`` seconds.

    With constant acceleration over ``h``: ``q + h q̇ + ½ h² q̈ ∈ [q_min, q_max]`` and
    ``q̇ + h q̈ ∈ [−v_max, v_max]``, i.e. ``q̈ ≤ min(2(q_max − q − h q̇)/h², (v_max − q̇)/h)``
    and the mirror image below. Joints without finite limits are left free. One row per
    one-degree-of-freedom joint (revolute, prismatic); a free-flyer or spherical joint is left out
    (a humanoid's base has no limits).

    Recovery: a joint already past a position limit gets, on that side, the bound of a joint at
    the limit, ``q̈ ≤ −q̇/h`` (its outward velocity brought to zero over the horizon; it may move
    back in, and nothing forces it further out). Where the position and velocity bounds still
    contradict (a joint moving faster than its velocity limit towards a position limit), the row
    keeps the interval between the two demands. No row is ever empty, so a robot outside its
    limits always has an answer (``on_infeasible="relax"`` if its hard tasks ask otherwise).
    """

    name = "joint limits"

    def __init__(self, horizon: float = 0.05, position: bool = True, velocity: bool = True) -> None:
        self.horizon = as_scalar(horizon, "joint limits: horizon [s]", lo=0.0, lo_open=True, hi=1e3)
        if not (isinstance(position, bool) and isinstance(velocity, bool)):
            raise DefinitionError(f"joint limits: position and velocity must be True or False, got {position!r}, "
                                  f"{velocity!r}")
        self.position, self.velocity = position, velocity

    def bind(self, robot: Robot) -> None:
        """Read the model's position and velocity limits (one row per 1-DOF joint)."""
        m = robot.model
        joints = [j for j in range(1, m.njoints) if m.nqs[j] == 1 and m.nvs[j] == 1]
        if not joints:
            raise DefinitionError(f"joint limits: robot {robot.name!r} has no one-degree-of-freedom joint")
        self._iq = np.array([m.idx_qs[j] for j in joints])
        self._iv = np.array([m.idx_vs[j] for j in joints])
        self._all = len(joints) == m.nv and np.array_equal(self._iv, np.arange(m.nv))
        lo, hi, vmax = m.lowerPositionLimit[self._iq], m.upperPositionLimit[self._iq], m.velocityLimit[self._iv]
        self._q_lo = np.where(lo > -1e10, lo, -np.inf)
        self._q_hi = np.where(hi < 1e10, hi, np.inf)
        self._v_max = np.where((vmax > 0) & (vmax < 1e10), vmax, np.inf)
        self._G = None if self._all else np.eye(m.nv)[self._iv]
        self._labels = [f"acceleration of {m.names[j]!r} [rad/s²] (joint limits, {self.horizon:g} s horizon)"
                        for j in joints]

    def rows(self, state: RobotState) -> Rows:
        """Acceleration bounds (rad/s² or m/s²) that stop each joint at its position limits within
        ``horizon`` and keep its speed within its velocity limit."""
        h = self.horizon
        q, v = (state.q, state.v) if self._all else (state.q[self._iq], state.v[self._iv])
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
        return Rows("identity" if self._all else self._G, None, np.minimum(lo, hi), np.maximum(lo, hi), self._labels)

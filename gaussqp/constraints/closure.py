"""Equality constraints with reaction forces: loop closures of closed kinematic chains.

A closure keeps the origins of two frames together: ``p_a(q) = p_b(q)``; at acceleration level
``J_c q̈ = −J̇_c q̇`` with ``J_c = J_a − J_b`` (translational, world-aligned), and the mechanism
adds the reaction ``J_cᵀ λ`` to the dynamics. The QP eliminates ``λ`` (:func:`gaussqp.qp.build`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..deprecation import renamed
from ..robot import Robot, RobotState


@dataclass
class ClosureEquation:
    """``J q̈ = gamma`` with reaction forces ``Jᵀ λ`` (rows in world-aligned axes)."""

    J: np.ndarray
    gamma: np.ndarray
    name: str


class LoopClosure:
    """The origins of frames ``frame_a`` and ``frame_b`` coincide (a revolute or spherical loop joint)."""

    n_forces = 3  #: rows (and force components) it contributes
    size = renamed("n_forces")  #: (0.2: renamed ``n_forces``; read here, a DeprecationWarning)

    def __init__(self, frame_a: str, frame_b: str) -> None:
        self.frame_a, self.frame_b = frame_a, frame_b
        self.name = f"loop {frame_a}–{frame_b}"

    def bind(self, robot: Robot) -> None:
        """Resolve both frames against ``robot``."""
        self._a, self._b = robot.frame_id(self.frame_a), robot.frame_id(self.frame_b)

    def equation(self, state: RobotState) -> ClosureEquation:
        """``(J_a − J_b) q̈ = −(J̇_a − J̇_b) q̇``: the two frame origins keep coinciding (3 rows, world axes)."""
        robot = state.robot
        J = robot.frame_jacobian(self._a)[:3] - robot.frame_jacobian(self._b)[:3]
        drift = robot.frame_drift(self._a)[:3] - robot.frame_drift(self._b)[:3]
        return ClosureEquation(J, -drift, self.name)

    def wrench(self, lam: np.ndarray) -> np.ndarray:
        """The loop's force on ``frame_a`` (``−`` of it on ``frame_b``), world axes, as a wrench
        (force first, no torque: the loop joint transmits none)."""
        w = np.zeros(6)
        w[:3] = lam
        return w

    def gap(self, robot: Robot) -> float:
        """Distance between the two origins at the robot's last update (the loop's drift)."""
        return float(np.linalg.norm(robot.frame_placement(self._a).translation
                                    - robot.frame_placement(self._b).translation))

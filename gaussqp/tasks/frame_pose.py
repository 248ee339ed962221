"""Full 6-D frame pose tracking: position as in eq. (28), orientation on SO(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ShapeError
from ..linalg import as_matrix
from ..robot import Robot, RobotState
from ..trajectories import Sample
from .base import Task, TaskEquation, as_trajectory


class FramePoseTask(Task):
    """Track a frame's position ``x_d(t)`` and a fixed orientation ``R_d`` (3×3 or ``pin.SE3``) (6 rows: linear; angular).

    Rows 0–2 are :class:`FramePositionTask`'s. Rows 3–5 use the world-frame rotation error
    ``e_R = log₃(R_d Rᵀ)`` in the attractor ``ω̇* = K_D (0 − ω) + K_P e_R`` and
    ``A = J_ω``, ``b = ω̇* − J̇_ω q̇`` (the angular part of eq. 25).
    """

    def __init__(self, frame: str, position, rotation, kp=100.0, kd=None, name: str | None = None,
                 weight: float | None = None) -> None:
        super().__init__(name or frame, 6, kp, kd, weight)
        self.frame = frame
        self.trajectory = as_trajectory(position, 3, self.name)
        if isinstance(rotation, pin.SE3):
            rotation = rotation.rotation
        self.rotation = as_matrix(rotation, (3, 3), f"task {self.name!r} rotation")
        if not np.allclose(self.rotation.T @ self.rotation, np.eye(3), atol=1e-8) or np.linalg.det(self.rotation) < 0:
            raise ShapeError(f"task {self.name!r}: rotation is not a rotation matrix")

    def bind(self, robot: Robot) -> None:
        self._fid = robot.frame_id(self.frame)

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        robot, fid = state.robot, self._fid
        s = self.trajectory(t)
        J = robot.frame_jacobian(fid)
        placement = robot.frame_placement(fid)
        R_d = self.rotation
        error = np.concatenate([s.pos - placement.translation, pin.log3(R_d @ placement.rotation.T)])
        sample6 = Sample(np.zeros(6), np.concatenate([s.vel, np.zeros(3)]), np.concatenate([s.acc, np.zeros(3)]))
        b = self.attractor(sample6, error, J @ state.v) - robot.frame_drift(fid)
        pose = np.concatenate([placement.translation, pin.log3(placement.rotation)])
        target = np.concatenate([s.pos, pin.log3(R_d)])
        return TaskEquation(J, b, pose, target, error, sample6.vel)

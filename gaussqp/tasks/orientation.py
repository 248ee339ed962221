"""A frame's orientation (a torso or a base upright), the angular part of eq. (25) on SO(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ShapeError
from ..linalg import as_matrix
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, frame_name, named


def as_rotation(rotation, name: str) -> np.ndarray:
    """A 3 × 3 rotation matrix (or the rotation of a ``pinocchio.SE3``), checked orthonormal, det +1."""
    if isinstance(rotation, pin.SE3):
        rotation = rotation.rotation
    R = as_matrix(rotation, (3, 3), name)
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-8) or np.linalg.det(R) < 0:
        raise ShapeError(f"{name} is not a rotation matrix")
    return R


def rotation_error(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The world-frame rotation error ``e_R = log₃(R_d Rᵀ)`` (rad): the rotation vector from ``R`` to ``R_d``."""
    return pin.log3(R_d @ R.T)


class OrientationTask(Task):
    """Hold a frame at orientation ``rotation`` (world axes): 3 angular rows,
    ``A = J_ω``, ``b = K_D (0 − ω) + K_P e_R − J̇_ω q̇`` with ``e_R = log₃(R_d Rᵀ)``.

    Logged position and target are rotation vectors ``log₃(R)`` and ``log₃(R_d)`` (rad).
    """

    unit = "rad"  #: of its logged position and error

    def __init__(self, frame: str, rotation=None, kp=100.0, kd=None, name: str | None = None,
                 weight: float | None = None, priority: int | None = None) -> None:
        frame = frame_name(frame, "OrientationTask")
        super().__init__(named(name, f"{frame} orientation"), 3, kp, kd, weight, priority)
        self.frame = frame
        self._rotation = None if rotation is None else as_rotation(rotation, f"task {self.name!r} rotation")

    def bind(self, robot: Robot) -> None:
        """Resolve the frame; without a ``rotation``, hold the frame's orientation at the rest posture."""
        self._fid = robot.frame_id(self.frame)
        if self._rotation is None:
            robot.update(robot.q_rest, np.zeros(robot.nv))
            self._rotation = robot.frame_placement(self._fid).rotation.copy()
        self.rotation = self._rotation

    def set_target(self, target) -> None:
        """A new desired rotation ``R_d`` (3 × 3, or a ``pinocchio.SE3``'s), checked orthonormal now."""
        self.rotation = self._rotation = as_rotation(target, f"task {self.name!r} rotation")

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A`` = the angular rows of ``J``, ``b = K_P log(R_d Rᵀ) − K_D ω − J̇_ω q̇``."""
        robot, fid = state.robot, self._fid
        J = robot.frame_jacobian(fid)[3:]
        R = robot.frame_placement(fid).rotation
        error = rotation_error(self.rotation, R)
        b = self.Kp @ error - self.Kd @ (J @ state.v) - robot.frame_drift(fid)[3:]
        return TaskEquation(J, b, pin.log3(R), pin.log3(self.rotation), error, np.zeros(3))

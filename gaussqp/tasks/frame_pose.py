"""Full 6-D frame pose tracking: position as in eq. (28), orientation on SO(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError
from ..robot import Robot, RobotState
from ..trajectories import Sample
from .base import Task, TaskEquation, as_trajectory, frame_name, named
from .orientation import as_rotation, rotation_error


class FramePoseTask(Task):
    """Track a frame's position ``x_d(t)`` and a fixed orientation ``R_d`` (3×3 or ``pin.SE3``) (6 rows: linear; angular).

    Rows 0–2 are :class:`FramePositionTask`'s. Rows 3–5 use the world-frame rotation error
    ``e_R = log₃(R_d Rᵀ)`` in the attractor ``ω̇* = K_D (0 − ω) + K_P e_R`` and
    ``A = J_ω``, ``b = ω̇* − J̇_ω q̇`` (the angular part of eq. 25).
    """

    unit = "m and rad"  #: of its logged position and error

    def __init__(self, frame: str, position, rotation, kp=100.0, kd=None, name: str | None = None,
                 weight: float | None = None, priority: int | None = None) -> None:
        frame = frame_name(frame, "FramePoseTask")
        super().__init__(named(name, frame), 6, kp, kd, weight, priority)
        self.frame = frame
        self.trajectory = as_trajectory(position, 3, self.name)
        if isinstance(rotation, pin.SE3):
            rotation = rotation.rotation
        self.rotation = as_rotation(rotation, f"task {self.name!r} rotation")

    def bind(self, robot: Robot) -> None:
        """Resolve the frame."""
        self._fid = robot.frame_id(self.frame)

    def set_target(self, target) -> None:
        """A new pose: a ``pinocchio.SE3``, or ``(position, rotation)`` with the position a
        :class:`~gaussqp.Trajectory` or 3 numbers and the rotation 3 × 3 — checked now."""
        if isinstance(target, pin.SE3):
            target = (target.translation.copy(), target.rotation)
        if not (isinstance(target, tuple) and len(target) == 2):
            raise DefinitionError(f"task {self.name!r}: a pose target is a pinocchio.SE3 or (position, rotation), "
                                  f"got {type(target).__name__}")
        trajectory = as_trajectory(target[0], 3, self.name)
        self.rotation = as_rotation(target[1], f"task {self.name!r} rotation")
        self.trajectory = trajectory

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = J`` (6 rows), ``b`` of eq. (9) with the error ``(x_d − x, log(R_d Rᵀ))`` minus ``J̇ q̇``."""
        robot, fid = state.robot, self._fid
        s = self.trajectory(t)
        J = robot.frame_jacobian(fid)
        placement = robot.frame_placement(fid)
        R_d = self.rotation
        error = np.concatenate([s.pos - placement.translation, rotation_error(R_d, placement.rotation)])
        sample6 = Sample(np.zeros(6), np.concatenate([s.vel, np.zeros(3)]), np.concatenate([s.acc, np.zeros(3)]))
        b = self.attractor(sample6, error, J @ state.v, robot.frame_drift(fid))
        pose = np.concatenate([placement.translation, pin.log3(placement.rotation)])
        target = np.concatenate([s.pos, pin.log3(R_d)])
        return TaskEquation(J, b, pose, target, error, sample6.vel)

"""Full 6-D frame pose tracking: position as in eq. (28), orientation on SO(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError
from ..robot import Robot, RobotState
from ..trajectories import Sample
from .base import Task, TaskEquation, as_trajectory, frame_name, named
from .orientation import as_orientation, rotation_error


class FramePoseTask(Task):
    """Track a frame's position ``x_d(t)`` and orientation ``R_d`` (a fixed 3×3 or ``pin.SE3``, or an
    :class:`~gaussqp.trajectories.Orientation` ``R_d(t), ω_d, ω̇_d``) (6 rows: linear; angular).

    Rows 0–2 are :class:`FramePositionTask`'s. Rows 3–5 use the world-frame rotation error
    ``e_R = log₃(R_d Rᵀ)`` in the attractor ``ω̇* = ω̇_d + K_D (ω_d − ω) + K_P e_R`` and
    ``A = J_ω``, ``b = ω̇* − J̇_ω q̇`` (the angular part of eq. 25).
    """

    unit = "m and rad"  #: of its logged position and error

    def __init__(self, frame: str, position, rotation, kp=100.0, kd=None, name: str | None = None,
                 weight: float | None = None, priority: int | None = None) -> None:
        frame = frame_name(frame, "FramePoseTask")
        super().__init__(named(name, frame), 6, kp, kd, weight, priority)
        self.frame = frame
        self.trajectory = as_trajectory(position, 3, self.name)
        self.orientation = as_orientation(rotation, f"task {self.name!r} rotation")

    @property
    def rotation(self) -> np.ndarray:
        """The desired rotation (a fixed one's matrix; an orientation trajectory's at ``t = 0``)."""
        return self.orientation.rotation(0.0)[0]

    def bind(self, robot: Robot) -> None:
        """Resolve the frame."""
        self._fid = robot.frame_id(self.frame)

    def set_target(self, target) -> None:
        """A new pose: a ``pinocchio.SE3``, or ``(position, rotation)`` with the position a
        :class:`~gaussqp.Trajectory` or 3 numbers and the rotation 3 × 3 or an
        :class:`~gaussqp.trajectories.Orientation` — checked now."""
        if isinstance(target, pin.SE3):
            target = (target.translation.copy(), target.rotation)
        if not (isinstance(target, tuple) and len(target) == 2):
            raise DefinitionError(f"task {self.name!r}: a pose target is a pinocchio.SE3 or (position, rotation), "
                                  f"got {type(target).__name__}")
        trajectory = as_trajectory(target[0], 3, self.name)
        self.orientation = as_orientation(target[1], f"task {self.name!r} rotation")
        self.trajectory = trajectory

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = J`` (6 rows), ``b`` of eq. (9) with the error ``(x_d − x, log(R_d Rᵀ))`` minus ``J̇ q̇``."""
        robot, fid = state.robot, self._fid
        s = self.trajectory(t)
        J = robot.frame_jacobian(fid)
        placement = robot.frame_placement(fid)
        R_d, w_d, dw_d = self.orientation.rotation(t)
        error = np.concatenate([s.pos - placement.translation, rotation_error(R_d, placement.rotation)])
        sample6 = Sample(np.zeros(6), np.concatenate([s.vel, w_d]), np.concatenate([s.acc, dw_d]))
        b = self.attractor(sample6, error, J @ state.v, robot.frame_drift(fid))
        pose = np.concatenate([placement.translation, pin.log3(placement.rotation)])
        target = np.concatenate([s.pos, pin.log3(R_d)])
        return TaskEquation(J, b, pose, target, error, sample6.vel)

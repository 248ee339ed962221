"""End-effector position tracking (eqs. 23–28)."""

from __future__ import annotations

from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory


class FramePositionTask(Task):
    """Track the world position ``x_d(t)`` of a frame's origin (3 rows).

    ``A = J`` (eq. 27), ``b = ẍ_d + K_D (ẋ_d − ẋ) + K_P (x_d − x) − J̇ q̇`` (eq. 28), with ``J`` the
    translational rows of the world-aligned frame Jacobian and ``ẋ = J q̇`` (eq. 24).
    """

    def __init__(self, frame: str, target, kp=100.0, kd=None, name: str | None = None) -> None:
        super().__init__(name or frame, 3, kp, kd)
        self.frame = frame
        self.trajectory = as_trajectory(target, 3, self.name)

    def bind(self, robot: Robot) -> None:
        self._fid = robot.frame_id(self.frame)

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        robot, fid = state.robot, self._fid
        sample = self.trajectory(t)
        J = robot.frame_jacobian(fid)[:3]
        x = robot.frame_placement(fid).translation
        error = sample.pos - x
        b = self.attractor(sample, error, J @ state.v) - robot.frame_drift(fid)[:3]
        return TaskEquation(J, b, x.copy(), sample.pos, error)

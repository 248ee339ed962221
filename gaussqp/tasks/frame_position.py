"""End-effector position tracking (eqs. 23–28)."""

from __future__ import annotations

from ..errors import ShapeError
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory, frame_name, named


class FramePositionTask(Task):
    """Track the world position ``x_d(t)`` of a frame's origin (the rows in ``axes``).

    ``A = J`` (eq. 27), ``b = ẍ_d + K_D (ẋ_d − ẋ) + K_P (x_d − x) − J̇ q̇`` (eq. 28), with ``J`` the
    translational rows of the world-aligned frame Jacobian and ``ẋ = J q̇`` (eq. 24).
    ``axes`` picks world axes (``"xyz"``, ``"xz"``, ``"x"`` …); the target has one entry per axis.
    """

    unit = "m"  #: of its logged position and error

    def __init__(self, frame: str, target, kp=100.0, kd=None, name: str | None = None, axes: str = "xyz",
                 weight: float | None = None, priority: int | None = None) -> None:
        frame = frame_name(frame, "FramePositionTask")
        name = named(name, frame)
        if not isinstance(axes, str) or not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
            raise ShapeError(f"task {name!r}: axes must be distinct letters of 'xyz', got {axes!r:.80}")
        super().__init__(name, len(axes), kp, kd, weight, priority)
        self.frame = frame
        self.axes = axes
        self._rows = ["xyz".index(a) for a in axes] if axes != "xyz" else slice(0, 3)
        self.trajectory = as_trajectory(target, len(axes), self.name)

    def bind(self, robot: Robot) -> None:
        """Resolve the frame."""
        self._fid = robot.frame_id(self.frame)

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = J`` (eq. 27) and ``b`` of eq. (28)."""
        robot, fid = state.robot, self._fid
        sample = self.trajectory(t)
        rows = self._rows
        J = robot.frame_jacobian(fid)[rows]
        x = robot.frame_placement(fid).translation[rows]
        error = sample.pos - x
        b = self.attractor(sample, error, J @ state.v, robot.frame_drift(fid)[rows])
        return TaskEquation(J, b, x.copy(), sample.pos, error, sample.vel)

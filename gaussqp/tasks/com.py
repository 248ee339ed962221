"""The centre of mass (balance): ``A = J_com`` (selected axes), eq. (28) with ``x = c(q)``."""

from __future__ import annotations

from ..errors import ShapeError
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory


class CoMTask(Task):
    """Track the centre of mass ``c_d(t)`` (world, m) on ``axes`` (``"xyz"``, ``"xy"``, ``"y"`` …):
    ``A = J_com``, ``b = c̈_d + K_D (ċ_d − J_com q̇) + K_P (c_d − c) − J̇_com q̇``."""

    unit = "m"  #: of its logged position and error

    def __init__(self, target, kp=100.0, kd=None, name: str = "com", axes: str = "xyz",
                 weight: float | None = None, priority: int | None = None) -> None:
        if not isinstance(axes, str) or not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
            raise ShapeError(f"task {name!r}: axes must be distinct letters of 'xyz', got {axes!r}")
        super().__init__(name, len(axes), kp, kd, weight, priority)
        self.axes = axes
        self._rows = ["xyz".index(a) for a in axes] if axes != "xyz" else slice(0, 3)
        self.trajectory = as_trajectory(target, len(axes), self.name)

    def bind(self, robot: Robot) -> None:
        """Nothing to resolve: every robot has a centre of mass."""

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = J_com`` (chosen rows), ``b`` of eq. (9) minus ``J̇_com q̇``."""
        robot, rows = state.robot, self._rows
        s = self.trajectory(t)
        J = robot.com_jacobian()[rows]
        c = robot.com()[rows]
        error = s.pos - c
        b = self.attractor(s, error, J @ state.v, robot.com_drift()[rows])
        return TaskEquation(J, b, c.copy(), s.pos, error, s.vel)

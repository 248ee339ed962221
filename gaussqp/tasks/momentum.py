"""The centroidal angular momentum (balance, whole-body motion): ``A = A_g`` (angular rows).

The centroidal momentum ``h_g = A_g(q) q̇`` — the robot's linear and angular momentum at its centre
of mass, in world axes — changes as ``ḣ_g = A_g q̈ + Ȧ_g q̇`` (Orin, Goswami & Lee, "Centroidal
dynamics of a humanoid robot", Autonomous Robots 35, 2013). Its angular part is what the contact
wrenches' moment about the CoM must supply, so damping it keeps a standing or walking robot from
spinning its body to reach its other tasks.
"""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError, ShapeError
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory, gain_matrix, named


class AngularMomentumTask(Task):
    """Damp the angular momentum about the centre of mass toward ``target`` (world axes, kg·m²/s;
    default zero) on ``axes`` (``"xyz"``, ``"z"`` …):

    ``A = A_g[ang]`` (the angular rows of the centroidal momentum matrix),
    ``b = ḣ*_ang − (Ȧ_g q̇)[ang]`` with ``ḣ*_ang = ḣ_d + K_D (h_d − h_ang)`` and ``h_ang = A q̇``
    (Orin, Goswami & Lee, Autonomous Robots 2013). There is no position gain: the angular
    momentum is not the derivative of any configuration quantity, so only a rate is asked of it.

    ``target`` is ``None`` (zero), a constant (one number per axis) or a
    :class:`~gaussqp.Trajectory` of ``h_d(t)``, whose velocity is read as ``ḣ_d(t)``. ``kd``
    [1/s] is a number, one per axis, or a matrix (positive semi-definite). Logged position, target
    and error: ``h_ang``, ``h_d`` and ``h_d − h_ang`` (kg·m²/s).
    """

    unit = "kg·m²/s"  #: of its logged position and error

    def __init__(self, kd=10.0, target=None, weight: float | None = None, priority: int | None = None,
                 name: str = "angular momentum", axes: str = "xyz") -> None:
        name = named(name, "angular momentum")
        if not isinstance(axes, str) or not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
            raise ShapeError(f"task {name!r}: axes must be distinct letters of 'xyz', got {axes!r}")
        super().__init__(name, len(axes), 0.0, kd, weight, priority)
        self.axes = axes
        self._rows = [3 + "xyz".index(a) for a in axes] if axes != "xyz" else slice(3, 6)
        self.trajectory = as_trajectory(np.zeros(len(axes)) if target is None else target, len(axes), self.name)

    def bind(self, robot: Robot) -> None:
        """Nothing to resolve: every robot has a centroidal momentum."""

    def set_target(self, target) -> None:
        """A new desired angular momentum from the next tick on: ``None`` (zero), one number per axis
        (kg·m²/s) or a :class:`~gaussqp.Trajectory` of them, checked now."""
        super().set_target(np.zeros(self.dim) if target is None else target)

    def set_gains(self, kp=None, kd=None) -> None:
        """A new damping ``kd`` [1/s] (a number, one per axis, or a matrix) from the next tick on,
        checked now: ``task.set_gains(kd=20.0)``. The task has no position gain: a ``kp`` is refused
        (the argument is there for the signature every task shares)."""
        if kp is not None:
            raise DefinitionError(f"task {self.name!r}: an angular-momentum task has no kp (it only damps the "
                                  "momentum toward its target); call set_gains(kd=...)")
        if kd is None:
            raise DefinitionError(f"task {self.name!r}: set_gains needs kd=... (the damping of the momentum, 1/s)")
        self.Kd = gain_matrix(kd, self.dim, f"task {self.name!r} kd")

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = A_g[ang]``, ``b = ḣ_d + K_D (h_d − A q̇) − (Ȧ_g q̇)[ang]``."""
        robot = state.robot
        s = self.trajectory(t)
        A = robot.centroidal_map()[self._rows]
        h = A @ state.v
        error = s.pos - h
        b = s.vel + self.Kd @ error - robot.centroidal_drift()[self._rows]
        return TaskEquation(A, b, h, s.pos, error, s.pos)

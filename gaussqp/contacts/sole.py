"""A foot flat on the ground: a 6-D contact whose wrench stays in the contact wrench cone of a
rectangular sole (Caron, Pham & Nakamura, "Stability of surface contacts for humanoid robots:
closed-form formulae of the contact wrench cone for rectangular support areas", ICRA 2015)."""

from __future__ import annotations

import numpy as np

from ..constraints.closure import ClosureEquation
from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector
from ..robot import RobotState
from .base import Contact, contact_axes


def wrench_cone(half_length: float, half_width: float, mu: float) -> np.ndarray:
    """The 16 rows ``K`` of ``K w ≤ 0`` for the wrench ``w = (f_x, f_y, f_z, τ_x, τ_y, τ_z)`` at the
    centre of a ``2X × 2Y`` rectangle (contact axes, ``z`` the normal), with a friction pyramid
    ``|f_t| ≤ μ f_z`` at every corner — Caron, Pham & Nakamura (ICRA 2015), Proposition 1:

    * friction: ``|f_x| ≤ μ f_z``, ``|f_y| ≤ μ f_z`` (4 rows);
    * centre of pressure inside the sole: ``|τ_x| ≤ Y f_z``, ``|τ_y| ≤ X f_z`` (4 rows);
    * yaw torque: ``τ_min ≤ τ_z ≤ τ_max`` with
      ``τ_min = −μ(X + Y) f_z + |Y f_x − μ τ_x| + |X f_y − μ τ_y|`` and
      ``τ_max = μ(X + Y) f_z − |Y f_x + μ τ_x| − |X f_y + μ τ_y|`` (8 rows, one per sign pair).
    """
    X, Y = (as_scalar(x, f"wrench cone: {what}", lo=0.0) for x, what in
            ((half_length, "half length [m]"), (half_width, "half width [m]")))
    mu = as_scalar(mu, "wrench cone: friction mu", lo=0.0)
    rows = [[1, 0, -mu, 0, 0, 0], [-1, 0, -mu, 0, 0, 0], [0, 1, -mu, 0, 0, 0], [0, -1, -mu, 0, 0, 0],
            [0, 0, -Y, 1, 0, 0], [0, 0, -Y, -1, 0, 0], [0, 0, -X, 0, 1, 0], [0, 0, -X, 0, -1, 0]]
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # τ_z ≥ −μ(X+Y) f_z + s1 (Y f_x − μ τ_x) + s2 (X f_y − μ τ_y)
            rows.append([s1 * Y, s2 * X, -mu * (X + Y), -s1 * mu, -s2 * mu, -1.0])
            # τ_z ≤ μ(X+Y) f_z − s1 (Y f_x + μ τ_x) − s2 (X f_y + μ τ_y)
            rows.append([s1 * Y, s2 * X, -mu * (X + Y), s1 * mu, s2 * mu, 1.0])
    return np.array(rows, dtype=float)


class SoleContact(Contact):
    """A rectangular sole (``size`` = length × width [m], centred on ``frame``) flat on a surface.

    Motion rows: the sole's spatial acceleration is zero, ``J q̈ = −J̇ q̇`` (6 rows: linear then
    angular, in the contact axes ``(t1, t2, n)`` with ``n`` the surface normal and ``t1`` the
    sole's forward axis projected on the surface — the same axes as the plant's friction cones at
    the corners). ``λ = (f, τ)`` is the wrench on the sole at its centre, kept in
    :func:`wrench_cone` and ``f_min ≤ f_n ≤ f_max``.
    """

    n_forces = 6

    def __init__(self, frame: str, size=(0.20, 0.13), normal=(0.0, 0.0, 1.0), mu: float = 0.3,
                 f_min: float = 5.0, f_max: float = 1000.0, name: str | None = None) -> None:
        super().__init__(frame, normal, mu, f_min, f_max, name)
        dims = as_vector(size, 2, f"contact {self.name!r}: size (length, width) [m]")
        if np.any(dims <= 0):
            raise DefinitionError(f"contact {self.name!r}: the sole's length and width must be > 0, got {dims}")
        self.length, self.width = float(dims[0]), float(dims[1])

    def bind(self, robot) -> None:
        """Resolve the sole frame; the robot must have a floating base (a free-flyer root) for a foot
        flat on the ground to carry its weight — else a :class:`~gaussqp.DefinitionError` naming both."""
        super().bind(robot)
        if not robot.floating:
            raise DefinitionError(f"sole contact {self.name!r}: robot {robot.name!r} has no free-flyer root, so "
                                  f"{self.frame!r} is not a foot of a floating base; a sole contact holds a legged "
                                  "robot's foot flat on the ground (an arm's hand on a surface: PointContact or "
                                  "SurfaceContact)")
        self._rotation: np.ndarray | None = None  # set by place(), at the first tick the sole is down

    def place(self, state: RobotState) -> None:
        """The contact axes of the sole as it is put down: ``n`` the surface normal, ``t1`` the
        sole's forward axis (its frame's x) at this pose projected on the surface — the axes of
        the rectangle the wrench cone is written in, fixed while the contact lasts."""
        self.axes = self._axes_at(state)
        self._rotation = np.kron(np.eye(2), self.axes.T)

    def _axes_at(self, state: RobotState) -> np.ndarray:
        return contact_axes(self.normal, state.robot.frame_placement(self._fid).rotation[:, 0])

    def corners(self) -> np.ndarray:
        """The four corners in the sole frame (4 × 3)."""
        X, Y = 0.5 * self.length, 0.5 * self.width
        return np.array([[sx * X, sy * Y, 0.0] for sx in (1, -1) for sy in (1, -1)])

    def equation(self, state: RobotState) -> ClosureEquation:
        """``J q̈ = −J̇ q̇`` for the sole's 6-D velocity (linear rows, then angular, in the sole's axes)."""
        robot = state.robot
        R = self._rotation  # blockdiag(axesᵀ, axesᵀ): linear and angular rows in the contact axes
        if R is None:  # a look before the sole is placed (Controller.problem): the axes it would take here
            R = np.kron(np.eye(2), self._axes_at(state).T)
        return ClosureEquation(R @ robot.frame_jacobian(self._fid), -(R @ robot.frame_drift(self._fid)), self.name)

    def cone(self):
        """The 16-face contact wrench cone of a rectangular sole (Caron, Pham & Nakamura 2015)."""
        K = wrench_cone(0.5 * self.length, 0.5 * self.width, self.mu)
        labels = ([f"friction of contact {self.name!r} (μ = {self.mu:g})"] * 4
                  + [f"centre of pressure of contact {self.name!r} (sole {self.length:g} × {self.width:g} m)"] * 4
                  + [f"yaw torque of contact {self.name!r}"] * 8)
        return K, np.zeros(16), labels

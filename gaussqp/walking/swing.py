"""Swing feet: from a lift-off footstep to a touch-down footstep, lifted to an apex and set down
with zero velocity and acceleration (C², no impact).

With ``τ = (t − t₀)/T`` clamped to ``[0, 1]``, the horizontal position and yaw follow the
minimum-jerk quintic (Flash & Hogan, J. Neurosci. 1985)::

    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵,   (x, y, ψ)(t) = (x, y, ψ)₀ + s(τ) (x₁ − x₀, y₁ − y₀, wrap(ψ₁ − ψ₀))

and the height the sextic ``z(t) = z_g + 64 h u³`` with ``u = τ(1 − τ)``: the lowest-degree
polynomial with ``z = z_g``, ``ż = 0``, ``z̈ = 0`` at lift-off and touch-down and its one
maximum ``z_g + h`` at ``τ = 1/2``. Every derivative up to the second vanishes at both ends, so
holding the end poses outside ``[t₀, t₀ + T]`` keeps the foot C². Derivation:
``docs/derivations.md``, "Walking: footsteps, DCM and swing feet".
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector
from ..trajectories import MinimumJerk, Sample, Trajectory
from .footsteps import Footstep, wrap_angle


def yaw_rotation(yaw: float) -> np.ndarray:
    """``R_z(ψ)``: the 3 × 3 rotation by ``yaw`` [rad] about the world vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class SwingTrajectory(Trajectory):
    """One swing of a sole (``dim = 3``, world frame): ``lift_off`` → ``touch_down`` (two
    :class:`~gaussqp.walking.Footstep` of the same foot) from ``t0`` [s] over ``duration`` [s],
    apex ``height`` [m] above the ``ground`` height [m] at mid-swing; before ``t0`` it holds the
    lift-off pose, after ``t0 + duration`` the touch-down pose, at rest.

    Raises :class:`~gaussqp.DefinitionError` for footsteps of different feet, a duration ``<= 0``,
    a negative height or non-finite numbers.
    """

    dim = 3

    def __init__(self, lift_off: Footstep, touch_down: Footstep, t0: float, duration: float,
                 height: float = 0.05, ground: float = 0.0) -> None:
        if not (isinstance(lift_off, Footstep) and isinstance(touch_down, Footstep)):
            raise DefinitionError(f"swing: lift_off and touch_down must be Footsteps, got "
                                  f"{type(lift_off).__name__} and {type(touch_down).__name__}")
        if lift_off.foot != touch_down.foot:
            raise DefinitionError(f"swing: lifts the {lift_off.foot} foot and lands the {touch_down.foot} one")
        self.lift_off, self.touch_down = lift_off, touch_down
        self.t0 = as_scalar(t0, "swing t0 [s]")
        self.duration = as_scalar(duration, "swing duration [s]", lo=0.0, lo_open=True)
        self.height = as_scalar(height, "swing height [m]", lo=0.0)
        self.ground = as_scalar(ground, "swing ground height [m]")
        start = as_vector([lift_off.x, lift_off.y, lift_off.yaw], 3, "swing lift-off (x, y, yaw)")
        goal = as_vector([touch_down.x, touch_down.y, touch_down.yaw], 3, "swing touch-down (x, y, yaw)")
        goal[2] = start[2] + wrap_angle(goal[2] - start[2])
        self._planar = MinimumJerk(start, goal, self.duration, self.t0)

    @property
    def t1(self) -> float:
        """Touch-down time [s]."""
        return self.t0 + self.duration

    def __call__(self, t: float) -> Sample:
        """Sole position, velocity and acceleration (world, m, m/s, m/s²) at ``t`` [s]."""
        planar = self._planar(t)
        T = self.duration
        tau = min(max((t - self.t0) / T, 0.0), 1.0)
        u, du = tau * (1.0 - tau), 1.0 - 2.0 * tau
        h = self.height
        z = self.ground + 64.0 * h * u**3
        dz = 192.0 * h * u**2 * du / T
        ddz = 384.0 * h * u * (du**2 - u) / T**2
        return Sample(np.array([planar.pos[0], planar.pos[1], z]), np.array([planar.vel[0], planar.vel[1], dz]),
                      np.array([planar.acc[0], planar.acc[1], ddz]))

    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sole's orientation ``R = R_z(ψ)`` (3 × 3), its world angular velocity
        ``ω = (0, 0, ψ̇)`` [rad/s] and acceleration ``ω̇ = (0, 0, ψ̈)`` [rad/s²] at ``t`` [s]."""
        planar = self._planar(t)
        return (yaw_rotation(planar.pos[2]), np.array([0.0, 0.0, planar.vel[2]]),
                np.array([0.0, 0.0, planar.acc[2]]))


class FootTrajectory(Trajectory):
    """One sole over a whole walk (``dim = 3``, world frame): it stands at ``start`` until its
    first swing, then follows each :class:`SwingTrajectory` in turn, standing at a swing's
    touch-down pose until the next one lifts off. Swings must be of the same foot, in time order,
    each lifting off where the previous one landed; a foot that never swings stands at ``start``
    on the ``ground`` height [m].

    Raises :class:`~gaussqp.DefinitionError` naming the swing that breaks these rules.
    """

    dim = 3

    def __init__(self, start: Footstep, swings: Sequence[SwingTrajectory] = (), ground: float = 0.0) -> None:
        if not isinstance(start, Footstep):
            raise DefinitionError(f"foot trajectory: start must be a Footstep, got {type(start).__name__}")
        standing, end = start, -math.inf
        for k, swing in enumerate(swings):
            if not isinstance(swing, SwingTrajectory):
                raise DefinitionError(f"foot trajectory: swing {k} must be a SwingTrajectory, got {type(swing).__name__}")
            if not swing.lift_off.is_at(standing):
                raise DefinitionError(f"foot trajectory: swing {k} lifts the {swing.lift_off.foot} foot off at "
                                      f"({swing.lift_off.x:g}, {swing.lift_off.y:g}), not where the "
                                      f"{standing.foot} foot stands ({standing.x:g}, {standing.y:g})")
            if swing.t0 < end:
                raise DefinitionError(f"foot trajectory: swing {k} lifts off at t = {swing.t0:g} s, before the "
                                      f"previous swing lands (t = {end:g} s)")
            standing, end = swing.touch_down, swing.t1
        self.start = start
        self.swings = list(swings) or [SwingTrajectory(start, start, 0.0, 1.0, 0.0, ground)]
        self._starts = [swing.t0 for swing in self.swings]

    def swing_at(self, t: float) -> SwingTrajectory:
        """The swing that holds the foot at ``t`` [s]: the last one lifted off, else the first."""
        return self.swings[max(bisect.bisect_right(self._starts, t) - 1, 0)]

    def footstep(self, t: float) -> Footstep:
        """The footstep of the foot's last contact at ``t`` [s]: where it stands, or, in the air,
        where it lifted off."""
        swing = self.swing_at(t)
        return swing.touch_down if t >= swing.t1 else swing.lift_off

    def __call__(self, t: float) -> Sample:
        """Sole position, velocity and acceleration (world, m, m/s, m/s²) at ``t`` [s]."""
        return self.swing_at(t)(t)

    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R, ω, ω̇)`` of the sole at ``t`` [s], as :meth:`SwingTrajectory.rotation`."""
        return self.swing_at(t).rotation(t)

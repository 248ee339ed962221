"""Reference trajectories: each gives position, velocity and acceleration at time ``t``.

They feed the attractor of eq. (9): ``ẍ = ẍ_d + K_D (ẋ_d − ẋ) + K_P (x_d − x)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import kernels
from .errors import ShapeError
from .linalg import as_scalar, as_vector


class Sample(NamedTuple):
    """Desired position, velocity and acceleration at one instant."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


class Trajectory(ABC):
    """Base class: ``trajectory(t) -> Sample``; ``dim`` is the size of a position."""

    dim: int

    @abstractmethod
    def __call__(self, t: float) -> Sample:
        """Desired position, velocity and acceleration at time ``t`` [s]: three float arrays of
        size ``dim`` in the task's units (m, m/s, m/s² for positions). Defined for every finite
        ``t ≥ 0``; a NaN is caught by the controller and reported with the task's name."""


class Orientation(ABC):
    """A desired orientation over time: ``rotation(t) -> (R_d, ω_d, ω̇_d)`` — the rotation matrix
    (world axes), its angular velocity and acceleration (world axes, rad/s, rad/s²) — for
    :class:`~gaussqp.OrientationTask` and :class:`~gaussqp.FramePoseTask` (e.g. a swing foot
    turning, :class:`gaussqp.walking.FootTrajectory`)."""

    @abstractmethod
    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R_d, ω_d, ω̇_d)`` at time ``t`` [s]."""


class FixedRotation(Orientation):
    """A constant orientation ``R`` (zero angular velocity and acceleration)."""

    def __init__(self, R: np.ndarray) -> None:
        self.R = R
        self._zero = np.zeros(3)

    def rotation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R, 0, 0)``."""
        return self.R, self._zero, self._zero


class Constant(Trajectory):
    """A fixed target: zero velocity and acceleration."""

    def __init__(self, value) -> None:
        self.value = as_vector(value, None, "constant target")
        if self.value.size == 0:
            raise ShapeError("constant target must have at least one entry, got an empty one")
        self.dim = self.value.size
        self._zero = np.zeros(self.dim)

    def __call__(self, t: float) -> Sample:
        """The fixed value, zero velocity and acceleration."""
        return Sample(self.value, self._zero, self._zero)


class Sinusoid(Trajectory):
    """``x(t) = offset + amplitude ∘ sin(2π t / period + phase)`` (element-wise)."""

    def __init__(self, offset, amplitude, period: float, phase=0.0) -> None:
        self.offset = as_vector(offset, None, "sinusoid offset")
        self.dim = self.offset.size
        amplitude = as_vector(amplitude, None, "sinusoid amplitude")
        if amplitude.size not in (1, self.dim):
            raise ShapeError(f"sinusoid amplitude must be a scalar or {self.dim} values")
        self.amplitude = np.broadcast_to(amplitude, (self.dim,)).copy()
        phase = as_vector(phase, None, "sinusoid phase")
        if phase.size not in (1, self.dim):
            raise ShapeError(f"sinusoid phase must be a scalar or {self.dim} values")
        self.phase = np.broadcast_to(phase, (self.dim,)).copy()
        self.omega = 2.0 * np.pi / as_scalar(period, "sinusoid period [s]", lo=0.0, lo_open=True)

    def __call__(self, t: float) -> Sample:
        """``x(t)`` and its first two derivatives."""
        arg = self.omega * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        a, w = self.amplitude, self.omega
        return Sample(self.offset + a * s, a * w * c, -a * w * w * s)


class MinimumJerk(Trajectory):
    """Minimum-jerk move from ``start`` to ``goal`` in ``duration`` seconds, then rest at ``goal``."""

    def __init__(self, start, goal, duration: float, t0: float = 0.0) -> None:
        self.start = as_vector(start, None, "minimum-jerk start")
        self.goal = as_vector(goal, self.start.size, "minimum-jerk goal")
        self.dim = self.start.size
        self.duration = as_scalar(duration, "minimum-jerk duration [s]", lo=0.0, lo_open=True)
        self.t0 = as_scalar(t0, "minimum-jerk t0 [s]")

    def __call__(self, t: float) -> Sample:
        """The quintic and its derivatives; the end points held outside ``[t0, t0 + T]``."""
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        delta = self.goal - self.start
        return Sample(self.start + p * delta, dp * delta, ddp * delta)


@dataclass
class FigureEight(Trajectory):
    """A figure-eight ("8") in the plane spanned by ``horizontal`` and ``vertical`` through ``center``.

    ``x(t) = c + a_h sin(2ωt) ê_h + a_v sin(ωt) ê_v`` with ``ω = 2π/period`` — a lemniscate of
    Gerono standing upright: one cycle per ``period``, half width ``a_h``, half height ``a_v``.
    The paper's evaluation uses 8 s (slow) and 4 s (fast) per cycle in a vertical plane.
    """

    center: np.ndarray
    period: float
    half_width: float = 0.1
    half_height: float = 0.15
    horizontal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    vertical: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        self.center = as_vector(self.center, 3, "figure-eight center")
        self.period = as_scalar(self.period, "figure-eight period [s]", lo=0.0, lo_open=True)
        width = as_scalar(self.half_width, "figure-eight half_width [m]", lo=0.0)
        height = as_scalar(self.half_height, "figure-eight half_height [m]", lo=0.0)
        # rows: half-width × horizontal axis, half-height × vertical axis
        self._basis = np.array([width * as_vector(self.horizontal, 3, "figure-eight horizontal axis"),
                                height * as_vector(self.vertical, 3, "figure-eight vertical axis")])
        self.dim = 3
        self.omega = 2.0 * np.pi / self.period

    def __call__(self, t: float) -> Sample:
        """Position, velocity and acceleration (one compiled call, :func:`gaussqp.kernels.figure_eight`)."""
        pos, vel, acc = kernels.figure_eight(t, self.omega, self.center, self._basis)
        return Sample(pos, vel, acc)


def figure_eight(center, period: float, half_width: float = 0.1, half_height: float = 0.15,
                 horizontal=(0.0, 1.0, 0.0), vertical=(0.0, 0.0, 1.0)) -> FigureEight:
    """Build a :class:`FigureEight` (a vertical y–z plane by default)."""
    return FigureEight(as_vector(center, 3, "figure-eight center"), period, half_width, half_height, horizontal, vertical)


class Waypoints(Trajectory):
    """Rest at ``points[0]``, then move to each next point by a minimum-jerk segment: segment
    ``i`` runs from ``times[i]`` to ``times[i] + durations[i]`` and holds its goal afterwards
    (position, velocity and acceleration continuous; zero velocity at every waypoint)."""

    def __init__(self, points, times, durations) -> None:
        for what, seq in (("points", points), ("times", times), ("durations", durations)):
            if isinstance(seq, (str, bytes, dict)) or not hasattr(seq, "__iter__"):
                raise ShapeError(f"waypoints: {what} must be a list, got {seq!r:.80} ({type(seq).__name__})")
        pts = [as_vector(p, None, "waypoint") for p in points]
        if len(pts) < 2 or any(p.size != pts[0].size for p in pts):
            raise ShapeError("waypoints: need at least two points of one size")
        times = [as_scalar(t, "waypoint start time [s]", lo=0.0) for t in times]
        durations = [as_scalar(d, "waypoint duration [s]", lo=0.0, lo_open=True) for d in durations]
        if len(times) != len(pts) - 1 or len(durations) != len(pts) - 1:
            raise ShapeError(f"waypoints: {len(pts)} points need {len(pts) - 1} start times and durations")
        if any(t1 < t0 + d0 for t0, d0, t1 in zip(times, durations, times[1:])):
            raise ShapeError("waypoints: each segment must start after the previous one ends")
        self.dim = pts[0].size
        self._segments = [MinimumJerk(a, b, d, t0) for a, b, d, t0 in zip(pts, pts[1:], durations, times)]

    def __call__(self, t: float) -> Sample:
        """The segment active at ``t`` (the last one started), or the first point before it."""
        segment = self._segments[0]
        for candidate in self._segments:
            if t >= candidate.t0:
                segment = candidate
        return segment(t)

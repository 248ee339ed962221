"""A walking pattern: the centre of mass, ZMP and DCM of a footstep plan, and the swing feet.

The CoM moves as the linear inverted pendulum (Kajita et al., IROS 2001) of height ``z_c``::

    ẍ = ω² (x − p),   ω = √(g / z_c)

(``x``: CoM, ``p``: ZMP, both horizontal). Its divergent component of motion ``ξ = x + ẋ/ω``
(Englsberger, Ott & Albu-Schäffer, IEEE T-RO 2015) obeys ``ξ̇ = ω (ξ − p)`` and the CoM follows
it, ``ẋ = ω (ξ − x)``. The ZMP reference is piecewise linear and continuous: at the stance sole's
centre in single support, moving linearly to the next stance sole in double support. On a
segment ``p(s) = p_j + v_j s`` (``s ∈ [0, T_j]``, ``v_j = (p_{j+1} − p_j)/T_j``) both equations
have exact solutions::

    ξ(s) = p(s) + v_j/ω + d_j e^{−ω(T_j − s)},           d_j = ξ_{j+1} − p_{j+1} − v_j/ω
    x(s) = p(s) + (d_j/2) e^{−ω(T_j − s)} + a_j e^{−ωs},  a_j = x_j − p_j − d_j e^{−ωT_j}/2

``ξ`` is found backwards from ``ξ(T_end) = p(T_end)``, ``x`` forwards from the start. Two knots are
free: one at the middle of the initial double support, chosen so that ``ξ(0) = x(0)`` (the CoM
starts at rest, the ZMP under it: ``ẋ(0) = ẍ(0) = 0``), and one at the middle of the final double
support, chosen so that ``x(T_end) = p(T_end)`` (it ends at rest over the final feet's midpoint,
``ẋ = ẍ = 0``); both conditions are linear in the two knots, a 2 × 2 solve. Derivation and
tests: ``docs/derivations.md``, "Walking: footsteps, DCM and swing feet".
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector
from ..trajectories import Sample, Trajectory
from .footsteps import FEET, FootstepPlan
from .swing import FootTrajectory, SwingTrajectory


def dcm_knots(p: np.ndarray, durations: np.ndarray, omega: float) -> np.ndarray:
    """The DCM at each knot of a piecewise-linear ZMP (knot values ``p``, one row per knot, any
    number of columns), backwards from ``ξ(T_end) = p(T_end)``:
    ``ξ_j = p_j + v_j/ω + (ξ_{j+1} − p_{j+1} − v_j/ω) e^{−ωT_j}``."""
    xi = np.empty_like(p)
    xi[-1] = p[-1]
    for j in reversed(range(durations.size)):
        v = (p[j + 1] - p[j]) / durations[j]
        xi[j] = p[j] + v / omega + (xi[j + 1] - p[j + 1] - v / omega) * math.exp(-omega * durations[j])
    return xi


def com_knots(p: np.ndarray, durations: np.ndarray, omega: float, xi: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """The CoM at each knot, forwards from ``x0`` under the DCM ``xi`` of :func:`dcm_knots`:
    ``x_{j+1} = p_{j+1} + d_j/2 + (x_j − p_j − d_j e^{−ωT_j}/2) e^{−ωT_j}``."""
    x = np.empty_like(p)
    x[0] = x0
    for j in range(durations.size):
        decay = math.exp(-omega * durations[j])
        d = xi[j + 1] - p[j + 1] - (p[j + 1] - p[j]) / (durations[j] * omega)
        x[j + 1] = p[j + 1] + 0.5 * d + (x[j] - p[j] - 0.5 * d * decay) * decay
    return x


class CoMTrajectory(Trajectory):
    """A :class:`WalkPattern`'s centre of mass as a :class:`~gaussqp.Trajectory` (``dim = 3``,
    world, m) — the target of a :class:`~gaussqp.tasks.CoMTask`."""

    dim = 3

    def __init__(self, pattern: WalkPattern) -> None:
        self.pattern = pattern

    def __call__(self, t: float) -> Sample:
        """:meth:`WalkPattern.com` at ``t`` [s]."""
        return self.pattern.com(t)


class WalkPattern:
    """The CoM, ZMP, DCM and feet of walking ``plan`` (a :class:`~gaussqp.walking.FootstepPlan`).

    Timing [s]: ``initial_double_support`` (both feet down, the CoM leaves rest), then per step a
    single support of ``step_duration`` (the step's foot in the air) followed by ``double_support``
    (both down, the ZMP moves to the new stance foot) — except after the last step, which is
    followed by ``final_double_support`` (the ZMP moves to the final feet's midpoint and the CoM
    comes to rest there). ``com_height`` [m]: the pendulum's height above the ``ground`` [m];
    ``lift_height`` [m]: the swing apex; ``g`` [m/s²]; ``com_start``: the CoM's ``(x, y)`` at
    ``t = 0`` (default: the start feet's midpoint). Before ``t = 0`` and after :attr:`duration`
    everything holds at rest.

    Raises :class:`~gaussqp.DefinitionError` naming the parameter: a duration or height ``<= 0``, a
    plan without steps, or a ZMP reference (the knot that starts or stops the CoM at rest) outside
    the support polygon — then lengthen the double support it names.
    """

    def __init__(self, plan: FootstepPlan, step_duration: float, double_support: float, com_height: float,
                 lift_height: float = 0.05, initial_double_support: float = 1.0, final_double_support: float = 1.5,
                 g: float = 9.81, ground: float = 0.0, com_start: Sequence[float] | np.ndarray | None = None) -> None:
        if not isinstance(plan, FootstepPlan):
            raise DefinitionError(f"walk pattern: plan must be a FootstepPlan, got {type(plan).__name__}")
        if not plan.steps:
            raise DefinitionError("walk pattern: the plan has no steps")
        single, double, initial, final = (
            as_scalar(value, f"walk pattern {name} [s]", lo=0.0, lo_open=True) for value, name in
            ((step_duration, "step_duration"), (double_support, "double_support"),
             (initial_double_support, "initial_double_support"), (final_double_support, "final_double_support")))
        self.com_height = as_scalar(com_height, "walk pattern com_height [m]", lo=0.0, lo_open=True)
        self.ground = as_scalar(ground, "walk pattern ground [m]")
        self.omega = math.sqrt(as_scalar(g, "walk pattern g [m/s²]", lo=0.0, lo_open=True) / self.com_height)
        lift = as_scalar(lift_height, "walk pattern lift_height [m]", lo=0.0)
        self.plan = plan
        start = 0.5 * (plan.start_left.position + plan.start_right.position)
        x0 = start if com_start is None else as_vector(com_start, 2, "walk pattern com_start (x, y) [m]")
        end = 0.5 * (plan.final("left").position + plan.final("right").position)

        # knots of the ZMP: (time, value, what); None marks the two free knots
        knots: list[tuple[float, np.ndarray | None, str]] = [(0.0, x0, "com_start"),
                                                            (0.5 * initial, None, "initial_double_support")]
        swings: dict[str, list[SwingTrajectory]] = {foot: [] for foot in FEET}
        events: list[tuple[float, str, str]] = []
        t = 0.0
        for k, (lift_off, touch_down, stance) in enumerate(plan.transitions()):
            t += double if k else initial
            knots.append((t, stance.position, f"step {k}'s stance foot"))
            swings[touch_down.foot].append(SwingTrajectory(lift_off, touch_down, t, single, lift, self.ground))
            events.append((t, "lift_off", touch_down.foot))
            t += single
            knots.append((t, stance.position, f"step {k}'s stance foot"))
            events.append((t, "touch_down", touch_down.foot))
        knots += [(t + 0.5 * final, None, "final_double_support"), (t + final, end, "the final feet's midpoint")]

        self.duration = t + final
        self.events = events
        self._feet = {foot: FootTrajectory(plan.start_left if foot == "left" else plan.start_right, swings[foot],
                                           self.ground) for foot in FEET}
        self._lift_offs = [time for time, kind, _ in events if kind == "lift_off"]
        self._touch_downs = [time for time, kind, _ in events if kind == "touch_down"]
        self._t = np.array([time for time, _, _ in knots])
        self._T = np.diff(self._t)
        self._p = self._solve_free_knots([value for _, value, _ in knots], x0, end)
        self._check_zmp(knots)
        self._xi = dcm_knots(self._p, self._T, self.omega)
        self._x = com_knots(self._p, self._T, self.omega, self._xi, x0)
        self._v = np.diff(self._p, axis=0) / self._T[:, None]
        self._d = self._xi[1:] - self._p[1:] - self._v / self.omega
        self._a = self._x[:-1] - self._p[:-1] - 0.5 * self._d * np.exp(-self.omega * self._T)[:, None]

    def _solve_free_knots(self, values: list[np.ndarray | None], x0: np.ndarray, end: np.ndarray) -> np.ndarray:
        """The ZMP knots with the two free ones (``None``) set so that ``ξ(0) = x0`` and
        ``x(T_end) = end``: both are linear in the free knots ``q`` (initial) and ``r`` (final),
        ``[[∂ξ₀/∂q, ∂ξ₀/∂r], [∂x_K/∂q, ∂x_K/∂r]] [q; r] = [x0 − ξ₀°; end − x_K°]`` (the same scalar
        coefficients on each axis; ``°``: with ``q = r = 0``), computed by superposition."""
        free = [j for j, value in enumerate(values) if value is None]
        base = np.array([np.zeros(2) if value is None else value for value in values])
        unit = np.zeros((base.shape[0], len(free)))
        unit[free, range(len(free))] = 1.0
        p = np.hstack([base, unit])
        xi = dcm_knots(p, self._T, self.omega)
        x = com_knots(p, self._T, self.omega, xi, np.concatenate([x0, np.zeros(len(free))]))
        sensitivity = np.array([xi[0, 2:], x[-1, 2:]])
        knots = np.linalg.solve(sensitivity, np.array([x0 - xi[0, :2], end - x[-1, :2]]))
        base[free] = knots
        return base

    def _check_zmp(self, knots: list[tuple[float, np.ndarray | None, str]]) -> None:
        """Every ZMP knot inside the support polygon at its time — so the whole piecewise-linear
        ZMP is, each segment lying in one convex polygon; else raise naming the knot."""
        for (t, _, what), p in zip(knots, self._p):
            margin = _margin(p, self.support_polygon(t))
            if margin < 0.0:
                raise DefinitionError(f"walk pattern: the ZMP at t = {t:.3f} s ({what}, at ({p[0]:.3f}, {p[1]:.3f}) m) "
                                      f"is {-margin * 1e3:.1f} mm outside the support polygon"
                                      + (f"; lengthen {what}" if what.endswith("double_support") else ""))

    def _segment(self, t: float) -> tuple[int, float]:
        """The ZMP segment holding ``t`` (clamped to ``[0, duration]``) and the time into it."""
        t = min(max(float(t), 0.0), self.duration)
        j = min(int(np.searchsorted(self._t, t, side="right")) - 1, self._T.size - 1)
        return j, t - self._t[j]

    def zmp(self, t: float) -> np.ndarray:
        """The ZMP reference ``p(t)`` (world ``(x, y)``, m)."""
        j, s = self._segment(t)
        return self._p[j] + self._v[j] * s

    def dcm(self, t: float) -> np.ndarray:
        """The divergent component of motion ``ξ(t) = p + v_j/ω + d_j e^{−ω(T_j − s)}`` (world ``(x, y)``, m)."""
        j, s = self._segment(t)
        return self._p[j] + self._v[j] * s + self._v[j] / self.omega + self._d[j] * math.exp(-self.omega * (self._T[j] - s))

    def com(self, t: float) -> Sample:
        """The CoM at ``t`` [s] (world, dim 3): ``(x, y)`` of the pendulum in closed form, ``z =
        com_height + ground``, zero vertical velocity and acceleration."""
        j, s = self._segment(t)
        w = self.omega
        rising = 0.5 * self._d[j] * math.exp(-w * (self._T[j] - s))
        falling = self._a[j] * math.exp(-w * s)
        pos = self._p[j] + self._v[j] * s + rising + falling
        vel = self._v[j] + w * (rising - falling)
        acc = w * w * (rising + falling)
        return Sample(np.append(pos, self.com_height + self.ground), np.append(vel, 0.0), np.append(acc, 0.0))

    def com_trajectory(self) -> CoMTrajectory:
        """The CoM as a :class:`~gaussqp.Trajectory` (``dim = 3``) for a CoM task."""
        return CoMTrajectory(self)

    def foot(self, name: str) -> FootTrajectory:
        """The ``"left"`` or ``"right"`` sole over the whole walk (position :class:`~gaussqp.Trajectory`
        and ``rotation(t)``): standing while in stance, swinging between its footsteps."""
        if name not in self._feet:
            raise DefinitionError(f"walk pattern: a foot is 'left' or 'right', got {name!r}")
        return self._feet[name]

    def support(self, t: float) -> tuple[str, ...]:
        """The feet on the ground at ``t`` [s]; a foot is in the air from its lift-off (included) to
        its touch-down (excluded)."""
        k = bisect.bisect_right(self._lift_offs, t) - 1
        airborne = self.plan.steps[k].foot if k >= 0 and t < self._touch_downs[k] else None
        return tuple(foot for foot in FEET if foot != airborne)

    def support_polygon(self, t: float) -> np.ndarray:
        """The convex hull of the soles on the ground at ``t`` [s] (world ``(x, y)`` vertices,
        counter-clockwise)."""
        return self.plan.support_polygon([self._feet[foot].footstep(t) for foot in self.support(t)])

    def steps_completed(self, t: float) -> int:
        """How many steps have touched down by ``t`` [s]."""
        return bisect.bisect_right(self._touch_downs, t)


def _margin(point: np.ndarray, polygon: np.ndarray) -> float:
    """The signed distance [m] from ``point`` to the nearest edge line of a convex polygon (vertices
    counter-clockwise): positive inside."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    inward = np.column_stack([-edges[:, 1], edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    return float(np.min(np.sum((point - polygon) * inward, axis=1)))

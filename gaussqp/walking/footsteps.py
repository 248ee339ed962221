"""Footsteps and footstep plans: where each sole lands, in order, checked against what a leg can do.

A :class:`Footstep` is a sole's pose on the ground: the world position ``(x, y)`` [m] of the
sole frame's origin and its yaw ``ψ`` [rad]. The sole is a ``length × width`` rectangle centred
on that origin along the sole's forward (x) and left (y) axes, as in
:class:`~gaussqp.contacts.SoleContact`. A :class:`FootstepPlan` is the two start feet and the
steps that follow, feet alternating, each step moving the foot it names; its planners walk
straight (forward, backward, sideways) or turn to a heading (in place or along an arc), and end
with the feet side by side. Derivation: ``docs/derivations.md``, "Walking: footsteps, DCM and
swing feet".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.spatial import ConvexHull

from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector

#: The two feet a plan knows.
FEET = ("left", "right")
#: Default sole (length, width) [m] — a humanoid about 1.5 m tall; the soles of :class:`SoleContact`.
SOLE = (0.20, 0.13)
#: Two footsteps closer than this (m, and rad of yaw) are the same place.
SAME_PLACE = 1e-9


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped to ``(−π, π]``: the shorter way round."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def rotation2(yaw: float) -> np.ndarray:
    """The 2 × 2 rotation by ``yaw`` [rad]: its columns are the forward and left axes."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def other_foot(foot: str) -> str:
    """``"right"`` for ``"left"`` and the other way round."""
    return FEET[1 - FEET.index(foot)]


@dataclass(frozen=True)
class Footstep:
    """A sole's pose on the ground: ``foot`` (``"left"`` or ``"right"``), the sole frame's world
    position ``x, y`` [m] and its yaw [rad]. The numbers are checked by the plan that holds the
    footstep (which names the step)."""

    foot: str
    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        if self.foot not in FEET:
            raise DefinitionError(f"a footstep's foot is 'left' or 'right', got {self.foot!r}")

    @property
    def side(self) -> float:
        """``+1`` for the left foot, ``−1`` for the right: the sign of its lateral offset in a stance frame."""
        return 1.0 if self.foot == "left" else -1.0

    @property
    def position(self) -> np.ndarray:
        """``(x, y)`` [m], world."""
        return np.array([self.x, self.y], dtype=float)

    def to_local(self, point: np.ndarray) -> np.ndarray:
        """A world point ``(x, y)`` in this sole's frame: ``R(ψ)ᵀ (point − position)``."""
        return rotation2(self.yaw).T @ (np.asarray(point, dtype=float) - self.position)

    def corners(self, length: float, width: float) -> np.ndarray:
        """The sole rectangle's four corners (4 × 2, world, counter-clockwise)."""
        half = 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])
        return self.position + half @ rotation2(self.yaw).T

    def is_at(self, other: Footstep) -> bool:
        """Whether ``other`` is the same foot at the same place (within :data:`SAME_PLACE`)."""
        return (self.foot == other.foot and math.hypot(self.x - other.x, self.y - other.y) <= SAME_PLACE
                and abs(wrap_angle(self.yaw - other.yaw)) <= SAME_PLACE)


@dataclass(frozen=True)
class StepLimits:
    """What one step may do, measured in the stance foot's frame (defaults: a humanoid about
    1.5 m tall, legs about 0.7 m).

    ``max_length``: reach, the distance between the two sole origins [m]; ``min_width``,
    ``max_width``: the swing foot's lateral offset towards its own side [m]; ``max_yaw_step``:
    ``|ψ_swing − ψ_stance|`` after landing [rad].
    """

    max_length: float = 0.45
    min_width: float = 0.14
    max_width: float = 0.40
    max_yaw_step: float = math.pi / 4

    def __post_init__(self) -> None:
        for field in fields(self):
            as_scalar(getattr(self, field.name), f"step limit {field.name}", lo=0.0, lo_open=True)
        if self.min_width >= self.max_width:
            raise DefinitionError(f"step limits: min_width ({self.min_width:g} m) must be below max_width "
                                  f"({self.max_width:g} m)")


DEFAULT_LIMITS = StepLimits()


def soles_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex polygons (vertices counter-clockwise) intersect, touching included:
    no edge normal of either separates their projections (the separating axis theorem)."""
    for polygon in (a, b):
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        pa, pb = a @ normals.T, b @ normals.T
        if np.any(pa.max(axis=0) < pb.min(axis=0)) or np.any(pb.max(axis=0) < pa.min(axis=0)):
            return False
    return True


def _check_numbers(label: str, step: object, foot: str | None = None) -> None:
    """Raise naming ``label`` and the foot unless ``step`` is a :class:`Footstep` (of ``foot``)
    with finite numbers."""
    if not isinstance(step, Footstep):
        raise DefinitionError(f"{label} must be a Footstep, got {type(step).__name__}")
    label = f"{label} ({step.foot} foot)"
    if foot is not None and step.foot != foot:
        raise DefinitionError(f"{label} should be the {foot} foot")
    for name in ("x", "y", "yaw"):
        as_scalar(getattr(step, name), f"{label} {name} [{'rad' if name == 'yaw' else 'm'}]")


def _check_step(label: str, swing: Footstep, stance: Footstep, sole: tuple[float, float], limits: StepLimits) -> None:
    """Raise naming ``label`` unless ``swing`` may stand where it is beside ``stance``: on its own
    side, soles apart, the width, reach and relative yaw within ``limits``."""
    local = stance.to_local(swing.position)
    lateral = swing.side * float(local[1])
    beside = f"the {stance.foot} foot"
    if lateral <= 0.0:
        raise DefinitionError(f"{label} crosses to the wrong side of {beside} ({-lateral:.3f} m past its centre line)")
    if soles_overlap(swing.corners(*sole), stance.corners(*sole)):
        raise DefinitionError(f"{label}: its sole overlaps {beside}'s ({sole[0]:g} × {sole[1]:g} m soles, "
                              f"{lateral:.3f} m apart sideways)")
    if not limits.min_width <= lateral <= limits.max_width:
        raise DefinitionError(f"{label} is {lateral:.3f} m beside {beside}, outside [min_width, max_width] = "
                              f"[{limits.min_width:g}, {limits.max_width:g}] m")
    reach = float(np.hypot(*local))
    if reach > limits.max_length:
        raise DefinitionError(f"{label} is {reach:.3f} m from {beside}, longer than the leg allows "
                              f"(max_length {limits.max_length:g} m)")
    turn = abs(wrap_angle(swing.yaw - stance.yaw))
    if turn > limits.max_yaw_step + SAME_PLACE:  # a turn split into equal steps may land on the limit
        raise DefinitionError(f"{label} turns {math.degrees(turn):.1f}° from {beside}, more than max_yaw_step "
                              f"{math.degrees(limits.max_yaw_step):.1f}°")


class FootstepPlan:
    """The start feet and the steps that follow, checked on construction (:meth:`validate`).

    ``start_left``, ``start_right``: where the feet are at ``t = 0``; ``steps``: the footsteps in
    order, feet alternating, each moving the foot it names; ``sole``: (length, width) [m] of both
    soles, for the overlap checks and the support polygons; ``limits``: the :class:`StepLimits`
    every step is held to. Build one with :meth:`straight` or :meth:`turn` and chain with
    :meth:`then_straight` / :meth:`then_turn`; a plan is not changed afterwards (each
    ``then_*`` returns a new one).

    Raises :class:`~gaussqp.DefinitionError` naming the step index and foot (see :meth:`validate`).
    """

    def __init__(self, start_left: Footstep, start_right: Footstep, steps: Sequence[Footstep] = (),
                 sole: tuple[float, float] = SOLE, limits: StepLimits = DEFAULT_LIMITS) -> None:
        dims = as_vector(sole, 2, "footstep plan sole (length, width) [m]")
        if np.any(dims <= 0.0):
            raise DefinitionError(f"footstep plan: the sole's length and width must be > 0, got {dims}")
        if not isinstance(limits, StepLimits):
            raise DefinitionError(f"footstep plan limits must be StepLimits, got {type(limits).__name__}")
        self.start_left = start_left
        self.start_right = start_right
        self.steps: list[Footstep] = list(steps)
        self.sole = (float(dims[0]), float(dims[1]))
        self.limits = limits
        self.validate()

    def validate(self, *, max_length: float | None = None, min_width: float | None = None,
                 max_width: float | None = None, max_yaw_step: float | None = None) -> None:
        """Check the plan against the plan's :class:`StepLimits`, with any limit given here instead.

        Each footstep must have finite numbers; the start feet must be the left and the right foot,
        the left one on the left; steps alternate feet; the swing foot lands (in the stance foot's
        frame) on its own side, its sole not overlapping the stance sole, its lateral offset in
        ``[min_width, max_width]``, its distance from the stance foot at most ``max_length`` and its
        yaw within ``max_yaw_step`` of the stance foot's. Raises
        :class:`~gaussqp.DefinitionError` naming the step index and foot ("start" for the start feet).
        """
        given = {"max_length": max_length, "min_width": min_width, "max_width": max_width,
                 "max_yaw_step": max_yaw_step}
        limits = replace(self.limits, **{name: value for name, value in given.items() if value is not None})
        _check_numbers("start", self.start_left, "left")
        _check_numbers("start", self.start_right, "right")
        _check_step("start (left foot)", self.start_left, self.start_right, self.sole, limits)
        for i, step in enumerate(self.steps):
            _check_numbers(f"step {i}", step)
        for i, (_, landing, stance) in enumerate(self.transitions()):
            label = f"step {i} ({landing.foot} foot)"
            if i and landing.foot == self.steps[i - 1].foot:
                raise DefinitionError(f"{label} moves the {landing.foot} foot again: feet alternate")
            _check_step(label, landing, stance, self.sole, limits)

    def transitions(self) -> list[tuple[Footstep, Footstep, Footstep]]:
        """``(lift_off, touch_down, stance)`` per step: where the moving foot leaves, where it lands,
        and the other foot, standing meanwhile."""
        feet = {"left": self.start_left, "right": self.start_right}
        moves = []
        for step in self.steps:
            moves.append((feet[step.foot], step, feet[other_foot(step.foot)]))
            feet[step.foot] = step
        return moves

    def final(self, foot: str) -> Footstep:
        """Where ``foot`` (``"left"`` / ``"right"``) stands after the last step."""
        start = {"left": self.start_left, "right": self.start_right}.get(foot)
        if start is None:
            raise DefinitionError(f"footstep plan: a foot is 'left' or 'right', got {foot!r}")
        return next((step for step in reversed(self.steps) if step.foot == foot), start)

    def support_polygon(self, feet: Sequence[Footstep]) -> np.ndarray:
        """The convex hull of the soles of ``feet`` (world ``(x, y)`` vertices, counter-clockwise)."""
        corners = np.vstack([foot.corners(*self.sole) for foot in feet])
        return corners[ConvexHull(corners).vertices]

    @classmethod
    def straight(cls, start_left: Footstep, start_right: Footstep, n_steps: int, length: float,
                 lateral: float = 0.0, first: str | None = None, sole: tuple[float, float] = SOLE,
                 limits: StepLimits = DEFAULT_LIMITS) -> FootstepPlan:
        """Walk from the start feet along their heading: see :meth:`then_straight`."""
        return cls(start_left, start_right, (), sole, limits).then_straight(n_steps, length, lateral, first)

    @classmethod
    def turn(cls, start_left: Footstep, start_right: Footstep, heading: float, n_steps: int, radius: float = 0.0,
             first: str | None = None, sole: tuple[float, float] = SOLE,
             limits: StepLimits = DEFAULT_LIMITS) -> FootstepPlan:
        """Turn from the start feet to the world ``heading``: see :meth:`then_turn`."""
        return cls(start_left, start_right, (), sole, limits).then_turn(heading, n_steps, radius, first)

    def then_straight(self, n_steps: int, length: float, lateral: float = 0.0, first: str | None = None) -> FootstepPlan:
        """This plan, then ``n_steps`` steps along the current heading and one that closes the feet.

        The walking frame is the feet's midpoint ``c₀``, their mean yaw ``θ`` and the nominal
        half width ``w`` (half their lateral distance). Each step advances a reference point by
        ``length`` [m] forward (negative: backward); when the stepping foot is on the side of
        ``lateral`` [m] (positive: left) it also moves it ``2·lateral`` sideways, so the leading
        foot steps out to ``2w + 2·lateral`` and the trailing one closes to ``2w`` — ``lateral``
        per step on average. The foot lands at ``c_k ± w`` (its own side), yaw ``θ``. A last step
        brings the trailing foot level with the other at width ``2w`` (dropped when it is already
        there). ``first`` (default: the other foot than the last step's; else the foot on the side
        of ``lateral``, the right one when walking straight) steps first.
        """
        count = _count(n_steps, "straight walk")
        length = as_scalar(length, "straight walk length [m]")
        lateral = as_scalar(lateral, "straight walk lateral [m]")
        left, right = self.final("left"), self.final("right")
        heading, centre, half_width = _walking_frame(left, right)
        first = self._first(first, "left" if lateral > 0.0 else "right")
        forward, leftward = rotation2(heading).T
        poses = []
        for k in range(count):
            foot = first if k % 2 == 0 else other_foot(first)
            sideways = 2.0 * lateral if (lateral > 0.0) == (foot == "left") else 0.0
            centre = centre + length * forward + sideways * leftward
            poses.append((centre, heading))
        return self._then(poses, first, half_width)

    def then_turn(self, heading: float, n_steps: int, radius: float = 0.0, first: str | None = None) -> FootstepPlan:
        """This plan, then ``n_steps`` steps turning to the world ``heading`` [rad] (the shorter way,
        ``Δ = wrap(heading − θ)``) and one that closes the feet.

        The walking frame (midpoint ``c₀``, mean yaw ``θ``, half width ``w``) rotates by ``Δ/n``
        per step about a pivot ``radius`` [m] to the side of the turn (``0``: turning in place about
        the midpoint): ``c_k = o + R(kΔ/n)(c₀ − o)``, ``θ_k = θ + kΔ/n``; step ``k`` puts its foot
        at ``c_k ± w`` (its own side) with yaw ``θ_k``, and a last step puts the other foot beside
        it. ``first`` (default: the other foot than the last step's; else the foot on the side of
        the turn) steps first.
        """
        count = _count(n_steps, "turn")
        heading = as_scalar(heading, "turn heading [rad]")
        radius = as_scalar(radius, "turn radius [m]", lo=0.0)
        left, right = self.final("left"), self.final("right")
        yaw, centre, half_width = _walking_frame(left, right)
        delta = wrap_angle(heading - yaw)
        first = self._first(first, "left" if delta >= 0.0 else "right")
        pivot = centre + math.copysign(radius, delta) * rotation2(yaw)[:, 1]
        poses = [(pivot + rotation2(k * delta / count) @ (centre - pivot), yaw + k * delta / count)
                 for k in range(1, count + 1)]
        return self._then(poses, first, half_width)

    def _first(self, first: str | None, default: str) -> str:
        """The foot that steps first in a new segment: ``first`` if given, else the other foot than
        the last step's, else ``default``."""
        if first is not None:
            if first not in FEET:
                raise DefinitionError(f"footstep plan: first is 'left', 'right' or None, got {first!r}")
            return first
        return other_foot(self.steps[-1].foot) if self.steps else default

    def _then(self, poses: list[tuple[np.ndarray, float]], first: str, half_width: float) -> FootstepPlan:
        """This plan and the steps that put the feet, alternating from ``first``, at ``c_k ± w``
        (yaw ``θ_k``) of each reference pose, then the other foot beside the last one."""
        feet = {"left": self.final("left"), "right": self.final("right")}
        steps = list(self.steps)
        foot = first
        for centre, yaw in poses:
            feet[foot] = _beside(foot, centre, yaw, half_width)
            steps.append(feet[foot])
            foot = other_foot(foot)
        closing = _beside(foot, *poses[-1], half_width)
        if not closing.is_at(feet[foot]):
            steps.append(closing)
        return FootstepPlan(self.start_left, self.start_right, steps, self.sole, self.limits)


def _count(n_steps: int, what: str) -> int:
    """``n_steps`` as a positive whole number, or raise naming ``what``."""
    if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise DefinitionError(f"{what}: n_steps must be a whole number >= 1, got {n_steps!r}")
    return int(n_steps)


def _walking_frame(left: Footstep, right: Footstep) -> tuple[float, np.ndarray, float]:
    """The feet's mean yaw ``θ = atan2(sin ψ_l + sin ψ_r, cos ψ_l + cos ψ_r)``, their midpoint ``c``
    and half their distance along the left axis of ``θ`` (the nominal half width ``w``)."""
    yaw = math.atan2(math.sin(left.yaw) + math.sin(right.yaw), math.cos(left.yaw) + math.cos(right.yaw))
    centre = 0.5 * (left.position + right.position)
    half_width = 0.5 * float(rotation2(yaw)[:, 1] @ (left.position - right.position))
    return yaw, centre, half_width


def _beside(foot: str, centre: np.ndarray, yaw: float, half_width: float) -> Footstep:
    """``foot`` at ``centre ± w`` along the left axis of ``yaw`` (``+`` for the left foot), yaw ``yaw``."""
    sign = 1.0 if foot == "left" else -1.0
    x, y = centre + sign * half_width * rotation2(yaw)[:, 1]
    return Footstep(foot, float(x), float(y), float(yaw))

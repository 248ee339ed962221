"""The walking pattern generator, checked independently of its own formulas: the LIPM by finite
differences and by the textbook pendulum, the ZMP against the support polygon by a point-in-
polygon test written here, the swing feet's boundary conditions, the planners' footsteps by
geometry, and bad plans refused naming the step."""

import math

import numpy as np
import pytest

from gaussqp.errors import DefinitionError
from gaussqp.trajectories import Trajectory
from gaussqp.walking import Footstep, FootstepPlan, SwingTrajectory, WalkPattern

G, Z_C = 9.81, 0.7
OMEGA = math.sqrt(G / Z_C)
SINGLE, DOUBLE, INITIAL, FINAL = 0.8, 0.2, 1.0, 1.5
LEFT, RIGHT = Footstep("left", 0.0, 0.1, 0.0), Footstep("right", 0.0, -0.1, 0.0)
SOLE = (0.20, 0.13)


def walk() -> tuple[FootstepPlan, WalkPattern]:
    """Ten steps forward, a 90° turn in place, stop — on a ground 2 cm up."""
    plan = FootstepPlan.straight(LEFT, RIGHT, 10, 0.25).then_turn(math.pi / 2, 4)
    return plan, WalkPattern(plan, SINGLE, DOUBLE, Z_C, lift_height=0.05, initial_double_support=INITIAL,
                             final_double_support=FINAL, g=G, ground=0.02)


def phases(n_steps: int) -> list[tuple[float, float, str]]:
    """``(start, end, kind)`` of each phase, from the timing rules (not from the module)."""
    out, t = [(0.0, INITIAL, "initial")], INITIAL
    for k in range(n_steps):
        out.append((t, t + SINGLE, "single"))
        t += SINGLE
        span = FINAL if k == n_steps - 1 else DOUBLE
        out.append((t, t + span, "final" if k == n_steps - 1 else "double"))
        t += span
    return out


def inside(point, polygon, tol=1e-12) -> bool:
    """Point in a convex polygon (vertices counter-clockwise): left of (or on) every edge."""
    a = np.asarray(polygon)
    b = np.roll(a, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (point[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (point[0] - a[:, 0])
    return bool(np.all(cross >= -tol))


def margin(point, polygon) -> float:
    """Distance from ``point`` to the nearest edge line of a convex polygon, positive inside."""
    a = np.asarray(polygon)
    edge = np.roll(a, -1, axis=0) - a
    cross = edge[:, 0] * (point[1] - a[:, 1]) - edge[:, 1] * (point[0] - a[:, 0])
    return float(np.min(cross / np.linalg.norm(edge, axis=1)))


def sole_corners(step: Footstep) -> np.ndarray:
    c, s = math.cos(step.yaw), math.sin(step.yaw)
    return np.array([[step.x + c * dx - s * dy, step.y + s * dx + c * dy]
                     for dx in (-SOLE[0] / 2, SOLE[0] / 2) for dy in (-SOLE[1] / 2, SOLE[1] / 2)])


def fd(f, t, h):
    """Central first and second differences of the positions ``f(t).pos``."""
    xm, x0, xp = f(t - h).pos, f(t).pos, f(t + h).pos
    return (xp - xm) / (2 * h), (xp - 2 * x0 + xm) / h**2


def test_com_obeys_the_lipm_by_finite_differences():
    plan, pattern = walk()
    knots = sorted({t for a, b, _ in phases(len(plan.steps)) for t in (a, b)}
                   | {INITIAL / 2, pattern.duration - FINAL / 2})
    h, worst_lipm, worst_vel, worst_acc = 1e-3, 0.0, 0.0, 0.0
    for t in np.linspace(0.0, pattern.duration, 1501)[1:-1]:
        if min(abs(t - k) for k in knots) < 2 * h:
            continue
        vel, acc = fd(pattern.com, t, h)
        s = pattern.com(t)
        worst_lipm = max(worst_lipm, np.abs(acc[:2] - OMEGA**2 * (s.pos[:2] - pattern.zmp(t))).max())
        worst_vel = max(worst_vel, np.abs(vel - s.vel).max())
        worst_acc = max(worst_acc, np.abs(acc - s.acc).max())
        assert s.pos[2] == pytest.approx(Z_C + 0.02) and s.vel[2] == 0.0 and s.acc[2] == 0.0
        np.testing.assert_allclose(pattern.dcm(t), s.pos[:2] + s.vel[:2] / OMEGA, atol=1e-12)
    # measured: 1.5e-6 m/s² (the O(h²) truncation, ω⁴|x − p| h²/12), 2.1e-6 m/s, 1.5e-6 m/s²
    assert worst_lipm < 1e-5 and worst_vel < 1e-5 and worst_acc < 1e-5, (worst_lipm, worst_vel, worst_acc)
    # C²: position, velocity and acceleration agree from both sides of every knot
    for k in knots[1:-1]:
        before, after = pattern.com(k - 1e-9), pattern.com(k + 1e-9)
        for a, b in zip(before, after):
            np.testing.assert_allclose(a, b, atol=1e-7)  # measured 8e-9 (the jerk times 2e-9 s)


def test_zmp_reference_and_dcm_end_condition():
    plan, pattern = walk()
    moves = plan.transitions()
    for k, (start, end, kind) in enumerate(phases(len(plan.steps))):
        mid = 0.5 * (start + end)
        if kind == "single":
            stance = moves[(k - 1) // 2][2]
            for t in (start, mid, end - 1e-9):
                np.testing.assert_allclose(pattern.zmp(t), [stance.x, stance.y], atol=1e-12)
        elif kind == "double":
            a, b = pattern.zmp(start), pattern.zmp(end)
            np.testing.assert_allclose(pattern.zmp(mid), 0.5 * (a + b), atol=1e-12)
            np.testing.assert_allclose(b, moves[k // 2 - 1][1].position, atol=1e-12)  # the new stance
    # the DCM diverges as ξ̇ = ω(ξ − p) (finite differences) and is captured at the end
    for t in np.linspace(0.05, pattern.duration - 0.05, 97):
        rate = (pattern.dcm(t + 1e-5) - pattern.dcm(t - 1e-5)) / 2e-5
        np.testing.assert_allclose(rate, OMEGA * (pattern.dcm(t) - pattern.zmp(t)), atol=1e-5)
    np.testing.assert_allclose(pattern.dcm(pattern.duration), pattern.zmp(pattern.duration), atol=1e-12)


def test_each_segment_is_the_textbook_pendulum():
    """x(s) = p(s) + (x₀ − p₀) cosh ωs + ((ẋ₀ − ṗ)/ω) sinh ωs for p(s) = p₀ + ṗ s (ṗ = 0 in single
    support), and ξ(s) = p + ṗ/ω + (ξ₀ − p₀ − ṗ/ω) e^{ωs}, from the module's state at each phase start."""
    plan, pattern = walk()
    worst = 0.0
    for start, end, kind in phases(len(plan.steps)):
        pieces = [(start, 0.5 * (start + end)), (0.5 * (start + end), end)] if kind in ("initial", "final") \
            else [(start, end)]
        for a, b in pieces:
            s0 = pattern.com(a)
            x0, v0 = s0.pos[:2], s0.vel[:2]
            p0 = pattern.zmp(a)
            rate = (pattern.zmp(b) - p0) / (b - a)
            if kind == "single":
                assert np.abs(rate).max() < 1e-12
            xi0 = x0 + v0 / OMEGA
            for s in np.linspace(0.0, b - a, 9):
                ch, sh = math.cosh(OMEGA * s), math.sinh(OMEGA * s)
                x = p0 + rate * s + (x0 - p0) * ch + (v0 - rate) / OMEGA * sh
                xi = p0 + rate * s + rate / OMEGA + (xi0 - p0 - rate / OMEGA) * math.exp(OMEGA * s)
                worst = max(worst, np.abs(pattern.com(a + s).pos[:2] - x).max(), np.abs(pattern.dcm(a + s) - xi).max())
    assert worst < 1e-12, worst  # measured 8.9e-15 m


def test_com_starts_and_ends_at_rest():
    plan, pattern = walk()
    start = 0.5 * (LEFT.position + RIGHT.position)
    final = 0.5 * (plan.final("left").position + plan.final("right").position)
    for t in (-1.0, 0.0):
        s = pattern.com(t)
        np.testing.assert_allclose(s.pos[:2], start, atol=1e-15)
        assert np.abs(s.vel).max() < 1e-15 and np.abs(s.acc).max() < 1e-15
    np.testing.assert_allclose(pattern.zmp(0.0), start, atol=1e-15)
    for t in (pattern.duration, pattern.duration + 3.0):
        s = pattern.com(t)
        # measured: 4e-16 m, 8e-16 m/s, 3e-15 m/s² — the end is exact, not an exponential tail
        assert np.abs(s.pos[:2] - final).max() < 1e-9 and np.abs(s.vel).max() < 1e-9 and np.abs(s.acc).max() < 1e-9
    # from a CoM off the midpoint, still at rest
    offset = WalkPattern(plan, SINGLE, DOUBLE, Z_C, com_start=(0.03, -0.02))
    s = offset.com(0.0)
    np.testing.assert_allclose(s.pos[:2], [0.03, -0.02], atol=1e-15)
    assert np.abs(s.vel).max() < 1e-12 and np.abs(s.acc).max() < 1e-12


def ground_feet(plan: FootstepPlan, pattern: WalkPattern, t: float) -> dict[str, Footstep]:
    """The feet on the ground at ``t`` and where, from the events and the plan: a foot is in the
    air from its lift-off (included) to its touch-down (excluded)."""
    feet = {"left": plan.start_left, "right": plan.start_right}
    lift_offs = [e for e in pattern.events if e[1] == "lift_off"]
    touch_downs = [e for e in pattern.events if e[1] == "touch_down"]
    for step, lift_off, touch_down in zip(plan.steps, lift_offs, touch_downs):
        assert lift_off[2] == touch_down[2] == step.foot
        if touch_down[0] <= t:
            feet[step.foot] = step
        elif lift_off[0] <= t:
            del feet[step.foot]
    return feet


def test_com_and_feet_are_trajectories_for_tasks():
    _, pattern = walk()
    targets = [pattern.com_trajectory(), pattern.foot("left"), pattern.foot("right")]
    assert all(isinstance(target, Trajectory) and target.dim == 3 for target in targets)
    for t in (0.0, 3.3, pattern.duration):
        for a, b in zip(targets[0](t), pattern.com(t)):
            np.testing.assert_array_equal(a, b)


def test_zmp_stays_in_the_support_polygon():
    plan, pattern = walk()
    worst = math.inf
    for t in np.arange(0.0, pattern.duration + 1e-9, 0.005):
        feet = ground_feet(plan, pattern, t)
        assert pattern.support(t) == tuple(feet)
        polygon = pattern.support_polygon(t)
        corners = np.vstack([sole_corners(step) for step in feet.values()])
        assert all(inside(c, polygon, 1e-9) for c in corners)  # it covers the soles ...
        assert all(np.min(np.linalg.norm(corners - v, axis=1)) < 1e-12 for v in polygon)  # ... with their corners
        p = pattern.zmp(t)
        assert inside(p, polygon), t
        worst = min(worst, margin(p, polygon))
    assert worst > 0.06, worst  # measured 0.065 m from the nearest edge: half a sole's width


def test_events_and_steps_completed():
    plan, pattern = walk()
    expected = []
    for k, (start, end, kind) in enumerate(phases(len(plan.steps))):
        if kind == "single":
            foot = plan.steps[(k - 1) // 2].foot
            expected += [(start, "lift_off", foot), (end, "touch_down", foot)]
            assert pattern.steps_completed(start + 0.1) == (k - 1) // 2
            assert pattern.steps_completed(end) == (k - 1) // 2 + 1
    assert [(kind, foot) for _, kind, foot in pattern.events] == [(kind, foot) for _, kind, foot in expected]
    np.testing.assert_allclose([t for t, _, _ in pattern.events], [t for t, _, _ in expected], atol=1e-12)
    assert pattern.duration == pytest.approx(INITIAL + len(plan.steps) * SINGLE + (len(plan.steps) - 1) * DOUBLE + FINAL)


def test_swing_boundary_conditions_apex_and_smoothness():
    lift, land = Footstep("right", 0.1, -0.1, 0.0), Footstep("right", 0.6, -0.12, 0.3)
    swing = SwingTrajectory(lift, land, t0=2.0, duration=0.8, height=0.06, ground=0.02)
    for t, pose in ((1.0, lift), (2.0, lift), (2.8, land), (4.0, land)):
        s = swing(t)
        np.testing.assert_allclose(s.pos, [pose.x, pose.y, 0.02], atol=1e-15)
        assert np.abs(s.vel).max() < 1e-12 and np.abs(s.acc).max() < 1e-12
    times = np.linspace(2.0, 2.8, 801)
    heights = np.array([swing(t).pos[2] for t in times])
    assert heights.max() == pytest.approx(0.08, abs=1e-15) and times[heights.argmax()] == pytest.approx(2.4)
    assert heights.min() >= 0.02 - 1e-15
    for t in np.linspace(2.01, 2.79, 40):
        vel, acc = fd(swing, t, 1e-4)
        np.testing.assert_allclose(vel, swing(t).vel, atol=1e-6)
        np.testing.assert_allclose(acc, swing(t).acc, atol=1e-4)
    # C² across lift-off and touch-down: finite-difference accelerations tend to zero on both sides
    for join in (2.0, 2.8):
        for side in (-1.0, 1.0):
            _, acc = fd(swing, join + side * 2e-4, 1e-4)
            # measured 0.0117 m/s² (the jerk 60Δ/T³ times 2e-4 s); a C¹ profile such as 16hτ²(1 − τ)²
            # would jump by 32h/T² = 3 m/s²
            assert np.abs(acc).max() < 0.02, (join, side, acc)


def test_walk_feet_hold_in_stance_and_swing_between_footsteps():
    plan, pattern = walk()
    for foot in ("left", "right"):
        trajectory = pattern.foot(foot)
        for t in np.linspace(0.0, pattern.duration, 733):
            s = trajectory(t)
            if foot in pattern.support(t):
                step = trajectory.footstep(t)
                np.testing.assert_allclose(s.pos, [step.x, step.y, 0.02], atol=1e-12)
                assert np.abs(s.vel).max() < 1e-12
            else:
                assert s.pos[2] > 0.02 or min(abs(t - e[0]) for e in pattern.events) < 1e-12
        for time, _, f in pattern.events:
            if f == foot:
                for side in (-1.0, 1.0):
                    _, acc = fd(trajectory, time + side * 2e-4, 1e-4)
                    assert np.abs(acc).max() < 0.02  # measured 0.0117 m/s²
        final = trajectory(pattern.duration + 1.0).pos
        np.testing.assert_allclose(final[:2], plan.final(foot).position, atol=1e-12)


def test_turning_step_interpolates_yaw_the_short_way():
    lift, land = Footstep("left", 0.0, 0.1, math.radians(170)), Footstep("left", 0.05, 0.15, math.radians(-160))
    swing = SwingTrajectory(lift, land, 0.0, 1.0, 0.05)
    yaws = [math.atan2(swing.rotation(t)[0][1, 0], swing.rotation(t)[0][0, 0]) % (2 * math.pi)
            for t in np.linspace(0.0, 1.0, 101)]
    assert yaws[0] == pytest.approx(math.radians(170)) and yaws[-1] == pytest.approx(math.radians(200))
    assert np.all(np.diff(yaws) >= -1e-12)  # through 180°, not back through 0
    h = 1e-5
    for t in np.linspace(0.05, 0.95, 19):
        R, w, dw = swing.rotation(t)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        Rdot = (swing.rotation(t + h)[0] - swing.rotation(t - h)[0]) / (2 * h)
        S = Rdot @ R.T
        np.testing.assert_allclose([S[2, 1], S[0, 2], S[1, 0]], w, atol=1e-8)
        np.testing.assert_allclose((swing.rotation(t + h)[1] - swing.rotation(t - h)[1]) / (2 * h), dw, atol=1e-5)
    for t in (0.0, 1.0):
        _, w, dw = swing.rotation(t)
        assert np.abs(w).max() < 1e-15 and np.abs(dw).max() < 1e-15


def together(plan: FootstepPlan, heading: float, width: float = 0.2) -> None:
    """The plan ends with the feet side by side at ``width``, both at ``heading``."""
    left, right = plan.final("left"), plan.final("right")
    assert left.yaw == pytest.approx(heading) and right.yaw == pytest.approx(heading)
    local = np.array([[math.cos(heading), math.sin(heading)], [-math.sin(heading), math.cos(heading)]]) @ (
        left.position - right.position)
    np.testing.assert_allclose(local, [0.0, width], atol=1e-12)


def test_straight_forward_backward_sideways():
    forward = FootstepPlan.straight(LEFT, RIGHT, 4, 0.2)
    assert [s.foot for s in forward.steps] == ["right", "left", "right", "left", "right"]
    np.testing.assert_allclose([(s.x, s.y, s.yaw) for s in forward.steps],
                               [(0.2, -0.1, 0), (0.4, 0.1, 0), (0.6, -0.1, 0), (0.8, 0.1, 0), (0.8, -0.1, 0)], atol=1e-12)
    together(forward, 0.0)
    backward = FootstepPlan.straight(LEFT, RIGHT, 3, -0.15, first="left")
    assert backward.steps[0].foot == "left" and backward.final("left").x == pytest.approx(-0.45)
    together(backward, 0.0)
    sideways = FootstepPlan.straight(LEFT, RIGHT, 4, 0.0, lateral=0.05)
    assert sideways.steps[0].foot == "left"  # the foot on the side of motion leads
    widths = [abs(land.y - stance.y) for _, land, stance in sideways.transitions()]
    np.testing.assert_allclose(widths, [0.3, 0.2, 0.3, 0.2], atol=1e-12)
    assert len(sideways.steps) == 4  # already together: no closing step
    np.testing.assert_allclose(0.5 * (sideways.final("left").position + sideways.final("right").position), [0, 0.2],
                               atol=1e-12)
    together(sideways, 0.0)
    # along the feet's mean heading, not the world x axis
    c, s = math.cos(0.5), math.sin(0.5)
    yawed_left, yawed_right = Footstep("left", -0.1 * s, 0.1 * c, 0.5), Footstep("right", 0.1 * s, -0.1 * c, 0.5)
    diagonal = FootstepPlan.straight(yawed_left, yawed_right, 2, 0.2)
    np.testing.assert_allclose(diagonal.final("left").position - yawed_left.position, [0.4 * c, 0.4 * s], atol=1e-12)
    together(diagonal, 0.5)


def test_turn_in_place_and_along_an_arc_to_ninety_degrees():
    in_place = FootstepPlan.turn(LEFT, RIGHT, math.pi / 2, 4)
    assert in_place.steps[0].foot == "left"  # the foot on the side of the turn leads
    together(in_place, math.pi / 2)
    np.testing.assert_allclose(0.5 * (in_place.final("left").position + in_place.final("right").position), [0, 0],
                               atol=1e-12)
    yaws = [s.yaw for s in in_place.steps]
    assert np.all(np.diff(yaws) >= 0) and len(in_place.steps) == 5
    arc = FootstepPlan.turn(LEFT, RIGHT, math.pi / 2, 6, radius=1.0)
    together(arc, math.pi / 2)
    np.testing.assert_allclose(0.5 * (arc.final("left").position + arc.final("right").position), [1.0, 1.0],
                               atol=1e-12)
    right_turn = FootstepPlan.turn(LEFT, RIGHT, -math.pi / 2, 4)
    assert right_turn.steps[0].foot == "right"
    together(right_turn, -math.pi / 2)


def test_chained_plan_walks_turns_and_stops_with_feet_together():
    plan = FootstepPlan.straight(LEFT, RIGHT, 10, 0.25).then_turn(math.pi / 2, 4).then_straight(2, 0.2)
    feet = [s.foot for s in plan.steps]
    assert all(a != b for a, b in zip(feet, feet[1:]))
    assert len(plan.steps) == 11 + 5 + 3
    together(plan, math.pi / 2)
    np.testing.assert_allclose(0.5 * (plan.final("left").position + plan.final("right").position), [2.5, 0.4],
                               atol=1e-12)
    WalkPattern(plan, SINGLE, DOUBLE, Z_C)  # and it is walkable


@pytest.mark.parametrize("steps, match", [
    ([Footstep("right", 0.5, -0.1, 0.0)], r"step 0 \(right foot\) is 0\.539 m from the left foot, longer than the leg"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("left", 0.3, -0.02, 0.0)], r"step 1 \(left foot\): its sole overlaps"),
    ([Footstep("right", 0.2, 0.2, 0.0)], r"step 0 \(right foot\) crosses to the wrong side of the left foot"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("left", 0.4, 0.1, 1.2)], r"step 1 \(left foot\) turns 68\.8°"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("left", 0.4, 0.45, 0.0)], r"step 1 \(left foot\) is 0\.550 m beside"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("right", 0.4, -0.1, 0.0)], r"step 1 \(right foot\) moves the right "
                                                                             r"foot again"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("left", float("nan"), 0.1, 0.0)],
     r"step 1 \(left foot\) x \[m\] must be finite"),
    ([Footstep("right", 0.2, -0.1, 0.0), Footstep("left", 0.4, 0.1, float("inf"))],
     r"step 1 \(left foot\) yaw \[rad\] must be finite"),
])
def test_bad_plans_are_refused_naming_the_step(steps, match):
    with pytest.raises(DefinitionError, match=match):
        FootstepPlan(LEFT, RIGHT, steps)


def test_validate_with_tighter_limits_and_bad_planner_input():
    plan = FootstepPlan.straight(LEFT, RIGHT, 3, 0.25)
    plan.validate()
    with pytest.raises(DefinitionError, match=r"step 0 \(right foot\) is 0\.320 m from the left foot"):
        plan.validate(max_length=0.3)
    with pytest.raises(DefinitionError, match=r"step 0 \(left foot\) turns 22\.5°"):
        FootstepPlan.turn(LEFT, RIGHT, math.pi / 2, 4).validate(max_yaw_step=0.3)
    with pytest.raises(DefinitionError, match=r"step 0 \(left foot\): its sole overlaps the right foot's"):
        FootstepPlan.turn(LEFT, RIGHT, math.pi / 2, 2)  # 45° in place: the heels collide
    with pytest.raises(DefinitionError, match="start"):
        FootstepPlan(Footstep("left", 0.0, 0.0, 0.0), RIGHT)
    with pytest.raises(DefinitionError, match=r"start \(right foot\) should be the left foot"):
        FootstepPlan(RIGHT, RIGHT)
    with pytest.raises(DefinitionError, match="n_steps"):
        FootstepPlan.straight(LEFT, RIGHT, 0, 0.2)
    with pytest.raises(DefinitionError, match=r"step 0 \(right foot\) is 0\.642 m"):
        FootstepPlan.straight(LEFT, RIGHT, 2, 0.61)
    with pytest.raises(DefinitionError, match="left' or 'right"):
        Footstep("middle", 0.0, 0.0, 0.0)


@pytest.mark.parametrize("field", ["step_duration", "double_support", "initial_double_support",
                                   "final_double_support"])
@pytest.mark.parametrize("value", [0.0, -0.5, float("nan")])
def test_bad_timings_are_refused_naming_which(field, value):
    timing = {"step_duration": SINGLE, "double_support": DOUBLE, "initial_double_support": INITIAL,
              "final_double_support": FINAL} | {field: value}
    with pytest.raises(DefinitionError, match=field):
        WalkPattern(FootstepPlan.straight(LEFT, RIGHT, 2, 0.2), com_height=Z_C, **timing)


def test_too_short_a_double_support_to_start_or_stop_at_rest_is_refused():
    plan = FootstepPlan.straight(LEFT, RIGHT, 4, 0.25)
    with pytest.raises(DefinitionError, match=r"outside the support polygon; lengthen initial_double_support"):
        WalkPattern(plan, SINGLE, DOUBLE, Z_C, initial_double_support=0.2)
    with pytest.raises(DefinitionError, match=r"outside the support polygon; lengthen final_double_support"):
        WalkPattern(plan, SINGLE, DOUBLE, Z_C, final_double_support=0.2)
    with pytest.raises(DefinitionError, match="com_start"):
        WalkPattern(plan, SINGLE, DOUBLE, Z_C, com_start=(0.3, 0.0))

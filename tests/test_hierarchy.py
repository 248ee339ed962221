"""Strict priorities: the null-space cascade (hierarchy.solve; without bounds, hierarchy.closed_form)
is lexicographically optimal — each level's cost equals that of an independent reference
(tests/lexref.py) level by level, with bounds that bind, by our active-set solver and by DAQP's
hierarchical mode; a lower level never worsens a higher one; with weights only, the weighted QP."""

import lexref  # the independent reference (tests/lexref.py)
import numpy as np
import pytest
from conftest import examples
from hypothesis import given, settings
from hypothesis import strategies as st

import gaussqp
from gaussqp import hierarchy, solvers
from gaussqp.hierarchy import Level

#: Level costs of the library's cascade above the independent reference's (tests/lexref.py),
#: relative to 1 + cost: measured ≤ 7.6e-9 over 800 random bounded hierarchies.
LEVEL_TOL = 3e-8


def null_space(A, tol=1e-10):
    if A.shape[0] == 0:
        return np.eye(A.shape[1])
    U, s, Vt = np.linalg.svd(A)
    rank = int(np.sum(s > tol * max(1.0, s[0] if s.size else 0.0)))
    return Vt[rank:].T


def independent_check(levels, z, tol):
    """Level by level, the best any z in the optimal set of the levels above can do, by an
    explicit parametrisation z = z_prev + N y (numpy lstsq), against what z achieves."""
    n = z.size
    base, N = np.zeros(n), np.eye(n)
    for lv in levels:
        if N.shape[1] == 0:
            break
        y = np.linalg.lstsq(lv.C @ N, lv.e - lv.C @ base, rcond=None)[0]
        best = lv.C @ (base + N @ y) - lv.e
        got = lv.C @ z - lv.e
        assert np.linalg.norm(got) <= np.linalg.norm(best) + tol * (1 + np.linalg.norm(lv.e)), lv.priority
        base = base + N @ y
        N = N @ null_space(lv.C @ N)
    # last level: least norm among the lexicographic optima
    assert np.linalg.norm(z) <= np.linalg.norm(base - N @ (N.T @ base)) + tol * (1 + np.linalg.norm(z))


@st.composite
def random_hierarchy(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    n = draw(st.integers(3, 9))
    levels = []
    for k in range(draw(st.integers(1, 4))):
        rows = draw(st.integers(1, n))
        C = rng.normal(size=(rows, n))
        if rows > 1 and draw(st.booleans()):  # a rank-deficient level
            C[-1] = C[0] * 0.5
        levels.append(Level(k, C, rng.normal(size=rows), [f"task{k}"]))
    return n, levels


@settings(max_examples=examples(60), deadline=None)
@given(problem=random_hierarchy())
def test_cascade_is_the_nested_pseudo_inverse_without_bounds(problem):
    """No inequality: the closed form is the nested pseudo-inverse (numpy lstsq in explicit null
    spaces), and the QP path on every level backend returns the same z."""
    n, levels = problem
    z_cf, _ = hierarchy.closed_form(levels, None, None, n)
    independent_check(levels, z_cf, 1e-8)
    res = hierarchy.solve(2.0 * np.eye(n), None, None, None, None, None, levels)
    assert res.found, res.status
    np.testing.assert_allclose(res.z, z_cf, atol=1e-12 * (1 + np.linalg.norm(z_cf)))
    assert not any(r.active for r in res.levels)  # no inequality: no working row
    # DAQP's hierarchical mode weighs each row's residual by 1/‖row‖: the same answer once every
    # level's rows have unit norm (where they are independent: dependent ones reach DAQP reduced)
    if any(np.linalg.matrix_rank(lv.C) < lv.C.shape[0] for lv in levels):
        return
    unit = unit_rows(levels)
    other = hierarchy.Hierarchy("daqp").solve(2.0 * np.eye(n), None, None, None, None, None, unit)
    z_unit, _ = hierarchy.closed_form(unit, None, None, n)
    np.testing.assert_allclose(other.z, z_unit, atol=1e-6 * (1 + np.linalg.norm(z_unit)))


def unit_rows(levels):
    """The same levels with every row scaled to unit norm (what DAQP's hierarchical mode minimises)."""
    out = []
    for lv in levels:
        w = 1.0 / np.linalg.norm(lv.C, axis=1)
        out.append(Level(lv.priority, w[:, None] * lv.C, w * lv.e, lv.tasks))
    return out


def as_reference(levels):
    return [{"C": lv.C, "e": lv.e} | ({} if lv.G is None else {"G": lv.G, "lo": lv.lo, "hi": lv.hi}) for lv in levels]


def assert_lexicographic(z, n, E, e, G, lo, hi, levels, tol=LEVEL_TOL):
    """The independent reference (tests/lexref.py), two ways: level 0 against its own cascade's
    optimum (nothing above it to bias it), and every level against ``check_levels`` — the best
    exactly feasible point that keeps the levels above at ``z``'s values. (Its cascade's lower
    levels are no yardstick: kept to 1e-9 slabs, it gives up ~1e-9 on a level to gain ~1e-6 on the
    next — seen on these random boxes.)"""
    reference = as_reference(levels)
    got = lexref.level_costs(z, reference)
    _, ref_costs = lexref.lexicographic(n, E, e, G, lo, hi, reference)
    assert got[0] <= ref_costs[0] + tol * (1 + ref_costs[0]), f"level 0: cost {got[0]:.12g}, reference {ref_costs[0]:.12g}"
    best = lexref.check_levels(z, n, E, e, G, lo, hi, reference)
    for k, (g, b) in enumerate(zip(got, best)):
        assert g <= b + tol * (1 + b), f"level {k}: cost {g:.12g}, best feasible point keeping the levels above {b:.12g}"


def binding_box(n, levels):
    """The effort Hessian and a box ``|z_i| ≤ w`` that cuts the unbounded optimum (w: half its largest entry)."""
    z_free, _ = hierarchy.closed_form(levels, None, None, n)
    width = 0.5 * np.abs(z_free).max() + 0.05
    return 2.0 * np.eye(n), np.eye(n), np.full(n, -width), np.full(n, width)


@settings(max_examples=examples(40), deadline=None)
@given(problem=random_hierarchy())
def test_with_bounds_every_level_is_the_reference_optimum(problem):
    """Box bounds that bind: our active-set solver stays in the box, every level's cost is the
    independent reference's, every level exact on its working set (stationarity ≤ 1e-12,
    measured ≤ 1.3e-15 over 150 problems); DAQP's hierarchical mode is the reference's optimum of
    the levels with unit rows, the problem it poses (levels within 1e-6: its own tolerances)."""
    n, levels = problem
    P, G, lo, hi = binding_box(n, levels)
    res = hierarchy.solve(P, None, None, G, lo, hi, levels)
    assert res.found, res.status
    assert np.all(res.z <= hi + 1e-9) and np.all(res.z >= lo - 1e-9)
    assert_lexicographic(res.z, n, None, None, G, lo, hi, levels)
    assert all(r.stationarity <= 1e-12 and r.status == "optimal" for r in res.levels)
    if any(np.linalg.matrix_rank(lv.C) < lv.C.shape[0] for lv in levels):
        return  # (dependent rows reach DAQP reduced: another weighting)
    unit = unit_rows(levels)  # (DAQP's hierarchical mode: each row's residual over its norm)
    other = hierarchy.Hierarchy("daqp").solve(P, None, None, G, lo, hi, unit)
    assert other.found, other.status
    assert_lexicographic(other.z, n, None, None, G, lo, hi, unit, tol=1e-6)


def seeded_hierarchy(seed, n, rows):
    """The problem ``random_hierarchy`` draws for rng seed ``seed``, size ``n``, the given rows per
    level and no rank-deficient level (to replay a failure outside hypothesis)."""
    rng = np.random.default_rng(seed)
    levels = []
    for k, r in enumerate(rows):
        C = rng.normal(size=(r, n))
        levels.append(Level(k, C, rng.normal(size=r), [f"task{k}"]))
    return n, levels


def test_with_bounds_the_case_the_wide_search_found():
    """Found by the wide search (HYPOTHESIS_PROFILE=wide, ~1 run in 85 of the default size hits
    such a case; shrunk to rng seed 2, n = 4, levels of 1, 2 and 4 rows): the cascade's level 2
    cost 7.7520807387 against 7.75207973145 for the best feasible point that keeps levels 0 and 1
    at the answer's values — 1.3e-7 relative, above LEVEL_TOL (3e-8)."""
    n, levels = seeded_hierarchy(2, 4, (1, 2, 4))
    P, G, lo, hi = binding_box(n, levels)
    res = hierarchy.solve(P, None, None, G, lo, hi, levels)
    assert res.found, res.status
    assert np.all(res.z <= hi + 1e-9) and np.all(res.z >= lo - 1e-9)
    assert_lexicographic(res.z, n, None, None, G, lo, hi, levels)


def test_the_published_toy():
    """DAQP's published hierarchical example: x0 + x1 = 1; then x0 = 2; then x1 = 2 (conflicting) gives (2, −1)."""
    levels = [Level(0, np.array([[1.0, 1.0]]), np.array([1.0]), ["a"]),
              Level(1, np.array([[1.0, 0.0]]), np.array([2.0]), ["b"]),
              Level(2, np.array([[0.0, 1.0]]), np.array([2.0]), ["c"])]
    z, ranks = hierarchy.closed_form(levels, None, None, 2)
    np.testing.assert_allclose(z, [2.0, -1.0], atol=1e-12)
    assert ranks == [1, 1, 0]
    box = np.eye(2), np.full(2, -5.0), np.full(2, 5.0)
    res = hierarchy.solve(2 * np.eye(2), None, None, *box, levels)
    np.testing.assert_allclose(res.z, [2.0, -1.0], atol=1e-12)


def test_weights_only_is_the_weighted_qp(rng):
    """One level holding the soft tasks (weights) and the effort rows equals today's weighted QP."""
    n = 6
    C1, e1, C2, e2 = rng.normal(size=(2, n)), rng.normal(size=2), rng.normal(size=(3, n)), rng.normal(size=3)
    w1, w2 = 3.0, 0.2
    level = Level(0, np.vstack([np.sqrt(w1) * C1, np.sqrt(w2) * C2, np.eye(n)]),
                  np.concatenate([np.sqrt(w1) * e1, np.sqrt(w2) * e2, np.zeros(n)]), ["t1", "t2", "effort"])
    z, _ = hierarchy.closed_form([level], None, None, n)
    H = np.eye(n) + w1 * C1.T @ C1 + w2 * C2.T @ C2
    np.testing.assert_allclose(z, np.linalg.solve(H, w1 * C1.T @ e1 + w2 * C2.T @ e2), atol=1e-10)


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def talos_controller(talos, priorities: bool, solver="auto", reach=(1.2, -0.9, 1.5)):
    from gaussqp.constraints import TorqueBounds
    from gaussqp.contacts import SoleContact
    from gaussqp.tasks import CoMTask, PostureTask

    talos.update(talos.q_rest, np.zeros(talos.nv))
    c0 = talos.com().copy()
    feet = [SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")]
    level = (lambda k: {"priority": k}) if priorities else (lambda k: {"weight": [1.0, 1e-1, 1e-3][k]})
    tasks = [CoMTask(c0[:2], kp=100, kd=20, axes="xy", **level(0)),
             gaussqp.FramePositionTask("gripper_right_base_link", reach, kp=30, name="hand", **level(1)),
             PostureTask(kp=10, **level(2))]
    return gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=[TorqueBounds()], solver=solver, on_infeasible="relax")


def test_talos_hierarchy_is_the_reference_optimum(talos):
    """Balance above an out-of-reach hand above posture, with torque bounds and both wrench cones
    (the closed form of the same levels is infeasible here: the hand pulls the centre of pressure
    out of the soles): no level's cost above the independent reference's exactly feasible bound
    (``lexref.check_levels``)."""
    rng = np.random.default_rng(3)
    q = talos.configuration(talos.q_rest)
    v = rng.normal(0, 0.05, talos.nv)
    ctrl = talos_controller(talos, True)
    cmd = ctrl.compute(q, v, 0.0)
    assert cmd.path == "hierarchy (active-set)", cmd.path
    assert [r.tasks for r in cmd.levels] == [["com"], ["hand"], ["posture"]] and any(r.active for r in cmd.levels)
    assert cmd.residuals["com"] < 1e-6  # balance is met exactly: the hand cannot spoil it
    assert np.all(np.abs(cmd.u) <= talos.u_max * (1 + 1e-9))
    problem = ctrl.problem(q, v, 0.0)
    z = np.linalg.solve(problem.L, cmd.u - problem.u1)
    levels = as_reference(problem.levels)
    best = lexref.check_levels(z, z.size, problem.E, problem.e, problem.G, problem.lo, problem.hi, levels)
    assert "fallback" not in lexref.last_check[:2]  # (posture, at a degenerate vertex, it may not solve)
    for k, (got, bound) in enumerate(zip(lexref.level_costs(z, levels), best)):
        assert got <= bound + 1e-8 * (1 + bound), f"level {k}: {got:.12g} > reference {bound:.12g}"


def test_a_lower_level_never_worsens_a_higher_one(talos):
    """Adding the hand level below balance leaves balance's residual as it was."""
    q, v = talos.q_rest, np.zeros(talos.nv)
    with_hand = talos_controller(talos, True).compute(q, v, 0.0)
    assert with_hand.residuals["com"] < 1e-8
    assert with_hand.residuals["hand"] > 0.1  # the target is out of reach: the hand does what it can


def test_a_level_friction_cannot_meet_keeps_its_best_below_any_lower_level(talos):
    """Balance asked for c̈ = (0, 5, 0) m/s² (the CoM 5 cm off, kp = 100), more than the soles'
    friction (μ = 0.3) gives: the best is c̈_z = a = μ(5 − μg)/(1 + μ²) to press harder and
    c̈_y = μ(g + a) (the moment is free: angular momentum), residual √((5 − μ(g + a))² + a²) =
    1.97025 m/s² — written here from Coulomb's law, met to 1e-12 (measured 1e-15) with the
    out-of-reach hand below it and without it: a lower level never worsens a higher one, even
    when the higher one is not met."""
    from gaussqp.constraints import TorqueBounds
    from gaussqp.contacts import SoleContact
    from gaussqp.tasks import CoMTask, PostureTask

    talos.update(talos.q_rest, np.zeros(talos.nv))
    c0 = talos.com().copy()

    def command(hand):
        feet = [SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")]
        tasks = [CoMTask(c0 + [0.0, 0.05, 0.0], kp=100, kd=20, priority=0), PostureTask(kp=10, priority=2)]
        if hand:
            tasks.append(gaussqp.FramePositionTask("gripper_right_base_link", (1.2, -0.9, 1.5), kp=30, name="hand",
                                                   priority=1))
        ctrl = gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                                  contacts=feet, constraints=[TorqueBounds()])
        return ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)

    mu, g = 0.3, 9.81
    a = mu * (5.0 - mu * g) / (1 + mu**2)
    best = np.sqrt((5.0 - mu * (g + a)) ** 2 + a**2)
    with_hand, alone = command(True), command(False)
    assert with_hand.levels[0].active and with_hand.residuals["hand"] > 1.0
    assert with_hand.residuals["com"] == pytest.approx(best, abs=1e-12)
    assert alone.residuals["com"] == pytest.approx(best, abs=1e-12)


def test_weighted_hand_spoils_balance_where_priorities_do_not(talos):
    """The hand weighted like balance pulls the CoM off its target; above it, balance holds."""
    q, v = talos.q_rest, np.zeros(talos.nv)
    strict = talos_controller(talos, True).compute(q, v, 0.0)
    weighted = talos_controller(talos, False).compute(q, v, 0.0)
    assert strict.residuals["com"] < 1e-12  # measured 3e-15
    assert weighted.residuals["com"] > 0.1  # measured 0.277 m/s²
    assert strict.residuals["hand"] < weighted.residuals["hand"]  # (and the hand gains: 10.9 against 28.5)


def test_inequalities_can_sit_at_a_level(panda):
    """Torque bounds above a hand task that needs more: the bounds hold and the hand does what it
    can; the same bounds below the hand: the hand is met and the bounds' violation minimised."""
    from gaussqp.constraints import TorqueBounds

    def controller(hand_level, bounds_level):
        hand = gaussqp.FramePositionTask("panda_hand", [0.6, 0.3, 0.2], kp=200.0, priority=hand_level)
        return gaussqp.Controller(panda, [hand], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                                  constraints=[TorqueBounds().at_level(bounds_level)])

    q, v = panda.q_rest, np.zeros(7)
    above = controller(1, 0).compute(q, v, 0.0)
    assert np.all(np.abs(above.u) <= panda.u_max * (1 + 1e-7)) and above.residuals["panda_hand"] > 1.0
    below = controller(0, 1).compute(q, v, 0.0)
    assert below.residuals["panda_hand"] < 1e-8 and np.max(np.abs(below.u) / panda.u_max) > 1.0
    # the violation is the least any exact answer leaves: no z meeting the hand has a smaller one
    problem = controller(0, 1).problem(q, v, 0.0)
    hand_rows = problem.levels[0]
    z = np.linalg.solve(problem.L, below.u - problem.u1)
    bounds = problem.levels[1]
    excess = np.maximum(bounds.G @ z - bounds.hi, bounds.lo - bounds.G @ z).clip(min=0)
    res = solvers.run(solvers.backend("clarabel"), 2 * np.eye(7) * 1e-9, np.zeros(7), hand_rows.C, hand_rows.e,
                      bounds.G, bounds.lo - excess - 1e-9, bounds.hi + excess + 1e-9)
    assert res.found  # the minimised excess is feasible with the hand met …
    shrunk = 0.9 * excess
    tighter = solvers.run(solvers.backend("clarabel"), 2 * np.eye(7) * 1e-9, np.zeros(7), hand_rows.C, hand_rows.e,
                          bounds.G, bounds.lo - shrunk, bounds.hi + shrunk)
    assert not tighter.found or np.linalg.norm(tighter.z) > 0 and np.any(
        np.maximum(bounds.G @ tighter.z - bounds.hi, bounds.lo - bounds.G @ tighter.z) > shrunk + 1e-6)


@settings(max_examples=examples(40), deadline=None)
@given(problem=random_hierarchy())
def test_lower_levels_never_worsen_higher_ones_with_bounds(problem):
    """Each level's residual is the same whether or not the levels below it are in the stack
    (with binding box bounds)."""
    n, levels = problem
    P, G, lo, hi = binding_box(n, levels)
    full = hierarchy.solve(P, None, None, G, lo, hi, levels)
    assert full.found, full.status
    for j in range(len(levels)):
        head = hierarchy.solve(P, None, None, G, lo, hi, levels[:j + 1])
        assert head.found, head.status
        lv = levels[j]
        r_full, r_head = np.linalg.norm(lv.C @ full.z - lv.e), np.linalg.norm(lv.C @ head.z - lv.e)
        assert abs(r_full - r_head) <= 1e-10 * (1 + r_head), j  # measured ≤ 7e-14 over 150 random problems


def test_levels_follow_their_priority_numbers_not_the_list_order(talos):
    """The same stack listed in another order and numbered 0, 3, 10 instead of 0, 1, 2 gives the
    same command and levels com, hand, posture; swapping the numbers of balance and the hand
    swaps who wins (the hand's residual drops, balance's rises from 0)."""
    from gaussqp.constraints import TorqueBounds
    from gaussqp.contacts import SoleContact
    from gaussqp.tasks import CoMTask, PostureTask

    talos.update(talos.q_rest, np.zeros(talos.nv))
    c0 = talos.com().copy()

    def command(order, numbers):
        feet = [SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")]
        tasks = {"com": CoMTask(c0[:2], kp=100, kd=20, axes="xy", priority=numbers[0]),
                 "hand": gaussqp.FramePositionTask("gripper_right_base_link", (1.2, -0.9, 1.5), kp=30, name="hand",
                                                   priority=numbers[1]),
                 "posture": PostureTask(kp=10, priority=numbers[2])}
        ctrl = gaussqp.Controller(talos, [tasks[k] for k in order], metric="torque-limited",
                                  joint_law=gaussqp.GravityCompensation(), contacts=feet, constraints=[TorqueBounds()],
                                  on_infeasible="relax")
        return ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)

    ref = command(("com", "hand", "posture"), (0, 1, 2))
    shuffled = command(("posture", "hand", "com"), (0, 3, 10))
    assert [r.tasks for r in shuffled.levels] == [["com"], ["hand"], ["posture"]]
    np.testing.assert_allclose(shuffled.u, ref.u, rtol=0, atol=1e-9 * np.abs(ref.u).max())
    swapped = command(("com", "hand", "posture"), (1, 0, 2))
    assert [r.tasks for r in swapped.levels] == [["hand"], ["com"], ["posture"]]
    assert ref.residuals["com"] < 1e-9 < 1e-3 < swapped.residuals["com"]
    assert swapped.residuals["hand"] < ref.residuals["hand"] - 0.1

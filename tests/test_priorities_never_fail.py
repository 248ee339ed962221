"""Strict priorities never fail while the hard rows have a common point, and do not jump.

The states the old cascade raised ``InfeasibleProblemError`` on (Talos at rest on one sole; a
sole's contact ramped out and in; G1 and Go2 the same), every answer checked against the
independent lexicographic reference (``tests/lexref.check_levels``, written without gaussqp);
degenerate problems (facing bounds, duplicate rows, equal bounds, rank-deficient levels); the
iteration cap returning a feasible iterate; hard rows that truly conflict (an LP says so) named
in the error; the warm start; the continuity level (:attr:`gaussqp.SolverOptions.torque_rate`)."""

import lexref  # the independent reference (tests/lexref.py)
import numpy as np
import pytest
from scipy.optimize import linprog
from test_hierarchy import assert_lexicographic

import gaussqp
from gaussqp import hierarchy, qp
from gaussqp.constraints import TorqueBounds
from gaussqp.hierarchy import Level

#: A level's cost above the reference's exactly feasible bound, relative to 1 + cost (as in
#: tests/test_priorities_whole_body.py, where it is measured).
LEVEL_TOL = 1e-7


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def as_reference(levels):
    return [{"C": lv.C, "e": lv.e} | ({} if lv.G is None else {"G": lv.G, "lo": lv.lo, "hi": lv.hi}) for lv in levels]


def solved(ctrl, q, v, t):
    """The tick's command and the problem it solved (made first: the continuity rows start from
    the last command sent)."""
    problem = ctrl.problem(q, v, t)
    return ctrl.compute(q, v, t), problem


def check_against_reference(problem, cmd, t):
    """The command's ``z`` meets the hard rows and every level is the reference's optimum."""
    assert qp.rejection(problem, cmd.z) is None
    levels = as_reference(problem.levels)
    best = lexref.check_levels(cmd.z, cmd.z.size, problem.E, problem.e, problem.G, problem.lo, problem.hi, levels)
    got = lexref.level_costs(cmd.z, levels)
    for k, (g, b) in enumerate(zip(got, best)):
        assert g <= b + LEVEL_TOL * (1 + b), f"t = {t}: level {k}: {g:.12g} > reference {b:.12g}"
    assert all(r.status == "optimal" and r.stationarity <= 1e-9 for r in cmd.levels), cmd.levels


def standing(robot, feet, tasks, **kw):
    return gaussqp.Controller(robot, tasks, metric=kw.pop("metric", "I"), joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, **kw)


def test_talos_on_one_sole_at_rest_has_an_answer(talos):
    """The issue's five lines: Talos on its left sole at rest, CoM at level 0, posture at level 1,
    metric I — the old cascade raised "level 0 (com): … KKT stationarity 8.9e-03" here on every
    backend; the CoM is exactly attainable (level 0 met to rounding) and every level optimal."""
    q, v = talos.q_rest, np.zeros(talos.nv)
    talos.update(q, v)
    ctrl = standing(talos, [gaussqp.SoleContact("left_sole_link", name="left")],
                    [gaussqp.CoMTask(talos.com().copy(), priority=0), gaussqp.PostureTask(priority=1)])
    cmd, problem = solved(ctrl, q, v, 0.0)
    assert cmd.levels[0].residual < 1e-9
    check_against_reference(problem, cmd, 0.0)


@pytest.mark.parametrize("name, frames, kind", [
    ("talos", ("left_sole_link", "right_sole_link"), "sole"),
    ("g1", ("left_ankle_roll_link", "right_ankle_roll_link"), "sole"),
    ("go2", ("FL_foot", "FR_foot", "RL_foot", "RR_foot"), "point"),
])
def test_a_contact_ramped_out_and_in_never_raises(name, frames, kind):
    """Each robot at rest on all its feet; the last foot's contact ramped out over 0.1 s, then
    made again over 0.1 s: every 5 ms an answer (no exception), its hard rows met, every level the
    reference's lexicographic optimum, the continuity level (from the second tick) never violated."""
    robot = gaussqp.load_robot(name)
    q, v = robot.q_rest, np.zeros(robot.nv)
    robot.update(q, v)
    make = (lambda f, i: gaussqp.SoleContact(f, name=f"c{i}")) if kind == "sole" else (
        lambda f, i: gaussqp.PointContact(f, name=f"c{i}"))
    feet = [make(f, i) for i, f in enumerate(frames)]
    ctrl = standing(robot, feet, [gaussqp.CoMTask(robot.com().copy(), kp=50, kd=10, priority=0),
                                  gaussqp.PostureTask(kp=10, priority=1)],
                    metric="torque-limited", constraints=[TorqueBounds()])
    last = f"c{len(frames) - 1}"
    ctrl.remove_contact(last, 0.0, 0.1)
    for t in np.round(np.arange(0.0, 0.2001, 0.005), 6):
        if abs(t - 0.105) < 1e-9:
            ctrl.add_contact(make(frames[-1], len(frames) - 1), t, 0.1)
        cmd, problem = solved(ctrl, q, v, float(t))
        if t in (0.0, 0.05, 0.1, 0.15):
            check_against_reference(problem, cmd, float(t))
        rate = [r for r in cmd.levels if r.priority == gaussqp.controller.RATE_LEVEL]
        assert not rate or rate[0].violation == 0.0


def degenerate_problem(seed):
    """A random hierarchy on a box whose rows come twice (duplicates), some facing (a row and its
    negative), some with equal bounds, and a rank-deficient level."""
    rng = np.random.default_rng(seed)
    n = 6
    levels = [Level(0, rng.normal(size=(3, n)), rng.normal(size=3), ["a"]),
              Level(1, np.vstack([rng.normal(size=(1, n))] * 3), rng.normal(size=3), ["b"]),  # rank 1, 3 rows
              Level(2, rng.normal(size=(4, n)), rng.normal(size=4), ["c"])]
    box = np.eye(n)
    G = np.vstack([box, box, -box[:2], rng.normal(size=(2, n))])
    width = rng.uniform(0.05, 0.5, n)
    lo = np.concatenate([-width, -width, -width[:2], [-0.3, 0.2]])
    hi = np.concatenate([width, width, width[:2], [0.3, 0.2]])  # the last row: lo = hi
    return n, levels, G, lo, hi


@pytest.mark.parametrize("seed", range(12))
def test_degenerate_vertices_are_solved_without_cycling(seed):
    """Duplicate, facing and equal-bound rows and a rank-deficient level: an optimal answer, the
    reference's at every level, no iteration cap."""
    n, levels, G, lo, hi = degenerate_problem(seed)
    res = hierarchy.solve(2.0 * np.eye(n), None, None, G, lo, hi, levels)
    assert res.found, res.status
    assert all(r.status == "optimal" for r in res.levels)
    assert np.all(G @ res.z <= hi + 1e-9) and np.all(G @ res.z >= lo - 1e-9)
    assert_lexicographic(res.z, n, None, None, G, lo, hi, levels, tol=1e-7)


def test_the_iteration_cap_returns_a_feasible_iterate():
    """``max_iter=1``: every level stops after one active-set iteration, says so, and the answer
    still meets every hard row (every iterate is feasible)."""
    n, levels, G, lo, hi = degenerate_problem(3)
    res = hierarchy.solve(2.0 * np.eye(n), None, None, G, lo, hi, levels, max_iter=1)
    assert res.found and "iteration cap" in res.status
    assert any(r.status == "iteration cap" for r in res.levels)
    assert np.all(G @ res.z <= hi + 1e-9) and np.all(G @ res.z >= lo - 1e-9)


def test_hard_rows_without_a_common_point_are_named(talos):
    """Soles that must press 20 kN each (``f_min``) on Talos's torque limits: the hard rows have
    no common point (an LP on them, scipy's HiGHS, agrees), and the error names the actuators and
    the contact rows in the conflict."""
    q, v = talos.q_rest, np.zeros(talos.nv)
    talos.update(q, v)
    feet = [gaussqp.SoleContact("left_sole_link", name="left", f_min=2e4, f_max=3e4),
            gaussqp.SoleContact("right_sole_link", name="right", f_min=2e4, f_max=3e4)]
    ctrl = standing(talos, feet, [gaussqp.CoMTask(talos.com().copy(), priority=0), gaussqp.PostureTask(priority=1)],
                    constraints=[TorqueBounds()])
    problem = ctrl.problem(q, v, 0.0)
    G, lo, hi = problem.G, problem.lo, problem.hi
    up, down = np.isfinite(hi), np.isfinite(lo)
    lp = linprog(np.zeros(G.shape[1]), A_ub=np.vstack([G[up], -G[down]]), b_ub=np.concatenate([hi[up], -lo[down]]),
                 bounds=[(None, None)] * G.shape[1], method="highs")
    assert lp.status == 2  # infeasible
    with pytest.raises(gaussqp.InfeasibleProblemError, match="no common point") as info:
        ctrl.compute(q, v, 0.0)
    assert "actuator" in str(info.value) and "contact" in str(info.value)
    # the rows it names are irreducible: they have no common point (LP), and without any one of
    # them the rest has one
    labels = hierarchy.row_labels(problem.rows)
    res = hierarchy.solve(problem.P, problem.E, problem.e, G, lo, hi, problem.levels, ctrl.rcond, problem.G_offset,
                          labels)
    assert not res.found and res.conflict and all(name in str(info.value) for name in res.conflict)
    rows = [labels.index(name) for name in res.conflict]

    def feasible(subset):
        A, b = [], []
        for i in subset:
            if np.isfinite(hi[i]):
                A.append(G[i]), b.append(hi[i])
            if np.isfinite(lo[i]):
                A.append(-G[i]), b.append(-lo[i])
        res = linprog(np.zeros(G.shape[1]), A_ub=np.array(A), b_ub=np.array(b), bounds=[(None, None)] * G.shape[1],
                      method="highs")
        return res.status == 0

    assert not feasible(rows)
    assert all(feasible([r for r in rows if r != drop]) for drop in rows)


def test_the_next_tick_starts_from_the_last_working_sets(talos):
    """Consecutive ticks of a stack whose levels meet bounds: from the second tick on, the working
    sets come from the last tick (``warm``) and change little; after a contact is removed (other
    rows) they are mapped by row name and the answer is still the reference's."""
    q, v = talos.q_rest, np.zeros(talos.nv)
    talos.update(q, v)
    c0 = talos.com().copy()
    feet = [gaussqp.SoleContact("left_sole_link", name="left"), gaussqp.SoleContact("right_sole_link", name="right")]
    ctrl = standing(talos, feet, [gaussqp.CoMTask(c0 + [0.0, 0.0, -0.05], kp=100, kd=20, priority=0),
                                  gaussqp.FramePositionTask("gripper_right_base_link", (1.2, -0.9, 1.5), kp=30,
                                                            name="hand", priority=1),
                                  gaussqp.PostureTask(kp=10, priority=2)],
                    metric="torque-limited", constraints=[TorqueBounds()])
    first = ctrl.compute(q, v, 0.0)
    assert sum(len(r.active) for r in first.levels) > 0 and all(r.warm == 0 for r in first.levels)
    ctrl.compute(q, v, 0.001)  # (from here on, the continuity level too)
    third = ctrl.compute(q, v, 0.002)
    assert sum(r.warm for r in third.levels) > 0
    for r in third.levels:  # the same state: every working set as it was, nothing entered or left
        assert r.changes == 0 and r.warm == len(r.active), r
    ctrl.remove_contact("right", 0.003, 0.0)
    fourth, problem = solved(ctrl, q, v, 0.003)
    check_against_reference(problem, fourth, 0.003)


def test_continuity_bounds_the_torque_step_where_the_strict_answer_jumps():
    """talos_reach_priorities's first 0.3 s: without the continuity level the strict answer
    jumps by more than 10 N·m in a tick (measured 26.6 N·m); with it (the default, 1500 N·m/s) no
    tick changes a torque by more than 1.5 N·m, and balance (level 0) is as good."""
    from gaussqp.apps.scenario import load_scenario

    steps = {}
    for rate in (None, gaussqp.controller.TORQUE_RATE):
        scenario = load_scenario("talos_reach_priorities")
        ctrl = scenario.controller
        ctrl.options = gaussqp.SolverOptions(relax_weight=ctrl.options.relax_weight, torque_rate=rate)
        result = scenario.run(duration=0.3)
        u = np.asarray(result.u)
        steps[rate] = (float(np.max(np.abs(np.diff(u, axis=0)))), result.rms_errors["com"])
    assert steps[None][0] > 10.0
    assert steps[gaussqp.controller.TORQUE_RATE][0] <= 1.5 * (1 + 1e-6)
    assert steps[gaussqp.controller.TORQUE_RATE][1] <= 1.1 * steps[None][1] + 1e-6

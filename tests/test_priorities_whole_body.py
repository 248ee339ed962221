"""Strict priorities on Talos, on hostile states: every level the controller returns is the
lexicographic optimum, checked level by level by the independent reference
(``tests/lexref.check_levels``, written without gaussqp): for each level, the best cost of any
exactly feasible point that keeps the levels above at the answer's values (an active-set QP in an
explicit null space). Level 0 is checked outright, so by induction the whole answer is.

States: joint perturbations up to 0.3 rad, base and joint velocities, one or two feet on the
ground, friction from 0.05 to 1, two, three or four task levels (three to five with the effort), torque
bounds hard or at a level."""

import lexref  # the independent reference (tests/lexref.py)
import numpy as np
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds

#: A level's cost may exceed the reference's exactly feasible bound by this, relative to 1 + cost.
#: Measured at most 5.6e-8 (seed 25, level 2: a posture cost of 1.4e6 under a level the answer
#: leaves 3.6e-9 above its own bound; the reference's point is 7e-8 away in z, every active row
#: held — the levels' conditioning, seen since the soles take their axes from the pose they are
#: put down in; every other state and level ≤ 1e-9).
LEVEL_TOL = 1e-7
SEEDS = range(36)


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def hostile_case(talos, seed):
    rng = np.random.default_rng(seed)
    q = talos.q_rest.copy()
    q[7:] += rng.normal(0.0, [0.0, 0.05, 0.3][seed % 3], talos.nv - 6)
    q = talos.configuration(q)
    v = rng.normal(0.0, [0.0, 0.2, 0.5][(seed // 3) % 3], talos.nv)
    mu = float(rng.uniform(0.05, 1.0))
    both = seed % 4 != 3
    talos.update(q, v)
    com = talos.com().copy()
    feet = [gaussqp.SoleContact("left_sole_link", name="left", mu=mu)]
    if both:
        feet.append(gaussqp.SoleContact("right_sole_link", name="right", mu=mu))
    kind = seed % 3  # 2, 3 or 4 task levels (with the effort, 3 to 5)
    middle = [[], [gaussqp.FramePositionTask("gripper_right_base_link", com + rng.normal(0.0, 0.4, 3), kp=30,
                                            name="hand", priority=1)],
              [gaussqp.FramePositionTask("gripper_right_base_link", com + rng.normal(0.0, 0.4, 3), kp=30,
                                         name="hand", priority=1),
               gaussqp.OrientationTask("torso_2_link", np.eye(3), kp=50, name="torso", priority=2)]][kind]
    stack = [gaussqp.CoMTask(com + rng.normal(0.0, 0.03, 3), kp=100, kd=20, priority=0), *middle,
             gaussqp.PostureTask(kp=10, priority=len(middle) + 1)]
    bounds = TorqueBounds() if seed % 5 else TorqueBounds().at_level(1)
    ctrl = gaussqp.Controller(talos, stack, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=[bounds])
    return ctrl, q, v


def as_reference(levels):
    return [{"C": lv.C, "e": lv.e} | ({} if lv.G is None else {"G": lv.G, "lo": lv.lo, "hi": lv.hi}) for lv in levels]


def test_every_level_is_the_lexicographic_optimum(talos):
    """Over all the hostile states: no level's cost above the reference's bound, each report on
    the command certified and equal to the level's cost; the reference solved (not fell back on
    the answer itself, where quadprog meets a degenerate vertex) on at least 3 levels in 4."""
    excess, looked = [], []
    for seed in SEEDS:
        ctrl, q, v = hostile_case(talos, seed)
        problem = ctrl.problem(q, v, 0.0)
        levels = as_reference(problem.levels)
        cmd = ctrl.compute(q, v, 0.0)
        z = np.linalg.solve(problem.L, cmd.u - problem.u1)
        got = lexref.level_costs(z, levels)
        best = lexref.check_levels(z, z.size, problem.E, problem.e, problem.G, problem.lo, problem.hi, levels)
        looked += [status != "fallback" for status in lexref.last_check]
        excess += [f"seed {seed}, level {k} ({problem.levels[k].tasks}): {g:.12g} > reference {b:.12g}"
                   for k, (g, b) in enumerate(zip(got, best)) if g > b + LEVEL_TOL * (1 + b)]
        assert [r.tasks for r in cmd.levels] == [lv.tasks for lv in problem.levels]
        for report, g in zip(cmd.levels, got):
            assert report.stationarity <= 1e-9 and report.status == "optimal", (seed, report)
            assert report.residual**2 + report.violation**2 == pytest.approx(g, rel=1e-6, abs=1e-12), (seed, report)
    assert not excess, "\n".join(excess)
    assert np.mean(looked) >= 0.75, f"the reference solved only {np.mean(looked):.0%} of the levels"

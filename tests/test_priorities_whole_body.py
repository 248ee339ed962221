"""Strict priorities on Talos, on hostile states: every level the controller returns is the
lexicographic optimum, checked level by level against the independent reference
(tests/lexref.py: clarabel on each level, written without gaussqp).

States: joint perturbations up to 0.3 rad, base and joint velocities, one or two feet on the
ground, friction from 0.05 to 1, three or four levels, torque bounds hard or at a level."""

import lexref  # the independent reference (tests/lexref.py)
import numpy as np
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds

#: Level costs against the reference, relative to 1 + cost: measured ≤ 2e-9 over these states.
LEVEL_TOL = 1e-6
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
    kind = seed % 3  # 3, 3 or 4 levels (with the effort, 3 to 5)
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


@pytest.mark.parametrize("seed", SEEDS)
def test_every_level_is_the_lexicographic_optimum(talos, seed):
    ctrl, q, v = hostile_case(talos, seed)
    problem = ctrl.problem(q, v, 0.0)
    levels = as_reference(problem.levels)
    _, best = lexref.lexicographic(problem.P.shape[0], problem.E, problem.e, problem.G, problem.lo, problem.hi, levels)
    cmd = ctrl.compute(q, v, 0.0)
    z = np.linalg.solve(problem.L, cmd.u - problem.u1)
    got = lexref.level_costs(z, levels)
    for k, (g, b) in enumerate(zip(got, best)):
        assert g <= b + LEVEL_TOL * (1 + b), f"level {k} ({problem.levels[k].tasks}): {g:.10g} > reference {b:.10g}"
        if g < b - LEVEL_TOL * (1 + b):
            pytest.fail(f"level {k}: {g:.10g} below the reference's {b:.10g} — the reference missed")
    # the evidence on the command: one report per level, each QP level certified
    assert [r.tasks for r in cmd.levels] == [lv.tasks for lv in problem.levels]
    for report, g in zip(cmd.levels, got):
        assert report.stationarity <= gaussqp.hierarchy.KKT_TOL
        assert report.residual**2 + report.violation**2 == pytest.approx(g, rel=1e-6, abs=1e-12)

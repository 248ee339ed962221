"""The five-bar closed chain: controller and plant agree on the constrained dynamics; the tip
tracks a path while the loop stays closed."""

import numpy as np
import pytest

import gaussqp
from gaussqp import qp
from gaussqp.constraints import LoopClosure, TorqueBounds
from gaussqp.sim import _Plant


@pytest.fixture(scope="module")
def five_bar():
    return gaussqp.load_robot("five_bar")


def closed_configuration(robot, base_angles):
    """Elbow angles that close the loop for given base angles (Newton on the tip gap)."""
    q = robot.q_rest.copy()
    q[[0, 2]] = base_angles
    closure = LoopClosure(*robot.loop_closures[0])
    closure.bind(robot)
    for _ in range(50):
        robot.update(q, np.zeros(4))
        gap = robot.frame_placement(closure._a).translation - robot.frame_placement(closure._b).translation
        J = (robot.frame_jacobian(closure._a)[:3] - robot.frame_jacobian(closure._b)[:3])[:2][:, [1, 3]]
        q[[1, 3]] -= np.linalg.solve(J, gap[:2])
    assert closure.gap(robot) < 1e-12
    return q


def test_five_bar_loads_as_closed_chain(five_bar):
    assert (five_bar.nv, five_bar.nu) == (4, 2)
    assert five_bar.loop_closures == [("left_tip", "right_tip")]
    np.testing.assert_array_equal(five_bar.D, np.eye(4)[:, [0, 2]])
    closure = LoopClosure(*five_bar.loop_closures[0])
    closure.bind(five_bar)
    five_bar.update(five_bar.q_rest, np.zeros(4))
    assert closure.gap(five_bar) < 1e-10


@pytest.mark.parametrize("seed", range(4))
def test_projected_dynamics_equal_pinocchio_constraint_dynamics(five_bar, seed):
    """For any command, the controller's model of the closed chain (forces eliminated) gives the
    accelerations and reaction forces of Pinocchio's constraintDynamics."""
    rng = np.random.default_rng(seed)
    q = closed_configuration(five_bar, five_bar.q_rest[[0, 2]] + rng.uniform(-0.2, 0.2, 2))
    closure = LoopClosure(*five_bar.loop_closures[0])
    closure.bind(five_bar)
    state = five_bar.update(q, np.zeros(4))
    # a velocity that respects the loop: in the null space of J_c
    Jc = closure.equation(state).J
    v = np.linalg.svd(Jc)[2][2:].T @ rng.normal(size=2)
    state = five_bar.update(q, v)
    u = rng.normal(size=2)
    problem = qp.build(state.M_solver, state.F, [], [], None, u, five_bar.D, [], [closure.equation(state)])
    plant = _Plant(five_bar)
    a = plant.acceleration(q, v, five_bar.D @ u)
    np.testing.assert_allclose(problem.qdd0, a, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(problem.forces(np.zeros(2)), plant.forces(), rtol=1e-6, atol=1e-6)


def tip_circle(robot):
    robot.update(robot.q_rest, np.zeros(4))
    tip = robot.frame_placement(robot.frame_id("left_tip")).translation[:2].copy()
    return gaussqp.Sinusoid(tip - [0.0, 0.04], 0.04, period=2.0, phase=[0.0, np.pi / 2])


@pytest.mark.parametrize("metric,constraints", [("I", []), ("torque-limited", [TorqueBounds()])])
def test_tip_tracks_circle_loop_stays_closed(five_bar, metric, constraints):
    task = gaussqp.FramePositionTask("left_tip", tip_circle(five_bar), kp=100, axes="xy", name="tip")
    ctrl = gaussqp.Controller(five_bar, [task], metric=metric, constraints=constraints)
    cmd = ctrl.compute(five_bar.q_rest, np.zeros(4), 0.0)
    assert cmd.residuals["tip"] < 1e-9 and cmd.constraint_forces.shape == (3,)
    v0 = ctrl.matching_velocity(five_bar.q_rest)
    res = gaussqp.simulate(ctrl, 2.0, v0=v0)
    assert res.rms_task_error < 1e-4
    assert res.closure_gap.max() < 1e-5
    assert np.abs(res.u).max() <= 5.0 + 1e-9
    assert res.constraint_forces.shape == (2000, 3)


def test_five_bar_needs_its_closure():
    """Without the closure the same tip task is met by a different (wrong) command: the
    closure is what couples the two arms."""
    robot = gaussqp.load_robot("five_bar")
    task = gaussqp.FramePositionTask("left_tip", tip_circle(robot), kp=100, axes="xy", name="tip")
    closed = gaussqp.Controller(robot, [task], metric="I").compute(robot.q_rest, np.zeros(4), 0.3)
    robot.loop_closures = []
    open_chain = gaussqp.Controller(robot, [task], metric="I").compute(robot.q_rest, np.zeros(4), 0.3)
    assert np.linalg.norm(closed.u - open_chain.u) > 1e-3

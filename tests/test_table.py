"""A unilateral contact with Coulomb friction in the plant (environment.Table, Pinocchio's ADMM
constraint solver): the hand presses, sticks, slides past μ f_n, lifts off; hybrid control on it."""

import numpy as np
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds
from gaussqp.contacts import SurfaceContact
from gaussqp.environment import Table
from gaussqp.tasks import ContactForceTask

MU = 0.5


@pytest.fixture(scope="module")
def table_plant(panda):
    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    return Table(hand, (0.0, 0.0, 1.0), mu=MU).attach(panda, "panda_hand"), hand


class Push(gaussqp.JointLaw):
    """Gravity compensation plus a constant force at the hand (what a test rig would apply)."""

    def __init__(self, robot, force):
        self.fid, self.force = robot.frame_id("panda_hand"), np.asarray(force, float)

    def torque(self, state):
        return state.h + state.robot.frame_jacobian(self.fid)[:3].T @ self.force


def run_push(panda, plant, force, duration=0.3):
    hold = gaussqp.FramePositionTask("panda_hand", [0.0, 0.0, 0.0], kp=0.0, kd=0.0, name="hand", weight=1e-12)
    ctrl = gaussqp.Controller(panda, [hold], metric="I", joint_law=Push(panda, force), solver="closed-form")
    return gaussqp.simulate(ctrl, duration, plant=plant)


@pytest.mark.parametrize("push,expect", [
    ([0.0, 0.0, -10.0], "stick"),    # straight down
    ([2.0, 0.0, -10.0], "stick"),    # tangential 2 N < μ · 10 N
    ([8.0, 0.0, -10.0], "slide"),    # tangential 8 N > μ · 10 N
    ([0.0, 0.0, 5.0], "lift"),       # pulling away: the table cannot hold the hand
])
def test_coulomb_contact(panda, table_plant, push, expect):
    plant, hand = table_plant
    res = run_push(panda, plant, push)
    f = res.constraint_forces[-1]  # the table's force on the hand, world axes
    gap = res.closure_gap[:, 0]
    moved = np.linalg.norm(res.task_position["hand"][-1] - res.task_position["hand"][0])
    if expect == "lift":
        assert np.allclose(f, 0.0) and gap[-1] > 1e-3
        return
    # measured: gaps ≤ 2.5e-9 m; sticking forces equal to the push within 1e-8 N, the hand still
    # within 1.5e-9 m; sliding on the cone's edge (ratio 1.0000), 17.6 mm in 0.3 s
    assert np.abs(gap).max() < 2e-8
    tangential = np.linalg.norm(f[:2])
    assert tangential <= MU * f[2] * (1 + 1e-6)  # inside the friction cone, always
    if expect == "stick":
        assert f[2] == pytest.approx(-push[2], rel=1e-6)  # the normal force balances the push
        assert tangential == pytest.approx(np.linalg.norm(push[:2]), abs=1e-6)
        assert moved < 1e-7
    else:
        assert tangential == pytest.approx(MU * f[2], rel=1e-5)  # on the cone's edge: sliding friction
        assert moved > 5e-3


def test_rk4_refused_with_friction(panda, table_plant):
    plant, _ = table_plant
    task = gaussqp.JointTrajectoryTask(panda.q_rest, name="hold")
    with pytest.raises(gaussqp.DefinitionError, match="integrator='euler'"):
        gaussqp.simulate(gaussqp.Controller(panda, [task]), 0.01, plant=plant, integrator="rk4")


def test_hybrid_press_on_table_with_friction(panda, table_plant):
    """The controller models a sticking contact with a friction pyramid and asks for 10 N; the
    plant's unilateral frictional contact delivers it and the hand stays on the table."""
    plant, hand = table_plant
    contact = SurfaceContact("panda_hand", [0.0, 0.0, 1.0], sliding=False, mu=MU)
    press = ContactForceTask(contact, gaussqp.MinimumJerk([0.0], [10.0], 0.5), name="press")
    posture = gaussqp.JointTrajectoryTask(panda.q_rest, kp=20, name="posture", weight=1.0)
    ctrl = gaussqp.Controller(panda, [press, posture], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              contacts=[contact], constraints=[TorqueBounds()])
    res = gaussqp.simulate(ctrl, 1.0, plant=plant)
    f = res.constraint_forces
    assert f[-1, 2] == pytest.approx(10.0, abs=1e-6)  # measured 2e-8 N off
    assert np.all(np.linalg.norm(f[:, :2], axis=1) <= MU * np.maximum(f[:, 2], 0) + 1e-6)
    assert np.abs(res.closure_gap).max() < 2e-8  # measured 3.3e-9 m


@pytest.mark.parametrize("mu,slides", [(0.5, False), (0.2, True)])
def test_the_tables_friction_decides_stick_or_slide(panda, mu, slides):
    """The same push, 3 N sideways on 10 N down: a table of μ = 0.5 holds it, one of μ = 0.2 lets
    the hand slide with the friction force μ f_n (its own μ reaches the plant, not a default)."""
    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    plant = Table(hand, (0.0, 0.0, 1.0), mu=mu).attach(panda, "panda_hand")
    res = run_push(panda, plant, [3.0, 0.0, -10.0])
    f = res.constraint_forces[-1]
    moved = np.linalg.norm(res.task_position["hand"][-1] - res.task_position["hand"][0])
    if slides:
        assert np.linalg.norm(f[:2]) == pytest.approx(mu * f[2], rel=1e-5) and moved > 1e-3
    else:
        assert np.linalg.norm(f[:2]) == pytest.approx(3.0, abs=1e-6) and moved < 1e-7

"""Every task type against its own kinematics: shapes, zero error at the target, ``A`` and
``J̇ q̇`` against finite differences (translational and angular rows), and — for the five arm
tasks — a closed loop that converges (on Talos, test_gain_signs.py checks the CoM's closed-loop
decay and the CoM, orientation and posture gains' signs). A new Task subclass fails
:func:`test_every_task_type_is_covered` until it is added."""

import numpy as np
import pinocchio as pin
import pytest

from gaussqp import Controller, load_robot
from gaussqp.contacts import SoleContact, SurfaceContact
from gaussqp.joint_laws import GravityCompensation, RestPosture
from gaussqp.sim import simulate
from gaussqp.tasks import (
    AngularMomentumTask,
    CoMTask,
    ContactForceTask,
    ContactWrenchTask,
    FramePoseTask,
    FramePositionTask,
    ImpedanceTask,
    JointTrajectoryTask,
    OrientationTask,
    PostureTask,
    Task,
)
from gaussqp.tasks.energy import SwingUpTask

HAND = "panda_hand"
EPS = 1e-6


def _pose(robot, q, frame):
    robot.update(q, np.zeros(robot.nv))
    return robot.frame_placement(robot.frame_id(frame))


def _com(robot, q):
    robot.update(q, np.zeros(robot.nv))
    return robot.com().copy()


# task type → (robot, make(robot, q_target) → task with zero gains holding the value at q_target,
#              the task-space "position" at q as a function, and how two positions differ)
def _diff_vec(a, b):
    return a - b


def _diff_rot(a, b):  # world-frame rotation vector taking b to a
    return pin.log3(a @ b.T)


def _diff_pose(a, b):
    return np.concatenate([a.translation - b.translation, pin.log3(a.rotation @ b.rotation.T)])


CASES = {
    FramePositionTask: ("panda", lambda r, q, **g: FramePositionTask(HAND, _pose(r, q, HAND).translation.copy(), **g),
                        lambda r, q: _pose(r, q, HAND).translation.copy(), _diff_vec),
    FramePoseTask: ("panda", lambda r, q, **g: FramePoseTask(HAND, _pose(r, q, HAND).translation.copy(),
                                                             _pose(r, q, HAND).rotation.copy(), **g),
                    lambda r, q: _pose(r, q, HAND).copy(), _diff_pose),
    OrientationTask: ("panda", lambda r, q, **g: OrientationTask(HAND, _pose(r, q, HAND).rotation.copy(), **g),
                      lambda r, q: _pose(r, q, HAND).rotation.copy(), _diff_rot),
    CoMTask: ("talos", lambda r, q, **g: CoMTask(_com(r, q), **g), _com, _diff_vec),
    ImpedanceTask: ("panda", lambda r, q, kp, kd: ImpedanceTask(HAND, _pose(r, q, HAND).translation.copy(),
                                                                mass=1.0, damping=kd, stiffness=kp),
                    lambda r, q: _pose(r, q, HAND).translation.copy(), _diff_vec),
    JointTrajectoryTask: ("panda", lambda r, q, **g: JointTrajectoryTask(q.copy(), **g), lambda r, q: q.copy(),
                          lambda a, b: a - b),
    PostureTask: ("talos", lambda r, q, **g: PostureTask(q.copy(), **g), lambda r, q: q.copy(), None),
}
FORCE_TASKS = (ContactWrenchTask, ContactForceTask)
MOMENTUM_TASKS = (AngularMomentumTask,)  # no position to differentiate: tests/test_momentum.py
STATE_LAW_TASKS = (SwingUpTask,)  # A = e_jᵀ, b a state law: tests/test_acrobot.py


def _all_subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _all_subclasses(sub)


def test_every_task_type_is_covered():
    assert set(_all_subclasses(Task)) == set(CASES) | set(FORCE_TASKS) | set(MOMENTUM_TASKS) | set(STATE_LAW_TASKS)


def _state(name, seed=3):
    robot = load_robot(name)
    rng = np.random.default_rng(seed)
    q = pin.integrate(robot.model, robot.q_rest, 0.2 * rng.standard_normal(robot.nv))
    v = rng.standard_normal(robot.nv)
    return robot, q, v


@pytest.mark.parametrize("kind", list(CASES), ids=lambda k: k.__name__)
def test_task_kinematics_against_finite_differences(kind):
    name, make, position, diff = CASES[kind]
    robot, q, v = _state(name)
    task = make(robot, q, kp=0.0, kd=0.0)
    task.bind(robot)
    eq = task.evaluate(robot.update(q, v), 0.0)
    # shapes, and zero error with the target at the current position
    assert eq.A.shape == (task.dim, robot.nv) and eq.b.shape == (task.dim,)
    assert np.abs(eq.error).max() < 1e-12
    # A q̇ = d/dt of the task's position along q(s) = q ⊕ s q̇ (both rows for a pose)
    plus, minus = pin.integrate(robot.model, q, EPS * v), pin.integrate(robot.model, q, -EPS * v)
    if diff is None:  # posture: A selects the actuated joints' velocities
        fd = pin.difference(robot.model, minus, plus)[robot.nv - task.dim:] / (2 * EPS)
    else:
        fd = diff(position(robot, plus), position(robot, minus)) / (2 * EPS)
    assert np.allclose(eq.A @ v, fd, rtol=0, atol=1e-7 * (1 + np.abs(fd).max()))
    # with zero gains and a constant target, b = −J̇ q̇: the derivative of A(q(s)) q̇
    rows = [task.evaluate(robot.update(x, v), 0.0).A @ v for x in (plus, minus)]
    drift = (rows[0] - rows[1]) / (2 * EPS)
    assert np.allclose(eq.b, -drift, rtol=0, atol=1e-6 * (1 + np.abs(drift).max()))
    if kind in (FramePoseTask, OrientationTask):
        assert np.abs(drift[-3:]).max() > 1e-2  # the angular drift is there to be checked


def _gain(dim, low, high):
    """A non-symmetric gain with a positive definite symmetric part: K e and Kᵀ e differ."""
    return np.diag(np.linspace(low, high, dim)) + np.triu(np.full((dim, dim), 0.1 * low), 1)


@pytest.mark.parametrize("kind", [k for k in CASES if k is not ImpedanceTask], ids=lambda k: k.__name__)
def test_task_gains_enter_with_the_attractor_signs(kind):
    """Away from the target and from the rest pose, moving: ``b(K_P, K_D) − b(0, 0) = K_P e − K_D A q̇``
    (eq. 9 with a constant target), the error e built here from the positions at the two
    configurations (x_d − x; log₃(R_d Rᵀ) for rotations; q_d ⊖ q for joints), with full,
    non-symmetric gain matrices (measured to 3.6e-15 against |b| up to 27; a transposed gain is
    off by 0.09 to 3, a flipped error sign or damping by more)."""
    name, make, position, diff = CASES[kind]
    robot, q, v = _state(name)
    q_target = pin.integrate(robot.model, q, 0.1 * np.random.default_rng(7).standard_normal(robot.nv))
    probe = make(robot, q_target, kp=0.0, kd=0.0)
    probe.bind(robot)
    dim = probe.dim
    Kp, Kd = _gain(dim, 20.0, 60.0), _gain(dim, 4.0, 9.0)
    gained = make(robot, q_target, kp=Kp, kd=Kd)
    gained.bind(robot)
    if diff is None:  # posture: the joints' part of q_d ⊖ q
        e = pin.difference(robot.model, q, q_target)[robot.nv - dim:]
    else:
        e = diff(position(robot, q_target), position(robot, q))
    assert np.linalg.norm(e) > 0.01
    for vel in (np.zeros(robot.nv), v):
        eq0 = probe.evaluate(robot.update(q, vel), 0.0)
        eq = gained.evaluate(robot.update(q, vel), 0.0)
        expected = Kp @ e - Kd @ (eq0.A @ vel)
        np.testing.assert_allclose(eq.b - eq0.b, expected, rtol=0, atol=1e-13 * (1 + np.abs(expected).max()))
        np.testing.assert_allclose(eq.error, e, rtol=0, atol=1e-12)


OFFSETS = {FramePositionTask: 0.02, FramePoseTask: 0.02, OrientationTask: 0.1, ImpedanceTask: 0.02,
           JointTrajectoryTask: 0.1}


@pytest.mark.parametrize("kind", list(OFFSETS), ids=lambda k: k.__name__)
def test_task_alone_converges_in_closed_loop(kind):
    """Each arm task, hard, from an offset target (2 cm, 0.1 rad, 0.1 rad per joint): critically
    damped at ω = 10 rad/s (kp 100, kd 20), the error after 1.5 s is e^{-15}(1 + 15) = 4.9e-6 of
    the start — the task's own closed-loop law, exactly (Theorem 3 meets the task exactly)."""
    robot = load_robot("panda")
    q0 = robot.q_rest.copy()
    target_q = pin.integrate(robot.model, q0, OFFSETS[kind] * np.ones(robot.nv)) if kind is JointTrajectoryTask \
        else q0
    task = CASES[kind][1](robot, target_q, kp=100.0, kd=20.0)
    if kind in (FramePositionTask, ImpedanceTask):
        task.trajectory.value = task.trajectory.value + OFFSETS[kind]
    elif kind is FramePoseTask:
        task.set_target((task.trajectory.value + OFFSETS[kind],
                         pin.exp3(np.array([0.0, 0.0, OFFSETS[kind]])) @ task.rotation))
    elif kind is OrientationTask:
        task.set_target(pin.exp3(np.array([OFFSETS[kind], 0.0, 0.0])) @ task.rotation)
    ctrl = Controller(robot, [task], "M^-1", RestPosture(10.0) + GravityCompensation())
    run = simulate(ctrl, 1.5, q0=q0, integrator="rk4")
    err = [np.linalg.norm(e.error) for e in (task.evaluate(robot.update(run.q[i], run.v[i]), run.t[i])
                                            for i in (0, -1))]
    assert err[0] > 0.5 * OFFSETS[kind]
    # measured 4.96e-6 … 5.73e-6: the designed second-order decay, on both sides
    assert 0.5 * 4.9e-6 < err[1] / err[0] < 2.0 * 4.9e-6


def test_force_tasks_pick_their_contact_block():
    robot = load_robot("talos")
    left, right = SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")
    wrench = ContactWrenchTask(right, reference=np.arange(6.0))
    ctrl = Controller(robot, [CoMTask(_com(robot, robot.q_rest)), wrench], "torque-limited",
                      contacts=[left, right])
    state = robot.update(robot.q_rest, np.zeros(robot.nv))
    ctrl.contacts.equations(state, 0.0)
    eq = wrench.evaluate(state, 0.0)
    assert eq.on_forces and eq.A.shape == (6, 12)
    assert np.array_equal(eq.A[:, 6:], np.eye(6)) and not eq.A[:, :6].any() and np.array_equal(eq.b, np.arange(6.0))
    arm = load_robot("panda")
    wall = SurfaceContact(HAND, [1.0, 0.0, 0.0], sliding=False, mu=0.5)
    press = ContactForceTask(wall, 10.0)
    ctrl = Controller(arm, [FramePositionTask(HAND, _pose(arm, arm.q_rest, HAND).translation[1:].copy(), axes="yz"),
                            press], "M^-1", contacts=[wall])
    state = arm.update(arm.q_rest, np.zeros(arm.nv))
    ctrl.contacts.equations(state, 0.0)
    eq = press.evaluate(state, 0.0)
    assert eq.on_forces and eq.A.shape == (1, 3) and np.array_equal(eq.A[0], wall.normal) and eq.b[0] == 10.0


@pytest.mark.parametrize("kind,axes", [(CoMTask, "xz"), (CoMTask, "y"), (FramePositionTask, "zy"),
                                       (FramePositionTask, "x")], ids=lambda x: getattr(x, "__name__", x))
def test_axes_select_the_rows_of_the_full_task(kind, axes):
    """A task on some axes (in the order given) is those rows of the full 3-D task: A, b, the error
    and the position, for the same target and gains."""
    robot, q, v = _state("talos" if kind is CoMTask else "panda")
    target = np.array([0.31, -0.12, 0.74])
    rows = ["xyz".index(a) for a in axes]
    if kind is CoMTask:
        full, part = CoMTask(target, kp=30.0, kd=7.0), CoMTask(target[rows], kp=30.0, kd=7.0, axes=axes)
    else:
        full = FramePositionTask(HAND, target, kp=30.0, kd=7.0)
        part = FramePositionTask(HAND, target[rows], kp=30.0, kd=7.0, axes=axes)
    for task in (full, part):
        task.bind(robot)
    state = robot.update(q, v)
    a, b = full.evaluate(state, 0.0), part.evaluate(state, 0.0)
    np.testing.assert_array_equal(b.A, a.A[rows])
    np.testing.assert_allclose(b.b, a.b[rows], rtol=0, atol=1e-14)
    np.testing.assert_allclose(b.error, a.error[rows], rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.position, a.position[rows], rtol=0, atol=1e-15)

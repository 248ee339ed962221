"""Gain signs on a floating base (Talos on both soles): a small error in the CoM, the posture or an
orientation produces the acceleration that reduces it, ``ẍ = K_P e − K_D ẋ`` — checked against
accelerations computed here by Pinocchio from the controller's q̈ (``centerOfMass`` with q̈,
classical frame accelerations), with the error built here (the offset itself), at a state that
is neither the rest pose nor at rest. A task whose error or gain sign were flipped would give
``−K_P e``; one whose damping were flipped, ``+K_D ẋ``. And in closed loop on the floor plant the
CoM error decays as the critically damped design says."""

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds
from gaussqp.contacts import SoleContact
from gaussqp.environment import Floor
from gaussqp.tasks import CoMTask, OrientationTask, PostureTask

KP, KD = 100.0, 20.0


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def feet():
    return [SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")]


def standing_state(talos, seed=0):
    """A posture near the rest one (arms and torso moved, legs as they are so the soles stay
    flat) and a velocity that keeps both soles still (projected on the contacts' null space)."""
    rng = np.random.default_rng(seed)
    q = talos.q_rest.copy()
    q[19:] += rng.normal(0, 0.1, talos.nq - 19)  # torso, arms, grippers, head
    model, data = talos.model, talos.model.createData()
    Jc = np.vstack([pin.computeFrameJacobian(model, data, q, model.getFrameId(f), pin.LOCAL)
                    for f in ("left_sole_link", "right_sole_link")])
    v = rng.normal(0, 0.04, talos.nv)  # small: at 0.2 rad/s the contacts' drift makes the cones bind
    v -= np.linalg.pinv(Jc) @ (Jc @ v)
    return q, v


def com_terms(talos, q, v, a):
    data = talos.model.createData()
    pin.centerOfMass(talos.model, data, q, v, a)
    return data.com[0].copy(), data.vcom[0].copy(), data.acom[0].copy()


def frame_terms(talos, q, v, a, frame):
    model, data = talos.model, talos.model.createData()
    fid = model.getFrameId(frame)
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    R = data.oMf[fid].rotation.copy()
    omega = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).angular.copy()
    alpha = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).angular.copy()
    return R, omega, alpha


def controller(talos, tasks, **kw):
    return gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet(), constraints=[TorqueBounds()], **kw)


def test_com_error_and_velocity_are_reduced(talos):
    """CoM δ = (4, −3, 2) mm off target: c̈ = K_P δ − K_D ċ exactly (the stack is feasible;
    measured to 2.2e-14 m/s², with K_D ċ = 0.47 m/s²), and c̈ points towards the target at rest."""
    q, v = standing_state(talos)
    c, _, _ = com_terms(talos, q, v, np.zeros(talos.nv))
    delta = np.array([0.004, -0.003, 0.002])
    ctrl = controller(talos, [CoMTask(c + delta, kp=KP, kd=KD), PostureTask(kp=10, weight=1e-3)])
    for vel in (np.zeros(talos.nv), v):
        cmd = ctrl.compute(q, vel, 0.0)
        _, cdot, cddot = com_terms(talos, q, vel, cmd.qdd)
        np.testing.assert_allclose(cddot, KP * delta - KD * cdot, rtol=0, atol=1e-12)
        if not vel.any():
            assert cddot @ delta > 0.99 * KP * delta @ delta
    assert np.linalg.norm(com_terms(talos, q, v, np.zeros(talos.nv))[1]) > 0.01  # the damping term was tested


@pytest.mark.parametrize("frame", ["torso_2_link", "base_link"])
def test_orientation_error_and_angular_velocity_are_reduced(talos, frame):
    """The torso (or the floating base) rotated δ = (0.01, −0.02, 0.015) rad from its target:
    ω̇ = K_P δ − K_D ω (world axes, from Pinocchio's classical acceleration at the controller's q̈;
    measured to 3.4e-14 rad/s², with K_D ω = 1.5 rad/s²), balance held above it."""
    q, v = standing_state(talos, seed=1)
    R, _, _ = frame_terms(talos, q, v, np.zeros(talos.nv), frame)
    delta = np.array([0.01, -0.02, 0.015])
    c, _, _ = com_terms(talos, q, v, np.zeros(talos.nv))
    tasks = [CoMTask(c, kp=KP, kd=KD, priority=0),
             OrientationTask(frame, pin.exp3(delta) @ R, kp=KP, kd=KD, name="orientation", priority=1),
             PostureTask(kp=10, priority=2)]
    ctrl = controller(talos, tasks)
    for vel in (np.zeros(talos.nv), v):
        cmd = ctrl.compute(q, vel, 0.0)
        assert cmd.residuals["orientation"] < 1e-12  # measured 3.3e-14
        _, omega, alpha = frame_terms(talos, q, vel, cmd.qdd, frame)
        np.testing.assert_allclose(alpha, KP * delta - KD * omega, rtol=0, atol=1e-12)
        if not vel.any():
            assert alpha @ delta > 0.99 * KP * delta @ delta
    assert np.linalg.norm(frame_terms(talos, q, v, np.zeros(talos.nv), frame)[1]) > 0.01


def test_posture_error_and_velocity_are_reduced_on_the_free_joints(talos):
    """Posture at the top level with both soles held: the joints the contacts leave free (torso,
    arms, head) get q̈ = K_P (q_d − q) − K_D q̇ exactly (measured to 3.6e-14 rad/s²); a target 0.05 rad
    away on each of them accelerates them towards it."""
    q, v = standing_state(talos, seed=2)
    target = q.copy()
    offset = np.random.default_rng(3).choice([-0.05, 0.05], talos.nq - 19)
    target[19:] += offset
    ctrl = controller(talos, [PostureTask(target, kp=KP, kd=KD, priority=0)])
    free = slice(18, talos.nv)  # velocity indices of the same joints (q has one more: the quaternion)
    for vel in (np.zeros(talos.nv), v):
        cmd = ctrl.compute(q, vel, 0.0)
        np.testing.assert_allclose(cmd.qdd[free], KP * offset - KD * vel[free], rtol=0, atol=1e-12)
        if not vel.any():
            assert np.all(cmd.qdd[free] * offset > 0)


def test_com_offset_decays_as_designed_on_the_floor_plant(talos):
    """Closed loop on the floor (corner contacts, Coulomb friction): the CoM 1 cm off its target
    in y, critically damped at ω = 10 rad/s, has error e(t) = e0 (1 + ω t) e^{−ω t}: 0.199 e0 at
    0.3 s: measured within 3.1e-5 m of that curve all along (of e0 = 1 cm), the other axes within
    1.1e-6 m. A flipped gain would push the CoM away, a flipped damping make it oscillate."""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    c0 = talos.com().copy()
    target = c0 + [0.0, 0.01, 0.0]
    ctrl = controller(talos, [CoMTask(target, kp=KP, kd=KD), PostureTask(kp=10, weight=1e-3)])
    plant = Floor(mu=0.3).attach(talos, {"left_sole_link": (0.2, 0.13), "right_sole_link": (0.2, 0.13)})
    res = gaussqp.simulate(ctrl, 0.3, plant=plant)
    e = (res.task_target["com"] - res.task_position["com"])[:, 1]
    design = 0.01 * (1 + 10 * res.t) * np.exp(-10 * res.t)
    assert e[0] == pytest.approx(0.01)
    assert np.abs(e - design).max() < 1e-4, np.abs(e - design).max()
    others = res.task_target["com"][:, [0, 2]] - res.task_position["com"][:, [0, 2]]
    assert np.abs(others).max() < 5e-6

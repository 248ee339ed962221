"""Each specialised law written out as the paper prints it (corrected as docs/derivations.md says) equals
the generic controller (Theorem 3) to 1e-8 relative, on real robots at random states."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

import gaussqp
from gaussqp import closed_form

RTOL = 1e-8


def assert_rel(a, b):
    assert np.linalg.norm(a - b) <= RTOL * max(1.0, np.linalg.norm(b)), (a, b)


def terms(robot, q, v, frame):
    """M, h, J, J̇q̇, x, ẋ from Pinocchio calls independent of the library's Robot.update."""
    model = robot.model
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    fid = model.getFrameId(frame)
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.framesForwardKinematics(model, data, q)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    Jdot_v = (pin.getFrameJacobianTimeVariation(model, data, fid, pin.LOCAL_WORLD_ALIGNED) @ v)[:3]
    x = data.oMf[fid].translation.copy()
    return M, h, J, Jdot_v, x, J @ v


KP, KD = 100.0, 20.0


def task_acceleration(traj, t, x, xd_):
    s = traj(t)
    return s.acc + KD * (s.vel - xd_) + KP * (s.pos - x)  # ẍ* of eqs. (26)/(28)


@pytest.mark.parametrize("metric", ["M^-2", "M^-1", "I", "torque-limited"])
def test_eq18_inverse_dynamics_any_metric(panda, rng, metric):
    """(18): u = M(q̈_d + K_D(q̇_d − q̇) + K_P(q_d − q)) + C + G, whatever N and u1."""
    traj = gaussqp.Sinusoid(panda.q_rest, 0.2, period=3.0)
    task = gaussqp.JointTrajectoryTask(traj, kp=KP, kd=KD)
    ctrl = gaussqp.Controller(panda, [task], metric=metric, joint_law=gaussqp.paper_joint_law())
    for _ in range(5):
        q, v = random_state(panda, rng)
        t = rng.uniform(0, 3)
        s = traj(t)
        M, h, *_ = terms(panda, q, v, "panda_hand")
        printed = M @ (s.acc + KD * (s.vel - v) + KP * (s.pos - q)) + h  # (17) with +K_P
        assert_rel(ctrl.compute(q, v, t).u, printed)


def test_eq17_gaussqp_sign_is_stable_and_the_printed_one_is_not():
    """Eq. (17) through gaussqp's JointTrajectoryTask: its ``b`` read at states around the target
    (finite differences, exact here: ``b`` is affine in the error and the velocity) gives the
    error dynamics ë = −K_D ė − K_P e — both characteristic roots of s² + K_D s + K_P in the left
    half plane; the printed sign, b = … − K_P(q_d − q), puts one in the right half plane."""
    robot = gaussqp.load_robot("double_pendulum")
    qd = np.array([0.3, -0.2])
    task = gaussqp.JointTrajectoryTask(qd, kp=KP, kd=KD)
    task.bind(robot)

    def b(e, edot):  # the task's b at q = q_d − e, q̇ = −ė (a constant target: ė = −q̇)
        return task.evaluate(robot.update(qd - e, -edot), 0.0).b

    zero = np.zeros(2)
    Kp = np.column_stack([b(np.eye(2)[i], zero) - b(zero, zero) for i in range(2)])  # ∂b/∂e
    Kd = np.column_stack([b(zero, np.eye(2)[i]) - b(zero, zero) for i in range(2)])  # ∂b/∂ė
    np.testing.assert_allclose(Kp, KP * np.eye(2), rtol=1e-12)  # b = K_P e + K_D ė (ė = −q̇)
    np.testing.assert_allclose(Kd, KD * np.eye(2), rtol=1e-12)
    kp, kd = Kp[0, 0], Kd[0, 0]  # q̈ = b and ë = −q̈: ë = −kp e − kd ė
    assert np.roots([1.0, kd, kp]).real.max() < 0
    assert np.roots([1.0, kd, -kp]).real.max() > 0  # the printed sign: ë = +kp e − kd ė


def test_eq22_overactuated_muscles_identity_metric(rng):
    """(22): u = D⁺M(q̈_d + K_D(q̇_d − q̇) + K_P(q_d − q)) + D⁺(C + G) for the muscle matrix (20), N = I."""
    robot = gaussqp.load_robot("double_pendulum")
    arm = 0.05
    D = np.array([[-arm, arm, 0, 0], [0, 0, -arm, arm]])  # eq. (20)
    for _ in range(5):
        q, v = rng.uniform(-1, 1, 2), rng.normal(size=2)
        qd, vd, ad = rng.uniform(-1, 1, 2), rng.normal(size=2), rng.normal(size=2)
        data = robot.model.createData()
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(robot.model, data, q, v)
        qdd_star = ad + KD * (vd - v) + KP * (qd - q)
        printed = np.linalg.pinv(D) @ M @ qdd_star + np.linalg.pinv(D) @ h
        u = closed_form(M, -h, np.eye(2), qdd_star, D=D)  # Theorem 1, N = I, u1 = 0
        assert_rel(u, printed)
        # the task holds in the plant
        np.testing.assert_allclose(np.linalg.solve(M, D @ u - h), qdd_star, rtol=1e-9, atol=1e-9)


def test_eq22_is_specific_to_identity_metric(rng):
    """With another metric the generic answer differs from (22): (22) is N = I only."""
    robot = gaussqp.load_robot("double_pendulum")
    D = np.array([[-0.05, 0.05, 0, 0], [0, 0, -0.05, 0.04]])
    q, v = np.array([0.3, -0.4]), np.array([0.1, 0.2])
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(robot.model, data, q, v)
    b = rng.normal(size=2)
    printed = np.linalg.pinv(D) @ (M @ b + h)
    u = closed_form(M, -h, np.eye(2), b, N=np.diag([1.0, 4.0, 9.0, 16.0]), D=D)
    assert np.linalg.norm(u - printed) > 1e-3 * np.linalg.norm(printed)


def end_effector_case(panda, rng, metric):
    traj = gaussqp.figure_eight([0.3, 0.0, 0.5], 4.0)
    task = gaussqp.FramePositionTask("panda_hand", traj, kp=KP, kd=KD)
    law = gaussqp.RestPosture(kp=10.0, kd=5.0)
    ctrl = gaussqp.Controller(panda, [task], metric=metric, joint_law=law + gaussqp.GravityCompensation())
    q, v = random_state(panda, rng)
    t = rng.uniform(0, 4)
    M, h, J, Jdv, x, xdot = terms(panda, q, v, "panda_hand")
    u0 = M @ (10.0 * (panda.q_rest - q) - 5.0 * v)
    return ctrl.compute(q, v, t).u, M, h, J, Jdv, task_acceleration(traj, t, x, xdot), u0


@pytest.mark.parametrize("seed", range(5))
def test_eq29_resolved_acceleration(panda, seed):
    """(29), N = M⁻²: u = M J⁺(ẍ* − J̇q̇) + M(I − J⁺J)M⁻¹u0 + C + G."""
    u, M, h, J, Jdv, xs, u0 = end_effector_case(panda, np.random.default_rng(seed), "M^-2")
    Jp = np.linalg.pinv(J)
    printed = M @ Jp @ (xs - Jdv) + M @ (np.eye(7) - Jp @ J) @ np.linalg.solve(M, u0) + h
    assert_rel(u, printed)


@pytest.mark.parametrize("seed", range(5))
def test_eq30_khatib_operational_space(panda, seed):
    """(30), N = M⁻¹: u = JᵀΛ(ẍ* − J̇q̇) + C + G + M(I − M⁻¹JᵀΛJ)M⁻¹u0, Λ = (JM⁻¹Jᵀ)⁻¹."""
    u, M, h, J, Jdv, xs, u0 = end_effector_case(panda, np.random.default_rng(seed), "M^-1")
    Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    printed = J.T @ Lam @ (xs - Jdv) + h + M @ (np.eye(7) - np.linalg.solve(M, J.T) @ Lam @ J) @ np.linalg.solve(M, u0)
    assert_rel(u, printed)


@pytest.mark.parametrize("seed", range(5))
def test_eq31_identity_metric(panda, seed):
    """(31), N = I: u = (JM⁻¹)⁺(ẍ* − J̇q̇ + JM⁻¹(C + G)) + (I − (JM⁻¹)⁺JM⁻¹)u1, u1 = u0 + C + G."""
    u, M, h, J, Jdv, xs, u0 = end_effector_case(panda, np.random.default_rng(seed), "I")
    JMi = np.linalg.solve(M, J.T).T
    P = np.linalg.pinv(JMi)
    printed = P @ (xs - Jdv + JMi @ h) + (np.eye(7) - P @ JMi) @ (u0 + h)
    assert_rel(u, printed)


def test_three_laws_differ(panda):
    """The metrics genuinely give different torques (the tests above are not vacuous)."""
    us = [end_effector_case(panda, np.random.default_rng(7), m)[0] for m in ("M^-2", "M^-1", "I")]
    for a, b in [(0, 1), (0, 2), (1, 2)]:
        assert np.linalg.norm(us[a] - us[b]) > 1e-3 * np.linalg.norm(us[a])

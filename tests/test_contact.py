"""Constrained manipulators: the hand on a rigid wall (Pinocchio constraint dynamics in the plant).
Impedance control (33–38, corrected), the paper's hybrid law (41) as printed, and the law that
exerts the force: the contact force as an unknown of the problem."""

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp import closed_form
from gaussqp.constraints import TorqueBounds
from gaussqp.contacts import SurfaceContact
from gaussqp.environment import Surface
from gaussqp.joint_laws import GravityCompensation, RestPosture
from gaussqp.sim import _Plant
from gaussqp.tasks import ContactForceTask, ImpedanceTask

NORMAL = np.array([-1.0, 0.0, 0.0])  # the wall is in front of the hand (+x); its normal faces the robot
P_D, DEPTH = 500.0, 0.01


@pytest.fixture(scope="module")
def wall_setup(panda):
    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    plant, q0 = Surface(hand, NORMAL, "wall").attach(panda, "panda_hand", panda.q_rest)
    return plant, q0, hand


def test_surface_must_start_in_contact(panda):
    with pytest.raises(gaussqp.DefinitionError, match="must start on the surface"):
        Surface([0.5, 0, 0], NORMAL).attach(panda, "panda_hand", panda.q_rest)


def hand_effective_mass(panda):
    state = panda.update(panda.q_rest, np.zeros(7))
    J = panda.frame_jacobian(panda.frame_id("panda_hand"))[:3]
    return np.linalg.inv(J @ np.linalg.solve(state.M, J.T))


def impedance_run(panda, wall_setup, metric, Md, duration=2.0):
    plant, q0, hand = wall_setup
    target = gaussqp.Sinusoid(hand + DEPTH * -NORMAL, [0.0, 0.05, 0.0], period=4.0)  # 1 cm into the wall
    task = ImpedanceTask("panda_hand", target, mass=Md, damping=2 * np.sqrt(P_D * Md), stiffness=P_D, name="hand")
    ctrl = gaussqp.Controller(panda, [task], metric=metric, joint_law=gaussqp.paper_joint_law(),
                              force_frame="panda_hand")
    return gaussqp.simulate(ctrl, duration, plant=plant, q0=q0), target


@pytest.mark.parametrize("metric", ["M^-2", "M^-1"])
def test_impedance_is_realised_against_the_wall(panda, wall_setup, metric):
    """(33) holds along the run with the measured contact force: the hand presses with
    P_d · depth = 5 N and slides with the target along the (frictionless) wall."""
    Md = 10.0
    res, target = impedance_run(panda, wall_setup, metric, Md)
    F_C = -res.constraint_forces  # what the hand exerts on the wall
    assert np.all(F_C[:, 0] > 0)  # always pressing: the bilateral plant never had to pull
    np.testing.assert_allclose(F_C[500:, 0], P_D * DEPTH, rtol=5e-4)  # measured 1.6e-4
    # (33) residual from the plant's truth: ẋ = J q̇, ẍ by differences of ẋ (1 ms), F_C one tick old
    fid = panda.frame_id("panda_hand")
    xdot = np.array([(panda.update(q[:7], v[:7]), panda.frame_jacobian(fid)[:3] @ v[:7])[1]
                     for q, v in zip(res.q, res.v)])
    xddot = np.gradient(xdot, 1e-3, axis=0)
    s = [target(t) for t in res.t]
    Dd = 2 * np.sqrt(P_D * Md)
    residual = (Md * (np.array([x.acc for x in s]) - xddot) + Dd * (np.array([x.vel for x in s]) - xdot)
                + P_D * (np.array([x.pos for x in s]) - res.task_position["hand"]) - F_C)
    # normal: < 2 mN of 5 N; tangential: < 0.1 N against M_d ẍ_d ≈ 1.2 N (differencing, one-tick delay)
    assert np.abs(residual[10:-2, 0]).max() < 2e-3
    assert np.abs(residual[10:-2, 1:]).max() < 0.1


def test_impedance_laws_differ_only_in_joint_space(panda, wall_setup):
    """M⁻² (35/36) and M⁻¹ (37/38) realise the same hand behaviour; the joints move differently."""
    a, _ = impedance_run(panda, wall_setup, "M^-2", 10.0, duration=1.0)
    b, _ = impedance_run(panda, wall_setup, "M^-1", 10.0, duration=1.0)
    # measured: hands within 5.1e-7 m, forces within 5.2e-5 N, joints apart by 0.10 rad
    np.testing.assert_allclose(a.task_position["hand"], b.task_position["hand"], rtol=0, atol=2e-6)
    np.testing.assert_allclose(a.constraint_forces, b.constraint_forces, rtol=0, atol=2e-4)
    assert np.abs(a.q[:, :7] - b.q[:, :7]).max() > 0.05


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the unstable run blows up, as it should
def test_impedance_against_rigid_wall_needs_enough_desired_mass(panda, wall_setup):
    """With a one-tick-old force measurement the force loop iterates F ← (1 − Λ_n/M_d) F + …:
    stable for M_d > Λ_n / 2 (Λ_n: the hand's apparent mass along the normal), unstable below."""
    lam_n = hand_effective_mass(panda)[0, 0]
    impedance_run(panda, wall_setup, "M^-1", 0.6 * lam_n, duration=0.5)  # stable
    with pytest.raises(gaussqp.NonFiniteError):
        impedance_run(panda, wall_setup, "M^-1", 0.35 * lam_n, duration=0.5)


@pytest.mark.parametrize("metric", ["M^-2", "M^-1", "I"])
def test_printed_hybrid_law_41_exerts_no_contact_force(panda, wall_setup, metric):
    """(41): u1 = C + G + J_φᵀ F_d, then Theorem 3 with the constraint A_φ q̈ = b_φ. On the rigid wall
    the contact force does not depend on F_d (and for N = M⁻¹ u itself does not)."""
    plant, q0, _ = wall_setup
    state = panda.update(panda.q_rest, np.zeros(7))
    fid = panda.frame_id("panda_hand")
    J_phi = NORMAL[None, :] @ panda.frame_jacobian(fid)[:3]
    b_phi = -np.array([NORMAL @ panda.frame_drift(fid)[:3]])
    N = gaussqp.metrics.as_metric(metric)
    L = N.factor(state)
    N_mat = np.eye(7) if L is None else np.linalg.inv(L @ L.T)
    dyn = _Plant(plant)
    forces, torques = [], []
    for F_d in (0.0, 10.0, 40.0):
        u1 = state.h - J_phi.T @ np.array([F_d])  # press with F_d along −n
        u = closed_form(state.M, -state.h, J_phi, b_phi, N=N_mat, u1=u1)
        dyn.acceleration(q0, np.zeros(9), plant.D @ u)
        forces.append(-dyn.forces())
        torques.append(u)
    # the only forces are those of the surface's 1 mg carriage bodies (its weight, its inertia
    # as the arm moves it): micro-newtons, whatever F_d — up to 40 N — was asked for
    for f in forces:
        assert np.abs(f).max() < 1e-6 * 40.0 * 3
        assert abs(f[0]) < 1e-6 * 40.0
    assert np.abs(forces[2] - forces[0]).max() < 1e-6 * 40.0
    if metric == "M^-1":
        np.testing.assert_allclose(torques[2], torques[0], atol=1e-9)
    else:
        assert np.linalg.norm(torques[2] - torques[0]) > 1e-3  # the term moves the arm, not the wall


@pytest.mark.parametrize("metric", ["M^-2", "M^-1", "I"])
def test_hybrid_force_position_with_contact_force_unknown(panda, wall_setup, metric):
    """The force as an unknown: the hand slides along the wall on its path while pressing 10 N."""
    plant, q0, hand = wall_setup
    contact = SurfaceContact("panda_hand", NORMAL)
    slide = gaussqp.FramePositionTask("panda_hand", gaussqp.Sinusoid(hand[1:], [0.05, 0.0], period=4.0),
                                      kp=100, axes="yz", name="slide")
    press = ContactForceTask(contact, gaussqp.MinimumJerk([0.0], [10.0], 1.0), name="press")
    ctrl = gaussqp.Controller(panda, [slide, press], metric=metric, joint_law=gaussqp.paper_joint_law(),
                              contacts=[contact], constraints=[TorqueBounds()])
    cmd = ctrl.compute(panda.q_rest, np.zeros(7), 2.0)
    assert cmd.constraint_forces[0] == pytest.approx(10.0)
    res = gaussqp.simulate(ctrl, 3.0, plant=plant, q0=q0)
    pressing = -res.constraint_forces[:, :3] @ -NORMAL
    assert np.abs(pressing[1000:] - 10.0).max() < 2e-3  # measured 9e-5 (M⁻²), 1.1e-4 (M⁻¹), 5.8e-4 N (I)
    assert res.rms_errors["slide"] < 8e-4  # measured 7.03e-4 m (the start, at rest on a moving target)
    np.testing.assert_allclose(res.task_position["press"][1001:, 0], pressing[1000:-1], atol=1e-9)  # the sensor
    y = res.task_position["slide"][:, 0]
    assert y.max() - y.min() > 0.09  # it did slide: the 10 cm of the target's ±5 cm (measured 0.09997 m)


def test_contact_force_task_needs_its_contact(panda):
    contact = SurfaceContact("panda_hand", NORMAL)
    press = ContactForceTask(contact, 10.0)
    with pytest.raises(gaussqp.DefinitionError, match="not in contacts"):
        gaussqp.Controller(panda, [gaussqp.JointTrajectoryTask(panda.q_rest), press])


def test_sticking_contact_friction_pyramid(panda):
    """A sticking contact with μ = 0.2 and a task that pulls sideways: the QP keeps the contact force
    inside the pyramid (a bound of the problem)."""
    contact = SurfaceContact("panda_hand", NORMAL, sliding=False, mu=0.2)
    press = ContactForceTask(contact, 10.0, name="press")
    posture = gaussqp.JointTrajectoryTask(panda.q_rest + 0.3, kp=50, name="posture", weight=1.0)
    ctrl = gaussqp.Controller(panda, [press, posture], metric="M^-1", contacts=[contact])
    cmd = ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    f = cmd.constraint_forces
    n, (t1, t2) = contact.normal, contact.tangents
    assert n @ f == pytest.approx(10.0, rel=1e-6)
    assert abs(t1 @ f) <= 0.2 * (n @ f) + 1e-6 and abs(t2 @ f) <= 0.2 * (n @ f) + 1e-6
    slippery = SurfaceContact("panda_hand", NORMAL, sliding=False, mu=100.0)
    free = gaussqp.Controller(panda, [ContactForceTask(slippery, 10.0, name="press"), posture], metric="M^-1",
                              contacts=[slippery])
    f_free = free.compute(panda.q_rest, np.zeros(7), 0.0).constraint_forces
    assert max(abs(t1 @ f_free), abs(t2 @ f_free)) > 0.2 * 10.0  # the bound did bind


def _impedance_state(panda, seed=4):
    rng = np.random.default_rng(seed)
    q = panda.q_rest + 0.2 * rng.standard_normal(7)
    v = rng.standard_normal(7)
    F_C = np.array([6.0, -2.0, 3.0])  # measured force the hand exerts [N]
    return q, v, F_C


def _impedance_terms(panda, q, v, F_C, Md, Dd, Pd, target):
    """Everything the printed laws are written in, from Pinocchio directly (not the task)."""
    model, data = panda.model, panda.model.createData()
    fid = panda.frame_id("panda_hand")
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    x = data.oMf[fid].translation.copy()
    pin.forwardKinematics(model, data, q, v, np.zeros(7))
    Jdqd = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    s = target(0.3)
    force = Md @ s.acc + Dd @ (s.vel - J @ v) + Pd @ (s.pos - x) - F_C  # eq. (33) solved for M_d ẍ
    u0 = M @ (10.0 * pin.difference(model, q, panda.q_rest) - 2.0 * np.sqrt(10.0) * v)  # RestPosture(10)
    return M, h + J.T @ F_C, J, x, Jdqd, force, u0


@pytest.mark.parametrize("metric", ["M^-2", "M^-1"])
def test_corrected_impedance_laws_34_to_38_are_the_controller(panda, metric):
    """(34) as corrected — A = M_d J, b = M_d ẍ_d + D_d(ẋ_d − Jq̇) + P_d(x_d − f) − F_C − M_d J̇q̇ —
    and the closed laws it yields with u1 = h + JᵀF_C + u0 (the h of (35)–(38) must include JᵀF_C
    under plant (32)): for N = M⁻¹ the corrected (38)
    u = JᵀΛM_d⁻¹(M_d ẍ_d + D_d(ẋ_d − Jq̇) + P_d(x_d − f) − F_C) − JᵀΛJ̇q̇ + h + JᵀF_C + (I − JᵀΛJM⁻¹)u0,
    Λ = (JM⁻¹Jᵀ)⁻¹; for N = M⁻² the corrected (36)
    u = MJ⁺M_d⁻¹(…) − MJ⁺J̇q̇ + h + JᵀF_C + M(I − J⁺J)M⁻¹u0 — each written out from Pinocchio's
    quantities and compared with the controller's answer, to 1e-9 relative."""
    from gaussqp.trajectories import Sinusoid

    q, v, F_C = _impedance_state(panda)
    panda.update(panda.q_rest, np.zeros(7))
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    target = Sinusoid(x0, [0.02, 0.03, 0.01], period=2.0, phase=[0.0, 0.5, 1.0])
    Md, Dd, Pd = np.diag([2.0, 3.0, 4.0]), np.diag([40.0, 30.0, 20.0]), np.diag([400.0, 300.0, 200.0])
    task = ImpedanceTask("panda_hand", target, mass=Md, damping=Dd, stiffness=Pd, name="hand")
    ctrl = gaussqp.Controller(panda, [task], metric, RestPosture(10.0) + GravityCompensation(),
                              force_frame="panda_hand")
    cmd = ctrl.compute(q, v, 0.3, external_force=F_C)
    M, h_fc, J, x, Jdqd, force, u0 = _impedance_terms(panda, q, v, F_C, Md, Dd, Pd, target)
    eq = cmd.equations[0]  # (34), corrected
    np.testing.assert_allclose(eq.A, Md @ J, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(eq.b, force - Md @ Jdqd, rtol=1e-10, atol=1e-10)
    Minv_Jt = np.linalg.solve(M, J.T)
    if metric == "M^-1":
        Lam = np.linalg.inv(J @ Minv_Jt)
        u = J.T @ Lam @ np.linalg.solve(Md, force) - J.T @ Lam @ Jdqd + h_fc + u0 - J.T @ Lam @ (Minv_Jt.T @ u0)
    else:
        J_pinv = np.linalg.pinv(J)
        u = M @ J_pinv @ np.linalg.solve(Md, force) - M @ J_pinv @ Jdqd + h_fc \
            + M @ (np.eye(7) - J_pinv @ J) @ np.linalg.solve(M, u0)
    np.testing.assert_allclose(cmd.u, u, rtol=1e-9, atol=1e-9 * np.abs(u).max())
    # with the printed h (without JᵀF_C) the law misses by exactly that term (here 3.5 % of |u|)
    missed = np.linalg.norm(cmd.u - (u - J.T @ F_C)) / np.linalg.norm(u)
    assert missed == pytest.approx(np.linalg.norm(J.T @ F_C) / np.linalg.norm(u), rel=1e-9) and missed > 0.01

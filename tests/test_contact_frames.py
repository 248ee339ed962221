"""Contacts whose axes are not the world's: a yawed sole, a tilted sole, a point on a tilted plane,
and a sole made later at a yaw. Every check is against a reference written here from Pinocchio
(frame Jacobians and classical accelerations in the frame's own axes, ``crba``/``nonLinearEffects``)
and from the definition of the contact wrench cone (Caron, Pham & Nakamura, ICRA 2015: the wrenches
of friction-pyramid forces at the four corners of the rectangle, in the sole's frame) — an LP over
the corner forces, not the library's ``wrench_cone``. A rotation dropped or transposed in
``SoleContact``/``PointContact`` moves the rows off the frame's axes by the yaw or tilt (0.3 and
0.2 rad here, so by ~0.3 of their size) and fails these tests."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

import gaussqp
from gaussqp.contacts import PointContact, SoleContact
from gaussqp.environment import Table
from gaussqp.tasks import CoMTask, ContactWrenchTask, PostureTask

LENGTH, WIDTH, MU = 0.22, 0.12, 0.4  # not the defaults (0.20 × 0.13 m, μ = 0.3): each must reach the cone
HIP_YAW, ANKLE_ROLL = 7, 12  # q indices of leg_left_1_joint (RZ) and leg_left_6_joint (RX)


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def talos_at(talos, index, angle):
    """A copy of Talos whose rest posture has joint ``index`` turned by ``angle`` (the left sole
    yawed by the hip, or rolled by the ankle)."""
    robot = talos.copy()
    q = talos.q_rest.copy()
    q[index] += angle
    robot.q_rest = q
    return robot


def local_terms(robot, q, v, frame):
    """From Pinocchio alone: the frame's Jacobian and classical acceleration at q̈ = 0 in the
    frame's own axes (LOCAL: linear rows are the origin's velocity in the sole axes), its rotation,
    and M, h."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL).vector
    R = data.oMf[fid].rotation.copy()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    return J, drift, R, M, h


def corner_lp(wrench, mu=MU, half=(0.5 * LENGTH, 0.5 * WIDTH)):
    """Whether the sole-frame wrench (f, τ at the sole's centre) is made by forces in the friction
    pyramids |f_x|, |f_y| ≤ μ f_z at the rectangle's corners: an LP on the 12 corner forces."""
    corners = [np.array([sx * half[0], sy * half[1], 0.0]) for sx in (1, -1) for sy in (1, -1)]
    A_eq = np.zeros((6, 12))
    A_ub = np.zeros((16, 12))
    for i, c in enumerate(corners):
        for k in range(3):
            e = np.eye(3)[k]
            A_eq[:3, 3 * i + k], A_eq[3:, 3 * i + k] = e, np.cross(c, e)
        for j, row in enumerate(([1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu])):
            A_ub[4 * i + j, 3 * i:3 * i + 3] = row
    res = linprog(np.zeros(12), A_ub=A_ub, b_ub=np.zeros(16), A_eq=A_eq, b_eq=wrench, bounds=[(None, None)] * 12,
                  method="highs")
    return res.status == 0


def one_foot_controller(robot, contact):
    """Talos on its left sole alone, its CoM asked to accelerate at (2, 8, 0) m/s² (kp = 100 on a
    (2, 8) cm offset): more than the sole's friction (μ = 0.4) allows, so the cone binds and the
    relaxed CoM task does what the cone allows."""
    robot.update(robot.q_rest, np.zeros(robot.nv))
    tasks = [CoMTask(robot.com() + [0.02, 0.08, 0.0], kp=100, kd=20), PostureTask(kp=10, weight=1e-3)]
    return gaussqp.Controller(robot, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=[contact], on_infeasible="relax")


@pytest.mark.parametrize("index,angle,tilted", [(HIP_YAW, 0.3, False), (ANKLE_ROLL, 0.2, True)],
                         ids=["yawed", "tilted"])
def test_sole_rows_are_the_frame_jacobian_in_the_sole_axes(talos, index, angle, tilted):
    """A yawed sole (hip yaw 0.3 rad) and a tilted one (ankle roll 0.2 rad, on a surface of that
    normal): the 6 motion rows are Pinocchio's LOCAL frame Jacobian, γ = −(LOCAL classical
    acceleration at q̈ = 0) — the sole's own axes (measured: equal to 3e-16)."""
    robot = talos_at(talos, index, angle)
    robot.update(robot.q_rest, np.zeros(robot.nv))
    R0 = robot.frame_placement(robot.frame_id("left_sole_link")).rotation.copy()
    # the sole really is yawed / tilted by the angle
    assert np.isclose(np.arctan2(R0[1, 0], R0[0, 0]), 0.0 if tilted else angle, atol=1e-9)
    assert np.isclose(np.arccos(R0[2, 2]), angle if tilted else 0.0, atol=1e-6)
    contact = SoleContact("left_sole_link", normal=R0[:, 2], name="left")
    contact.bind(robot)
    contact.place(robot.update(robot.q_rest, np.zeros(robot.nv)))  # put down at the rest posture
    rng = np.random.default_rng(0)
    q = pin.integrate(robot.model, robot.q_rest, rng.normal(0, 0.05, robot.nv))
    v = rng.normal(0, 0.5, robot.nv)
    J, drift, R, *_ = local_terms(robot, q, v, "left_sole_link")
    eq = contact.equation(robot.update(q, v))
    # at q (perturbed) the contact axes are the rest sole's (fixed with the contact), so compare
    # in those: blockdiag(R0ᵀ R) maps the LOCAL rows at q into the rest sole's axes
    T = np.kron(np.eye(2), R0.T @ R)
    np.testing.assert_allclose(eq.J, T @ J, atol=1e-12)
    np.testing.assert_allclose(eq.gamma, -(T @ drift), atol=1e-10)
    # and at the rest posture they are exactly the LOCAL ones
    J0, drift0, *_ = local_terms(robot, robot.q_rest, v, "left_sole_link")
    eq0 = contact.equation(robot.update(robot.q_rest, v))
    np.testing.assert_allclose(eq0.J, J0, atol=1e-12)
    np.testing.assert_allclose(eq0.gamma, -drift0, atol=1e-10)


@pytest.mark.parametrize("index,angle", [(HIP_YAW, 0.3), (ANKLE_ROLL, 0.2)], ids=["yawed", "tilted"])
def test_sole_wrench_is_in_the_rectangle_cone_of_the_sole_frame_and_on_its_edge(talos, index, angle):
    """Talos on its yawed or tilted left sole alone: the controller's wrench λ, put through the
    dynamics (M q̈ + h = S u + J_localᵀ λ, Pinocchio's terms: measured 1.7e-15 relative), is a sole-
    frame wrench; it is made by corner forces in their friction pyramids (LP), and the cone binds
    both in friction and in the centre of pressure (the same LP with μ, or with the sole, 0.5 %
    smaller has no answer) — so a cone expressed in
    other axes than the sole's would put it outside or inside, not on the edge."""
    robot = talos_at(talos, index, angle)
    robot.update(robot.q_rest, np.zeros(robot.nv))
    R0 = robot.frame_placement(robot.frame_id("left_sole_link")).rotation.copy()
    contact = SoleContact("left_sole_link", size=(LENGTH, WIDTH), normal=R0[:, 2], mu=MU, name="left")
    ctrl = one_foot_controller(robot, contact)
    q, v = robot.q_rest, np.zeros(robot.nv)
    cmd = ctrl.compute(q, v, 0.0)
    assert cmd.relaxed and cmd.residuals["com"] > 0.1  # the CoM cannot be held: the cone binds
    lam = cmd.constraint_forces
    J, _, _, M, h = local_terms(robot, q, v, "left_sole_link")
    lhs, rhs = M @ cmd.qdd + h, robot.D @ cmd.u + J.T @ lam
    assert np.linalg.norm(lhs - rhs) <= 1e-12 * np.linalg.norm(lhs)
    assert lam[2] > 100.0  # it carries the robot
    assert corner_lp(lam)
    # friction binds at this μ and the centre of pressure at this size: each shrunk alone by 0.5 %,
    # no corner forces make λ (a cone built with another μ or size binds elsewhere)
    assert not corner_lp(lam, mu=0.995 * MU)
    assert not corner_lp(lam, half=(0.4975 * LENGTH, 0.4975 * WIDTH))


def test_point_contact_on_a_tilted_plane_rows_forces_and_pyramid(panda):
    """A point contact with normal n tilted 0.3 rad from z: its axes are (t1, t2, n) with t1 the
    world x projected on the plane (the documented convention, rebuilt here); its rows are those
    axes' transposes times the origin's world Jacobian; the force it predicts, in world axes
    ``f_w = [t1 t2 n] λ``, closes the arm's dynamics (M q̈ + h = u + J_pᵀ f_w) and keeps the hand
    still; asked for more tangential force than μ allows, it sits on the pyramid's face."""
    n = np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    t1 = np.array([1.0, 0.0, 0.0]) - n[0] * n
    t1 /= np.linalg.norm(t1)
    axes = np.column_stack([t1, np.cross(n, t1), n])
    contact = PointContact("panda_hand", normal=n, mu=0.6, f_min=2.0, name="hand")  # μ not the default 0.5
    hold = gaussqp.JointTrajectoryTask(panda.q_rest, kp=10, name="posture", weight=1e-2)
    model, data = panda.model, panda.model.createData()
    fid = panda.frame_id("panda_hand")
    rng = np.random.default_rng(1)
    q, v = panda.q_rest + rng.normal(0, 0.1, 7), rng.normal(0, 0.3, 7)
    Jp = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    pin.forwardKinematics(model, data, q, v, np.zeros(7))
    pin.updateFramePlacements(model, data)
    a0 = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    contact.bind(panda)
    eq = contact.equation(panda.update(q, v))
    np.testing.assert_allclose(eq.J, axes.T @ Jp, atol=1e-12)
    np.testing.assert_allclose(eq.gamma, -(axes.T @ a0), atol=1e-10)
    for reference, binding in (([1.5, -1.0, 8.0], False), ([10.0, 0.0, 8.0], True)):
        press = ContactWrenchTask(contact, reference=reference, weight=None if not binding else 1.0, name="press")
        ctrl = gaussqp.Controller(panda, [hold, press], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                                  contacts=[contact])
        cmd = ctrl.compute(q, v, 0.0)
        f_w = axes @ cmd.constraint_forces
        np.testing.assert_allclose(M @ cmd.qdd + h, cmd.u + Jp.T @ f_w, atol=1e-8 * np.abs(h).max())
        np.testing.assert_allclose(Jp @ cmd.qdd + a0, 0.0, atol=1e-9)  # the hand does not accelerate
        fn, ft1, ft2 = f_w @ n, f_w @ axes[:, 0], f_w @ axes[:, 1]
        if not binding:  # met exactly, in the tilted axes
            np.testing.assert_allclose([ft1, ft2, fn], reference, atol=1e-8)
        else:  # 10 N asked along t1 with μ f_n ≈ 5 N allowed: on the face f_t1 = μ f_n
            assert ft1 == pytest.approx(0.6 * fn, rel=1e-6) and abs(ft2) <= 0.6 * fn + 1e-9 and fn >= 2.0 - 1e-9


def test_pressing_on_a_tilted_table_pushes_along_its_normal(panda):
    """End to end: the hand on a Table tilted 0.3 rad (Pinocchio's frictional contact in the
    plant), the controller's PointContact with the same normal asked for 10 N along it. The
    plant's force on the hand is 10 N along the table's normal (measured within 7e-10 N from the
    second step on, the gap 9e-10 m); had either side ignored the tilt, 10 N along world z would leave a 3 N tangential part."""
    n = np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    plant = Table(hand, n, mu=0.5).attach(panda, "panda_hand")
    contact = PointContact("panda_hand", normal=n, mu=0.5, f_min=0.0, name="hand")
    press = ContactWrenchTask(contact, reference=[0.0, 0.0, 10.0], weight=None, name="press")
    hold = gaussqp.JointTrajectoryTask(panda.q_rest, kp=20, name="posture", weight=1.0)
    ctrl = gaussqp.Controller(panda, [hold, press], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              contacts=[contact])
    res = gaussqp.simulate(ctrl, 0.3, plant=plant)
    f = res.constraint_forces  # the table's force on the hand, world axes
    assert np.abs(f[0] - 10.0 * n).max() < 1e-4  # the first step (measured 1.8e-5 N)
    err = np.abs(f[1:] - 10.0 * n).max()
    assert err < 1e-8, err
    assert np.abs(res.closure_gap).max() < 1e-8


def test_a_sole_made_later_at_a_yaw_uses_the_sole_axes_it_lands_with(talos):
    """Talos's right foot yawed 0.3 rad by the hip (flat on the floor, at a posture that is not its
    rest posture), its contact made with ``add_contact`` at that posture: the contact's rows there
    are the sole's LOCAL frame Jacobian — the axes of the foot as it is placed, which the wrench
    cone of its rectangle must use — not the axes of the foot at the rest posture."""
    robot = talos.copy()
    q = robot.q_rest.copy()
    q[13] += 0.3  # leg_right_1_joint (hip yaw): the right sole yawed 0.3 rad, still flat at z = 0
    left = SoleContact("left_sole_link", name="left")
    robot.update(q, np.zeros(robot.nv))
    ctrl = gaussqp.Controller(robot, [CoMTask(robot.com().copy()), PostureTask(weight=1e-3)], metric="torque-limited",
                              contacts=[left])
    v = np.zeros(robot.nv)
    ctrl.compute(q, v, 0.0)  # the controller has seen the yawed posture
    right = SoleContact("right_sole_link", name="right")
    ctrl.add_contact(right, 0.0, 0.1)
    J, drift, R, *_ = local_terms(robot, q, v, "right_sole_link")
    assert np.isclose(np.arctan2(R[1, 0], R[0, 0]), 0.3, atol=1e-9) and np.isclose(R[2, 2], 1.0)
    state = robot.update(q, v)
    closures, _, _ = ctrl.contacts.equations(state, 0.05)
    np.testing.assert_allclose(closures[1].J, J, atol=1e-9)


def test_a_sole_made_later_on_a_robot_whose_rest_posture_has_the_yaw(talos):
    """The same sole made later, on a robot whose rest posture already yaws it 0.3 rad: its rows
    are the LOCAL frame Jacobian there (what the test above asks for any posture)."""
    robot = talos_at(talos, 13, 0.3)
    q, v = robot.q_rest, np.random.default_rng(4).normal(0, 0.3, robot.nv)
    robot.update(q, np.zeros(robot.nv))
    ctrl = gaussqp.Controller(robot, [CoMTask(robot.com().copy()), PostureTask(weight=1e-3)], metric="torque-limited",
                              contacts=[SoleContact("left_sole_link", name="left")])
    ctrl.add_contact(SoleContact("right_sole_link", name="right"), 0.0, 0.1)
    J, drift, R, *_ = local_terms(robot, q, v, "right_sole_link")
    assert np.isclose(np.arctan2(R[1, 0], R[0, 0]), 0.3, atol=1e-9)
    closures, _, _ = ctrl.contacts.equations(robot.update(q, v), 0.05)
    np.testing.assert_allclose(closures[1].J, J, rtol=0, atol=1e-12)
    np.testing.assert_allclose(closures[1].gamma, -drift, rtol=0, atol=1e-10)

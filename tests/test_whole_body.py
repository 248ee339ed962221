"""Whole-body control on Talos: floating base, contact wrench cone, CoM / orientation / posture
tasks, contacts made and broken, the floor plant, and the scenarios end to end."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

import gaussqp
from gaussqp.constraints import TorqueBounds
from gaussqp.contacts import PointContact, SoleContact, wrench_cone
from gaussqp.environment import Floor
from gaussqp.sim import _FrictionalPlant, contact_report
from gaussqp.tasks import CoMTask, OrientationTask, PostureTask


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def feet(**kw):
    return [SoleContact("left_sole_link", name="left", **kw), SoleContact("right_sole_link", name="right", **kw)]


def test_talos_is_a_floating_base_standing_flat_on_the_floor(talos):
    assert (talos.nq, talos.nv, talos.nu) == (39, 38, 32) and talos.floating
    np.testing.assert_array_equal(talos.D, np.eye(38)[:, 6:])
    np.testing.assert_array_equal(talos.u_max, talos.model.effortLimit[6:])
    pin.framesForwardKinematics(talos.model, talos.data, talos.q_rest)
    for sole in ("left_sole_link", "right_sole_link"):
        M = talos.data.oMf[talos.frame_id(sole)]
        for corner in SoleContact(sole).corners():
            assert abs(M.act(corner)[2]) < 1e-9  # all eight corners on z = 0
    with pytest.raises(gaussqp.MetricError, match="'I', 'torque-limited' or an SPD array of size 32"):
        gaussqp.Controller(talos, [CoMTask(np.zeros(3))], metric="M^-1")


def test_urdf_gets_a_free_flyer_by_option():
    from gaussqp.robot import shipped_robot_path

    arm = gaussqp.load_robot(str(shipped_robot_path("prismatic2")), floating_base=True)
    assert arm.floating and arm.nq == 2 + 7 and arm.nu == 2


# -- the wrench cone (Caron, Pham & Nakamura 2015) -------------------------------------------------
X, Y, MU = 0.10, 0.065, 0.3
CORNERS = np.array([[sx * X, sy * Y, 0.0] for sx in (1, -1) for sy in (1, -1)])


def corner_wrench(forces):
    return np.concatenate([forces.sum(0), sum(np.cross(c, f) for c, f in zip(CORNERS, forces))])


def test_corner_forces_in_their_pyramids_give_wrenches_in_the_cone(rng):
    K = wrench_cone(X, Y, MU)
    assert K.shape == (16, 6)
    for _ in range(5000):
        fn = rng.uniform(0, 1, 4)
        ft = rng.uniform(-1, 1, (4, 2)) * MU * fn[:, None]
        assert (K @ corner_wrench(np.column_stack([ft, fn]))).max() <= 1e-12


def test_every_wrench_in_the_cone_comes_from_corner_forces(rng):
    """The converse (the cone is not larger than the hull): an LP finds corner forces."""
    K = wrench_cone(X, Y, MU)
    A_eq = np.zeros((6, 12))
    for i, c in enumerate(CORNERS):
        for k in range(3):
            e = np.eye(3)[k]
            A_eq[:3, 3 * i + k], A_eq[3:, 3 * i + k] = e, np.cross(c, e)
    pyramid = np.zeros((16, 12))
    for i in range(4):
        for j, row in enumerate(([1, 0, -MU], [-1, 0, -MU], [0, 1, -MU], [0, -1, -MU])):
            pyramid[4 * i + j, 3 * i:3 * i + 3] = row
    checked = 0
    while checked < 300:
        w = np.concatenate([rng.uniform(-MU, MU, 2), [1.0], rng.uniform(-Y, Y, 1), rng.uniform(-X, X, 1),
                            rng.uniform(-0.1, 0.1, 1)])
        if (K @ w).max() > 0:
            continue
        checked += 1
        res = linprog(np.zeros(12), A_ub=pyramid, b_ub=np.zeros(16), A_eq=A_eq, b_eq=w, bounds=[(None, None)] * 12)
        assert res.status == 0, w


# -- tasks ---------------------------------------------------------------------------------------
def finite_difference_check(task, robot, rng, fd=1e-6):
    """A and J̇q̇ of a task against finite differences of its own kinematics: along q(t) with
    q̇ = v, q̈ = a, the task's position x(t) has ẍ = A a + J̇ v; so b at K = 0 … rather: the
    rows A (velocity map) and the drift (A·a + drift = ẍ)."""
    q = pin.integrate(robot.model, robot.q_rest, rng.normal(0, 0.2, robot.nv))
    v, a = rng.normal(0, 0.5, robot.nv), rng.normal(0, 0.5, robot.nv)

    def position(qq):  # the CoM from Pinocchio directly, not through the task
        return pin.centerOfMass(robot.model, robot.model.createData(), qq).copy()

    def q_at(t):
        return pin.integrate(robot.model, q, v * t + 0.5 * a * t * t)

    x0, xp, xm = position(q), position(q_at(fd)), position(q_at(-fd))
    eq = task.evaluate(robot.update(q, v), 0.0)
    xdot = (xp - xm) / (2 * fd)
    xddot = (xp - 2 * x0 + xm) / fd**2
    drift = eq.A @ np.zeros(robot.nv)  # noqa: F841 - the attractor's b holds −J̇q̇
    return eq, xdot, xddot, v, a


def test_com_task_rows_and_drift_match_finite_differences(talos, rng):
    task = CoMTask(np.zeros(3), kp=0.0, kd=0.0)
    task.bind(talos)
    eq, xdot, xddot, v, a = finite_difference_check(task, talos, rng, fd=1e-4)
    # measured 3.2e-9 and 3.6e-9 (central differences at 1e-4: truncation and rounding)
    np.testing.assert_allclose(eq.A @ v, xdot, rtol=0, atol=1.5e-8)
    # b = 0 − J̇q̇ with zero gains: ẍ = A a − b
    np.testing.assert_allclose(eq.A @ a - eq.b, xddot, rtol=0, atol=1.5e-8)


def test_orientation_task_rows_and_drift(talos, rng):
    """Angular rows: A v is the world angular velocity; with zero gains b = −J̇_ω q̇ equals
    −(angular acceleration at zero q̈) from finite differences of the frame's rotation."""
    task = OrientationTask("torso_2_link", kp=0.0, kd=0.0)
    task.bind(talos)
    q = pin.integrate(talos.model, talos.q_rest, rng.normal(0, 0.2, talos.nv))
    v = rng.normal(0, 0.5, talos.nv)
    fid = talos.frame_id("torso_2_link")

    def omega(qq, vv):
        talos.update(qq, vv)
        return talos.frame_jacobian(fid)[3:] @ vv

    eq = task.evaluate(talos.update(q, v), 0.0)
    dt = 1e-6
    w_dot = (omega(pin.integrate(talos.model, q, v * dt), v) - omega(pin.integrate(talos.model, q, -v * dt), v)) / (2 * dt)
    np.testing.assert_allclose(-eq.b, w_dot, rtol=0, atol=1e-9)  # measured 1.1e-10 (|ω̇| ~ 1)
    talos.update(q, v)
    R0 = talos.frame_placement(fid).rotation.copy()
    talos.update(pin.integrate(talos.model, q, v * dt), v)
    R1 = talos.frame_placement(fid).rotation.copy()
    np.testing.assert_allclose(eq.A @ v, pin.log3(R1 @ R0.T) / dt, rtol=0, atol=2e-6)  # one-sided: measured 5e-7


def test_posture_task_leaves_the_free_flyer_alone(talos, rng):
    """Away from the rest posture (base and joints moved, moving): A selects the 32 joints and
    b = K_P (q_d ⊖ q) − K_D q̇ on them with diagonal gains (Pinocchio's difference; to 1e-12),
    whatever the base does."""
    kp, kd = np.linspace(5.0, 20.0, 32), np.linspace(1.0, 3.0, 32)
    task = PostureTask(kp=kp, kd=kd)
    task.bind(talos)
    q = pin.integrate(talos.model, talos.q_rest, rng.normal(0, 0.2, talos.nv))
    v = rng.normal(0, 0.5, talos.nv)
    eq = task.evaluate(talos.update(q, v), 0.0)
    assert eq.A.shape == (32, 38) and not eq.A[:, :6].any() and np.array_equal(eq.A[:, 6:], np.eye(32))
    expected = kp * pin.difference(talos.model, q, talos.q_rest)[6:] - kd * v[6:]
    np.testing.assert_allclose(eq.b, expected, rtol=0, atol=1e-12)
    assert np.abs(expected).min() > 1e-3  # every joint's error and velocity enter
    q2 = q.copy()
    q2[:7] = pin.integrate(talos.model, talos.q_rest, rng.normal(0, 0.5, talos.nv))[:7]  # another base pose
    np.testing.assert_allclose(task.evaluate(talos.update(q2, v), 0.0).b, expected, rtol=0, atol=1e-12)


# -- the controller with contacts ----------------------------------------------------------------
def test_standing_still_is_the_static_command_and_the_plant_agrees(talos):
    """At rest with the CoM on target, the command holds the robot still: the controller's q̈ is
    zero, and one step of the floor plant (corner contacts, ADMM) gives the same q̈ and the
    weight split between the soles as the controller predicts."""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    ctrl = gaussqp.Controller(talos, [CoMTask(talos.com().copy()), PostureTask(weight=1e-3)], metric="torque-limited",
                              joint_law=gaussqp.GravityCompensation(), contacts=feet(), constraints=[TorqueBounds()])
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    assert np.abs(cmd.qdd).max() < 1e-11  # measured 1.5e-13
    plant = Floor(mu=0.3).attach(talos, {"left_sole_link": (0.2, 0.13), "right_sole_link": (0.2, 0.13)})
    dyn = _FrictionalPlant(plant)
    _, v1 = dyn.step(talos.q_rest, np.zeros(talos.nv), talos.D @ cmd.u, 1e-3)
    assert np.abs(v1).max() < 5e-7  # measured 1.1e-7 m/s (ADMM's tolerance)
    weight = pin.computeTotalMass(talos.model) * 9.81
    fz = dyn.forces().reshape(8, 3)[:, 2]
    assert fz.sum() == pytest.approx(weight, rel=1e-7)  # measured 1.7e-8
    predicted = cmd.constraint_forces[[2, 8]]  # each sole's normal force (contact axes)
    np.testing.assert_allclose([fz[:4].sum(), fz[4:].sum()], predicted, rtol=1e-7)  # measured 1.8e-8


def test_removing_a_contact_ramps_its_force_to_zero_without_a_jump(talos):
    """The CoM moves over the left sole, then the right contact is removed over 0.2 s: the torques
    change per tick by no more than the ramp's force step implies (a 2 m lever on it), during the
    ramp and when the contact goes."""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    c0 = talos.com().copy()
    left_xy = talos.frame_placement(talos.frame_id("left_sole_link")).translation[:2]
    shift = gaussqp.MinimumJerk(c0[:2], left_xy, duration=1.0)
    ctrl = gaussqp.Controller(talos, [CoMTask(shift, axes="xy"), PostureTask(weight=1e-3)],
                              metric="torque-limited", joint_law=gaussqp.GravityCompensation(), contacts=feet(),
                              constraints=[TorqueBounds()], on_infeasible="relax")
    plant = Floor(mu=0.3).attach(talos, {"left_sole_link": (0.2, 0.13), "right_sole_link": (0.2, 0.13)})
    events = [(1.1, lambda c, t: c.remove_contact("right", t, 0.2))]
    res = gaussqp.simulate(ctrl, 1.6, plant=plant, events=events)
    assert [c.name for c in ctrl.contacts.contacts] == ["left"]
    right = res.constraint_forces.reshape(len(res.t), 8, 3)[:, 4:, 2].sum(axis=1)
    force_step = right[np.searchsorted(res.t, 1.1)] / 200  # N per 1 ms tick over the 0.2 s ramp
    du = np.abs(np.diff(res.u, axis=0)).max(axis=1)
    window = res.t[1:] > 1.1
    assert du[window].max() < 2.0 * force_step, (du[window].max(), force_step)
    report = contact_report(res, plant)
    assert not report["fell"]
    # measured: torque steps 1.27 × the ramp's force step, slip 1.5e-4 m, CoM RMS 4.3e-5 m
    assert report["soles"]["left_sole_link"]["max_slip_m"] < 5e-4
    assert res.rms_errors["com"] < 1.5e-4


def test_a_contact_made_later_ramps_its_force_in_and_out(talos):
    """Talos held by its left sole, the right one made at t = 1 s over 0.2 s, then removed at
    t = 2 s over 0.2 s, its normal force capped at f_max = 200 N (less than its share, 443 N, so
    the cap binds): the right normal force is exactly a(t) · f_max with the ramp
    a = (t − 1)/0.2 going up, 1 − (t − 2)/0.2 going down (measured to 1e-9 N), zero — the whole
    wrench — at a = 0, and the problem's bound rows say the same; after the removal ramp the
    contact is gone."""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    left = SoleContact("left_sole_link", name="left")
    ctrl = gaussqp.Controller(talos, [CoMTask(talos.com().copy(), kp=100, kd=20), PostureTask(kp=10, weight=1e-3)],
                              metric="torque-limited", joint_law=gaussqp.GravityCompensation(), contacts=[left],
                              constraints=[TorqueBounds()])
    q, v = talos.q_rest, np.zeros(talos.nv)
    right = SoleContact("right_sole_link", name="right", f_min=5.0, f_max=200.0)
    ctrl.add_contact(right, 1.0, 0.2)
    label = "normal force of contact 'right' [N]"

    def check(t, a):
        cmd = ctrl.compute(q, v, t)
        lam = cmd.constraint_forces[6:]
        assert cmd.residuals["com"] < 1e-9
        assert lam[2] == pytest.approx(a * 200.0, abs=1e-7), (t, a, lam)
        if a == 0.0:
            assert np.abs(lam).max() < 1e-9
        rows = [r for r in ctrl.problem(q, v, t).rows for lab in r.labels if lab == label]
        assert len(rows) == 1
        i = rows[0].labels.index(label)
        assert rows[0].lo[i] == pytest.approx(a * 5.0, abs=1e-12) and rows[0].hi[i] == pytest.approx(a * 200.0, abs=1e-12)

    for t in (1.0, 1.05, 1.1, 1.15, 1.2, 1.5):
        check(t, min((t - 1.0) / 0.2, 1.0))
    ctrl.remove_contact("right", 2.0, 0.2)
    for t in (2.0, 2.05, 2.1, 2.15):
        check(t, 1.0 - (t - 2.0) / 0.2)
    cmd = ctrl.compute(q, v, 2.2)
    assert [c.name for c in ctrl.contacts.contacts] == ["left"] and cmd.constraint_forces.size == 6


def test_cone_rows_are_labelled_by_their_face():
    """Each of a sole's 17 force rows carries the name of the condition it states: a wrench that
    breaks only friction, only the centre of pressure or only the yaw torque (built here from the
    definitions, with the sole 0.2 × 0.13 m, μ = 0.3, f_z = 100 N) violates only rows of that label;
    and the first row is the normal force. A point contact's four rows are its friction pyramid."""
    sole = SoleContact("left_sole_link", size=(0.2, 0.13), mu=0.3, name="left")
    rows = sole.force_rows(0, 6)
    assert rows.labels[0] == "normal force of contact 'left' [N]" and rows.G_f[0].tolist() == [0, 0, 1, 0, 0, 0]
    assert rows.lo[0] == 5.0 and rows.hi[0] == 1000.0
    faces = {"friction of contact 'left' (μ = 0.3)": [[35.0, 0, 100, 0, 0, 0], [0, -35.0, 100, 0, 0, 0]],
             "centre of pressure of contact 'left' (sole 0.2 × 0.13 m)": [[0, 0, 100, 7.0, 0, 0], [0, 0, 100, 0, -11.0, 0]],
             "yaw torque of contact 'left'": [[0, 0, 100, 0, 0, 5.0], [0, 0, 100, 0, 0, -5.0]]}
    # (yaw: the largest |τ_z| with no force or tilt is μ (X + Y) f_z = 4.95 N·m)
    assert sorted(set(rows.labels[1:])) == sorted(faces)
    for label, wrenches in faces.items():
        for w in wrenches:
            broken = {rows.labels[i] for i in range(1, 17) if rows.G_f[i] @ w > 1e-9}
            assert broken == {label}, (w, broken)
    point = PointContact("panda_hand", mu=0.5, name="hand").force_rows(0, 3)
    assert point.labels[1:] == ["friction pyramid of contact 'hand' (μ = 0.5) [N]"] * 4
    for w in ([3.0, 0, 5.0], [-3.0, 0, 5.0], [0, 3.0, 5.0], [0, -3.0, 5.0]):
        assert sum(point.G_f[i] @ w > 1e-9 for i in range(1, 5)) == 1


def test_bad_contacts_are_errors(talos):
    with pytest.raises(gaussqp.UnknownFrameError, match="left_sole_lnk"):
        gaussqp.Controller(talos, [CoMTask(np.zeros(3))], metric="I", contacts=[SoleContact("left_sole_lnk")])
    with pytest.raises(gaussqp.DefinitionError, match="f_min"):
        SoleContact("left_sole_link", f_min=10.0, f_max=5.0)
    with pytest.raises(gaussqp.DefinitionError, match="length and width"):
        SoleContact("left_sole_link", size=(0.2, -0.1))
    ctrl = gaussqp.Controller(talos, [CoMTask(np.zeros(3))], metric="I", contacts=feet())
    with pytest.raises(gaussqp.DefinitionError, match="no contact 'middle'"):
        ctrl.remove_contact("middle", 0.0)
    with pytest.raises(gaussqp.DefinitionError, match="already in the contact set"):
        ctrl.add_contact(SoleContact("left_sole_link", name="left"), 0.0)


def test_no_contact_under_gravity_cannot_hold_the_com(talos):
    """No contact: the CoM can only fall; a hard CoM task is then unreachable (least squares,
    or an error with exact=True), never NaN."""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    ctrl = gaussqp.Controller(talos, [CoMTask(talos.com().copy())], metric="I", joint_law=gaussqp.GravityCompensation(),
                              exact=True)
    with pytest.raises(gaussqp.InfeasibleTaskError, match="com"):
        ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)


def test_a_com_target_outside_the_support_polygon_is_explained(talos):
    talos.update(talos.q_rest, np.zeros(talos.nv))
    far = talos.com().copy() + [0.0, 0.5, 0.0]
    ctrl = gaussqp.Controller(talos, [CoMTask(far)], metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet(), constraints=[TorqueBounds()])
    with pytest.raises(gaussqp.InfeasibleProblemError, match="contact 'left'|contact 'right'") as info:
        ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    blamed = {v[0] for v in info.value.violations if v[4] == ["'com'"]}
    # 0.5 m sideways: the centre of pressure leaves both soles, and the task alone is to blame
    assert {"centre of pressure of contact 'left' (sole 0.2 × 0.13 m)",
            "centre of pressure of contact 'right' (sole 0.2 × 0.13 m)"} <= blamed


def test_point_contact_hand_on_a_table(panda):
    """A 3-D point contact with a friction pyramid in the same framework (the arm's hand)."""
    panda.update(panda.q_rest, np.zeros(7))
    hand = gaussqp.FramePositionTask("panda_hand", panda.frame_placement(panda.frame_id("panda_hand")).translation.copy(),
                                     axes="xyz", weight=1.0)
    contact = PointContact("panda_hand", mu=0.5, f_min=2.0)
    from gaussqp.tasks import ContactWrenchTask

    press = ContactWrenchTask(contact, reference=[0.0, 0.0, 10.0], weight=None)
    ctrl = gaussqp.Controller(panda, [hand, press], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              contacts=[contact], constraints=[TorqueBounds()])
    cmd = ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    np.testing.assert_allclose(cmd.constraint_forces, [0.0, 0.0, 10.0], atol=1e-6)


# -- scenarios end to end ------------------------------------------------------------------------
#: Each scenario's RMS errors over the run, as measured (m for the CoM and the hand, rad for the
#: posture), and the smallest normal force of a loaded sole [N]. A run must stay within 5 % of
#: them (3 % for the prioritised sway's posture): a posture gain of the wrong sign moves that
#: posture RMS by +6.5 % (sway with priorities) and +7.9 % (push), a CoM gain of the wrong sign
#: makes the robot fall.
SCENARIOS = {
    "talos_com_sway": (2.0, {"com": 1.035e-3, "posture": 0.5888}, 410.6),
    "talos_com_sway_priorities": (0.5, {"com": 2.067e-3, "posture": 0.04842}, 5.3),
    "talos_push": (1.0, {"com": 2.6094e-3, "posture": 0.30936}, 434.9),
    "talos_reach_priorities": (0.5, {"hand": 1.775e-3, "posture": 0.56064}, 367.1),
    "talos_reach_weighted": (0.5, {"com": 1.2645e-2, "hand": 6.234e-3, "posture": 0.3035}, 359.5),
}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_whole_body_scenarios_track_as_measured_and_stand(name):
    from gaussqp.apps.scenario import load_scenario

    duration, expected, min_force = SCENARIOS[name]
    scenario = load_scenario(name)
    result = scenario.run(duration=duration)
    report = contact_report(result, scenario.plant)
    assert not report["fell"]
    rms = result.rms_errors
    for task, value in expected.items():
        band = 0.03 if (name, task) == ("talos_com_sway_priorities", "posture") else 0.05
        assert abs(rms[task] / value - 1.0) < band, f"{task}: RMS {rms[task]:.5g}, measured {value:.5g}"
    if name == "talos_reach_priorities":  # balance above the hand: met (measured 6.5e-6 m; level 0 also holds
        assert rms["com"] < 1e-5           # the torso and pelvis upright, the CoM weighted 100 there)
    soles = report["soles"].values()
    assert min(s["min_normal_force_n"] for s in soles) >= min(0.95 * min_force, 5.0 - 1e-6)
    assert max(s["max_slip_m"] for s in soles) < 3e-4  # measured ≤ 8.7e-5 m


def test_shift_and_step(tmp_path):
    """CoM over the left sole, right foot lifted 5 cm and put down: no slip of the stance foot,
    no loaded foot below f_min, the foot really in the air."""
    from gaussqp.apps.scenario import load_scenario

    scenario = load_scenario("talos_shift_and_step")
    result = scenario.run()
    report = contact_report(result, scenario.plant)
    stance, swing = report["soles"]["left_sole_link"], report["soles"]["right_sole_link"]
    assert not report["fell"]
    # measured: stance slip 8e-6 m, 365 N at least; the foot 1.9 s of 6 in the air, up to
    # 0.049999 m; CoM RMS 1.16e-5 m, the foot's 1.27e-4 m
    assert stance["max_slip_m"] < 3e-5 and stance["min_normal_force_n"] >= 300.0
    assert 0.30 < 1.0 - swing["loaded_share"] < 0.335  # in the air for about 1.9 s of 6
    foot = result.task_position["right foot"][:, 2]
    assert foot.max() == pytest.approx(0.05, abs=1e-4)
    assert result.rms_errors["com"] < 4e-5
    assert result.rms_errors["right foot"] < 4e-4
    # strict priorities without chatter: the largest one-tick torque change outside the contact
    # events (each a 0.2 s ramp) — measured 0.39 N·m with the certified cascade; a non-lexicographic
    # level (DAQP's hierarchy accepted on any positive exit flag) made 388 jumps above 2 N·m, up to 29
    jump = np.abs(np.diff(result.u, axis=0)).max(axis=1)
    t = result.t[1:]
    events = ((t >= 1.6) & (t <= 1.81)) | ((t >= 3.7) & (t <= 3.91))
    assert jump[~events].max() < 0.6, f"{jump[~events].max():.3g} N·m at t = {t[~events][jump[~events].argmax()]:.3f} s"
    assert jump[events].max() < 1.0  # the ramps themselves

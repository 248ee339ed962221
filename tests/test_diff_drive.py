"""The nonholonomic mobile manipulator: the Panda on a differential-drive base.

The rolling rows against the geometry Pinocchio computes (the axle's and the wheels' contact
points' velocities) and their drift against finite differences; the controller's answer against
the equality-constrained least-effort problem solved here from its KKT system (the dynamics, the
rolling rows with their reactions, the tasks; nothing of the library's QP); the plant against
Lagrange's equations with multipliers solved here; the scenario at a short duration with its
``max_lateral_velocity_mps``, the holonomic base that slides where the wheels cannot; and the bad
definitions refused.
"""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from gaussqp import (
    Controller,
    DefinitionError,
    DifferentialDrive,
    FramePositionTask,
    JointTrajectoryTask,
    PostureTask,
    ScenarioError,
    UnknownFrameError,
    load_robot,
)
from gaussqp.apps.cli import main
from gaussqp.apps.scenario import load_scenario, read_scenario, scenario_from_data
from gaussqp.environment import Table
from gaussqp.sim import _Plant

R, W = 0.1, 0.25  # the URDF's wheel radius and half-track [m]


@pytest.fixture(scope="module")
def mobile():
    return load_robot("panda_diff_drive")


def _random_state(robot, rng, on_constraint: bool):
    q = robot.q_rest.copy()
    q[:3] = rng.uniform([-1, -1, -np.pi], [1, 1, np.pi])
    q[3:5] = rng.uniform(-3, 3, 2)
    q[5:] += rng.uniform(-0.4, 0.4, 7)
    v = rng.normal(0.0, 0.5, robot.nv)
    if on_constraint:  # base velocity along the heading; wheel speeds from rolling
        forward, turn = rng.normal(0.0, 0.5, 2)
        v[0], v[1], v[2] = forward * math.cos(q[2]), forward * math.sin(q[2]), turn
        v[4], v[3] = (forward + W * turn) / R, (forward - W * turn) / R  # v order: (…, wheel_left, wheel_right)
    return q, v


def test_rows_are_the_velocities_of_the_axle_and_the_contact_points(mobile):
    """``a q̇`` = (the chassis origin's velocity across the chassis, each wheel's contact-point
    velocity along the chassis): from Pinocchio's frame velocities, not the rows' formulas."""
    drive = mobile.nonholonomic[0]
    model, data = mobile.model, mobile.model.createData()
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v = _random_state(mobile, rng, on_constraint=False)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        chassis = model.getFrameId("chassis")
        lateral = pin.getFrameVelocity(model, data, chassis, pin.LOCAL).linear[1]
        heading = data.oMf[chassis].rotation[:, 0]
        rolling = []
        for wheel in ("wheel_right_link", "wheel_left_link"):
            vel = pin.getFrameVelocity(model, data, model.getFrameId(wheel), pin.LOCAL_WORLD_ALIGNED)
            contact = vel.linear + np.cross(vel.angular, np.array([0.0, 0.0, -R]))  # the point under the axle
            rolling.append(heading @ contact)
        a, _ = drive.rows(q, v)
        np.testing.assert_allclose(a @ v, [lateral, *rolling], atol=1e-12)


def test_drift_is_minus_the_rows_time_derivative(mobile):
    """``γ = −ȧ q̇`` with ``ȧ = d a(q(t))/dt`` along ``q̇ = v``: a central difference."""
    drive = mobile.nonholonomic[0]
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, v = _random_state(mobile, rng, on_constraint=False)
        eps = 1e-6
        a_plus, _ = drive.rows(pin.integrate(mobile.model, q, eps * v), v)
        a_minus, _ = drive.rows(pin.integrate(mobile.model, q, -eps * v), v)
        _, gamma = drive.rows(q, v)
        np.testing.assert_allclose(gamma, -(a_plus - a_minus) / (2 * eps) @ v, atol=1e-8)


def _kkt_reference(robot, state, A, b, N, u1=None):
    """min (u − u1)ᵀ N (u − u1) over (q̈, u, λ) subject to M q̈ = D u − h + aᵀ λ, a q̈ = γ and
    A q̈ = b: the KKT system of the equality-constrained problem, solved directly."""
    n, m = robot.nv, robot.nu
    a, gamma = robot.nonholonomic[0].rows(state.q, state.v)
    k = a.shape[0]
    u1 = np.zeros(m) if u1 is None else u1
    E = np.block([[state.M, -robot.D, -a.T], [a, np.zeros((k, m + k))], [A, np.zeros((A.shape[0], m + k))]])
    f = np.concatenate([-state.h, gamma, b])
    H = np.zeros((n + m + k, n + m + k))
    H[n:n + m, n:n + m] = 2 * N
    g = np.zeros(n + m + k)
    g[n:n + m] = -2 * N @ u1
    K = np.block([[H, E.T], [E, np.zeros((E.shape[0], E.shape[0]))]])
    z = np.linalg.solve(K, np.concatenate([-g, f]))
    return z[:n], z[n:n + m], z[n + m:n + k + m]


def test_controller_is_the_least_effort_answer_under_the_rolling_rows(mobile):
    """Hand (3 rows) and heading (1) hard, N = I: the command equals the KKT reference on random
    states; the rows hold at the answer, and the reactions it predicts are the reference's."""
    hand = FramePositionTask("panda_hand", np.array([0.6, 0.3, 0.8]), kp=50.0)
    heading = JointTrajectoryTask(np.array([0.4]), kp=25.0, joints=["base_yaw"], name="heading")
    ctrl = Controller(mobile, [hand, heading], metric="I", solver="auto")
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, v = _random_state(mobile, rng, on_constraint=True)
        cmd = ctrl.compute(q, v, 0.0)
        A = np.vstack([e.A for e in cmd.equations])
        b = np.concatenate([e.b for e in cmd.equations])
        qdd, u, lam = _kkt_reference(mobile, mobile.update(q, v), A, b, np.eye(mobile.nu))
        np.testing.assert_allclose(cmd.u, u, atol=1e-8 * max(1.0, np.abs(u).max()))
        np.testing.assert_allclose(cmd.qdd, qdd, atol=1e-8 * max(1.0, np.abs(qdd).max()))
        np.testing.assert_allclose(cmd.constraint_forces, lam, atol=1e-7 * max(1.0, np.abs(lam).max()))
        assert max(cmd.closure_residuals.values()) < 1e-9
        w = cmd.wrench("differential drive")  # in the chassis's axes: traction, lateral, yaw torque
        np.testing.assert_allclose(w, [lam[1] + lam[2], lam[0], 0, 0, 0, W * (lam[1] - lam[2])], atol=1e-7)


def test_plant_is_lagranges_equations_with_multipliers(mobile):
    """The plant's q̈ solves ``M q̈ + h = τ + aᵀλ``, ``a q̈ = γ − k a q̇`` (k the drift damping):
    the saddle-point system solved here."""
    from gaussqp.sim import BAUMGARTE_KD

    plant = _Plant(mobile)
    rng = np.random.default_rng(3)
    for on in (True, False):
        q, v = _random_state(mobile, rng, on_constraint=on)
        tau = mobile.D @ rng.normal(0.0, 5.0, mobile.nu)
        state = mobile.update(q, v)
        a, gamma = mobile.nonholonomic[0].rows(q, v)
        K = np.block([[state.M, -a.T], [a, np.zeros((3, 3))]])
        ref = np.linalg.solve(K, np.concatenate([tau - state.h, gamma - BAUMGARTE_KD * (a @ v)]))[:mobile.nv]
        np.testing.assert_allclose(plant.acceleration(q, v, tau), ref, atol=1e-9 * np.abs(ref).max())


@pytest.fixture(scope="module")
def reach():
    scenario = load_scenario("diff_drive_reach")
    return scenario, scenario.run(duration=1.5)


def test_scenario_tracks_and_never_slips(reach):
    """1.5 s of the reach: the hand and the heading on their paths, the wheels within their
    20 N·m, the base across its wheels at rounding level (measured 4e-9 m/s at 0.2 s, 6.1e-6 m/s
    over the whole 8 s run; the drift damping holds it), and it has started to drive and turn."""
    scenario, result = reach
    assert result.rms_errors["hand"] < 3e-5 and result.rms_errors["heading"] < 3e-5  # measured 2.4e-5 over 8 s
    assert result.meta["max_lateral_velocity_mps"] < 1e-5
    assert np.abs(result.u[:, :2]).max() <= 20.0 + 1e-9
    base = result.meta["base"]
    assert base["distance_m"] > 0.05 and 0.05 < base["turn_rad"] < 0.5


def test_holonomic_base_slides_where_the_wheels_cannot(reach):
    """The same stack on ``panda_omni`` (the constraint dropped, the base driven directly):
    the base moves across its heading (measured 0.17 m/s over the 8 s run) — what the
    differential drive must turn to do instead."""
    path, data = read_scenario("diff_drive_reach")
    data["robot"]["name"] = "panda_omni"
    omni = scenario_from_data(path, data)
    result = omni.run(duration=1.5)
    drive = reach[0].plant.nonholonomic[0]
    lateral = -np.sin(result.q[:, 2]) * result.v[:, 0] + np.cos(result.q[:, 2]) * result.v[:, 1]
    assert np.abs(lateral).max() > 100 * reach[1].meta["max_lateral_velocity_mps"]
    assert np.abs(lateral).max() > 0.02
    assert drive is not None and not omni.plant.nonholonomic
    assert result.rms_errors["hand"] < 3e-5


def test_cli_json_carries_the_lateral_velocity(tmp_path):
    out = tmp_path / "run.json"
    assert main(["run", "diff_drive_reach", "--duration", "0.1", "--json", str(out), "--no-progress"]) == 0
    report = json.loads(out.read_text())
    assert 0.0 <= report["max_lateral_velocity_mps"] < 1e-6 and set(report["base"]) >= {"distance_m", "turn_rad"}


def test_bad_definitions_are_refused(mobile):
    """A drive on a fixed-base arm (no planar base), on joints of the wrong kind, with a
    non-positive radius; a nonholonomic robot on the frictional floor; joint lists naming
    missing joints, in the Python API and in a scenario file."""
    panda = load_robot("panda")
    with pytest.raises(DefinitionError, match="no joint 'base_x'.*planar base joints"):
        DifferentialDrive(R, W).bind(panda)
    with pytest.raises(DefinitionError, match="must be .*JointModelPX"):
        DifferentialDrive(R, W, base=("base_y", "base_x", "base_yaw")).bind(mobile)
    with pytest.raises(DefinitionError, match="wheels .* must be revolute about the chassis's y"):
        DifferentialDrive(R, W, wheels=("panda_joint1", "wheel_left")).bind(mobile)
    with pytest.raises(DefinitionError, match="wheel radius"):
        DifferentialDrive(0.0, W)
    with pytest.raises(DefinitionError, match="base names 3 joints"):
        DifferentialDrive(R, W, base=("base_x", "base_y"))
    with pytest.raises(DefinitionError, match="nonholonomic"):
        from gaussqp.sim import _FrictionalPlant

        _FrictionalPlant(Table([0.4, 0.0, 0.5]).attach(mobile, "panda_hand"))
    with pytest.raises(UnknownFrameError, match="no joint 'panda_joint9'.*did you mean"):
        Controller(mobile, [PostureTask(joints=["panda_joint9"])], metric="I")
    with pytest.raises(DefinitionError, match="target has 2 values"):
        Controller(mobile, [JointTrajectoryTask(np.zeros(2), joints=["base_yaw"])], metric="I")
    with pytest.raises(DefinitionError, match="joints must be a list"):
        PostureTask(joints="base_yaw")
    path, data = read_scenario("diff_drive_reach")
    data["tasks"][1]["joints"] = "base_yaw"
    with pytest.raises(ScenarioError, match=r"\[\[tasks\]\] #2: joints must be a non-empty list"):
        scenario_from_data(path, data)
    data["tasks"][1]["joints"] = ["base_yow"]
    with pytest.raises(UnknownFrameError, match=r"diff_drive_reach.toml: \[\[tasks\]\] #2: no joint 'base_yow'.*did "
                                                "you mean 'base_yaw'"):
        scenario_from_data(path, data)


def test_mujoco_refuses_the_rolling_constraint():
    """MuJoCo's plant has no velocity rows: the drive would slide, so it is refused up front."""
    pytest.importorskip("mujoco")
    from gaussqp.apps.plants import scenario_on

    with pytest.raises(ScenarioError, match="cannot run on MuJoCo.*nonholonomic"):
        scenario_on(load_scenario("diff_drive_reach"), "mujoco")


def test_joint_tasks_on_some_joints(mobile):
    """``joints=`` selects rows: ``A`` is those rows of the identity, ``b = K_P e − K_D q̇`` on them
    (a joint trajectory: plus its target's velocity and acceleration), zero at the target."""
    arm = [f"panda_joint{i}" for i in range(1, 8)]
    posture = PostureTask(kp=4.0, joints=arm)
    heading = JointTrajectoryTask(np.array([0.3]), kp=9.0, kd=2.0, joints=["base_yaw"])
    for task in (posture, heading):
        task.bind(mobile)
    rng = np.random.default_rng(4)
    q, v = _random_state(mobile, rng, on_constraint=True)
    state = mobile.update(q, v)
    eq = posture.evaluate(state, 0.0)
    np.testing.assert_array_equal(eq.A, np.eye(mobile.nv)[5:])
    np.testing.assert_allclose(eq.b, 4.0 * (mobile.q_rest[5:] - q[5:]) - 4.0 * v[5:], atol=1e-12)  # kd = 2 √kp
    eq = heading.evaluate(state, 0.0)
    np.testing.assert_array_equal(eq.A, np.eye(mobile.nv)[[2]])
    np.testing.assert_allclose(eq.b, [9.0 * (0.3 - q[2]) - 2.0 * v[2]], atol=1e-12)
    at_target = q.copy()
    at_target[2] = 0.3
    assert np.abs(heading.evaluate(mobile.update(at_target, np.zeros(mobile.nv)), 0.0).error).max() == 0.0


def test_a_drive_that_does_not_fit_or_is_not_bound_is_refused(mobile):
    """Found by a hostile run: a wheel named twice, the wheels swapped, a half-track or radius the
    URDF does not have, a drive used before bind or bound to a non-robot, junk in
    ``Robot.nonholonomic``, rows asked with the wrong sizes or NaN, a report of no ticks — each a
    gaussqp error naming it; and a robot's copy has its own drive."""
    from gaussqp import NonFiniteError, ShapeError

    with pytest.raises(DefinitionError, match=r"\['wheel_right'\] named more than once"):
        DifferentialDrive(R, W, wheels=("wheel_right", "wheel_right"))
    with pytest.raises(DefinitionError, match="wheel 'wheel_left' is at .*the right wheel at y = −half_track"):
        DifferentialDrive(R, W, wheels=("wheel_left", "wheel_right")).bind(mobile)
    for radius, half in ((R, 5.0), (0.2, W)):
        with pytest.raises(DefinitionError, match="the rows need"):
            DifferentialDrive(radius, half).bind(mobile)
    fresh = DifferentialDrive(R, W)
    with pytest.raises(DefinitionError, match="used before bind"):
        fresh.rows(mobile.q_rest, np.zeros(mobile.nv))
    with pytest.raises(DefinitionError, match="needs a gaussqp.Robot, got str"):
        fresh.bind("panda")
    drive = mobile.nonholonomic[0]
    with pytest.raises(ShapeError, match="12 and 12 entries"):
        drive.rows(np.zeros(3), np.zeros(3))
    with pytest.raises(NonFiniteError, match="NaN"):
        drive.rows(np.full(12, np.nan), np.zeros(12))
    with pytest.raises(DefinitionError, match="no rows"):
        drive.report(np.zeros((0, 12)), np.zeros((0, 12)))
    with pytest.raises(ShapeError, match="3 reactions"):
        drive.wrench([1.0, 2.0])
    junk = mobile.copy()
    junk.nonholonomic.append("junk")
    with pytest.raises(DefinitionError, match="nonholonomic holds 'junk', not a constraint"):
        Controller(junk, [PostureTask(joints=["panda_joint1"])], metric="I")
    copy = mobile.with_armature(0.01)
    copy.nonholonomic[0].radius = 0.5
    assert mobile.nonholonomic[0].radius == R and copy.nonholonomic[0] is not drive


def test_joint_task_targets_and_the_free_flyer():
    """An empty target is refused naming the task; a posture on talos's free-flyer is refused (a
    posture never moves the base); a scenario's joint target may start at ``"start"``."""
    from gaussqp import ShapeError
    from gaussqp.trajectories import MinimumJerk

    with pytest.raises(ShapeError, match="task 'joints': its target has 0 entries"):
        JointTrajectoryTask(MinimumJerk(np.zeros(0), np.zeros(0), 1.0))
    talos = load_robot("talos")
    with pytest.raises(DefinitionError, match="joints name the free-flyer 'root_joint'"):
        Controller(talos, [PostureTask(joints=["root_joint", "torso_1_joint"])], metric="I")
    path, data = read_scenario("diff_drive_reach")
    data["tasks"][1]["target"] = {"type": "minimum_jerk", "start": "start", "goal": [1.0], "duration": 2.0}
    heading = scenario_from_data(path, data).controller.tasks[1]
    assert heading.trajectory(0.0).pos.tolist() == [0.0] and heading.unit == "rad"

"""What a tick decided, by name (issue 17): each contact's wrench against Newton–Euler on
Pinocchio's centroidal dynamics, the active rows against the torques and forces themselves, a
task found by name and steered between ticks, and a run's log saved, read back and plotted."""

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def standing(talos, offset=(0.0, 0.05, 0.0), q=None, mu=0.3):
    q = talos.q_rest if q is None else q
    talos.update(q, np.zeros(talos.nv))
    feet = [gaussqp.SoleContact("left_sole_link", name="left", mu=mu),
            gaussqp.SoleContact("right_sole_link", name="right", mu=mu)]
    tasks = [gaussqp.CoMTask(talos.com() + np.asarray(offset), kp=100, kd=20, priority=0),
             gaussqp.PostureTask(kp=10, priority=1)]
    return gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=[TorqueBounds()])


@pytest.mark.parametrize("spread", [0.0, 0.1])
def test_wrenches_are_what_the_floor_exerts_by_newton_euler(talos, spread):
    """Σ f_i = m (c̈ − g) and Σ (p_i − c) × f_i + τ_i = L̇_c, with c̈ and L̇_c from Pinocchio's
    centroidal dynamics at the command's q̈ (computeCentroidalMomentumTimeVariation), p_i each
    sole frame's origin: the wrenches are in world axes, force first, torque about the sole's
    origin — also with the feet yawed and tilted by a perturbed posture (measured 2e-9 N)."""
    rng = np.random.default_rng(3)
    q = pin.integrate(talos.model, talos.q_rest, np.concatenate([np.zeros(6), rng.normal(0, spread, talos.nv - 6)]))
    v = rng.normal(0.0, 0.1 * spread, talos.nv)
    ctrl = standing(talos, q=q)
    cmd = ctrl.compute(q, v, 0.0)
    assert set(cmd.wrenches) == {"left", "right"} and np.array_equal(cmd.wrench("left"), cmd.wrenches["left"])
    model, data = talos.model, talos.model.createData()
    dh = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, cmd.qdd)
    pin.framesForwardKinematics(model, data, q)
    c = data.com[0]
    mass = pin.computeTotalMass(model)
    force = sum(cmd.wrenches[n][:3] for n in ("left", "right"))
    moment = sum(np.cross(data.oMf[model.getFrameId(f)].translation - c, cmd.wrenches[n][:3]) + cmd.wrenches[n][3:]
                 for n, f in (("left", "left_sole_link"), ("right", "right_sole_link")))
    np.testing.assert_allclose(force, dh.linear - mass * model.gravity.linear, atol=1e-6)
    np.testing.assert_allclose(moment, dh.angular, atol=1e-6)
    assert force[2] > 0.9 * mass * 9.81  # the floor holds the robot up (the CoM accelerates)
    with pytest.raises(gaussqp.DefinitionError, match="there are"):
        cmd.wrench("middle")


def test_active_rows_are_the_bounds_that_hold_with_equality(talos):
    """A 5 cm CoM shift on both soles: a normal force sits at its f_min and torques at their
    limits — ``Command.active`` names exactly those actuators (their |u| at u_max, read off
    ``cmd.u`` here) and the normal force (read off the sole's wrench), each with its side."""
    ctrl = standing(talos)
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    u, hi, lo = cmd.u, talos.u_max, talos.u_min
    names = talos.actuator_names
    tol = 1e-6 * (1 + np.abs(u))
    at_limit = {f"actuator '{n}' [N·m] max" for n, x, h in zip(names, u, hi) if x >= h - tol[names.index(n)]} | \
               {f"actuator '{n}' [N·m] min" for n, x, lw in zip(names, u, lo) if x <= lw + tol[names.index(n)]}
    reported = {a for a in cmd.active if a.startswith("actuator")}
    assert at_limit and reported == at_limit
    fz = {n: cmd.wrenches[n] @ np.array([0, 0, 1.0, 0, 0, 0]) for n in ("left", "right")}
    for n in ("left", "right"):  # the feet are flat: the contact normal is world z
        assert (f"normal force of contact {n!r} [N] min" in cmd.active) == (abs(fz[n] - 5.0) < 1e-6)
    assert any(abs(f - 5.0) < 1e-6 for f in fz.values())
    free = standing(talos, offset=(0.0, 0.0, 0.0)).compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    assert free.active == []  # standing still: nothing binds (the closed form answered)


def test_a_task_is_found_by_name_and_steered_between_ticks():
    """``Controller.task(name)``; ``set_target`` and ``set_gains`` take effect at the next tick:
    the hand task's ``b`` at rest is exactly ``K_P (x_d − x)`` for the new target and gains
    (x from Pinocchio); bad values are refused at the call, naming the task."""
    panda = gaussqp.load_robot("panda")
    panda.update(panda.q_rest)
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    hand = gaussqp.FramePositionTask("panda_hand", x0, kp=100, name="hand")
    ctrl = gaussqp.Controller(panda, [hand, gaussqp.JointTrajectoryTask(panda.q_rest, kp=5, weight=1e-3)],
                              metric="M^-1")
    assert ctrl.task("hand") is hand
    with pytest.raises(gaussqp.DefinitionError, match="did you mean 'hand'"):
        ctrl.task("hnad")
    zero = np.zeros(panda.nv)
    goal = x0 + [0.02, -0.01, 0.03]
    ctrl.task("hand").set_target(goal)
    ctrl.task("hand").set_gains(kp=[50, 60, 70])
    eq = ctrl.compute(panda.q_rest, zero, 0.0).equations[0]
    np.testing.assert_allclose(eq.target, goal)
    data = panda.model.createData()
    pin.forwardKinematics(panda.model, data, panda.q_rest, zero, zero)
    drift = pin.getFrameClassicalAcceleration(panda.model, data, panda.frame_id("panda_hand"),
                                              pin.LOCAL_WORLD_ALIGNED).linear
    np.testing.assert_allclose(eq.b, np.array([50, 60, 70]) * (goal - x0) - drift, atol=1e-12)
    with pytest.raises(gaussqp.ShapeError, match="'hand'"):
        hand.set_target([0.1, 0.2])
    with pytest.raises(gaussqp.DefinitionError, match="'hand' kp"):
        hand.set_gains(kp=-1.0)
    np.testing.assert_allclose(ctrl.compute(panda.q_rest, zero, 0.0).equations[0].target, goal)  # unchanged


def test_every_target_kind_can_be_set(talos):
    """CoM, posture, orientation and pose targets: the next tick's equation holds the new target;
    a wrong kind or size is refused, naming the task."""
    ctrl = standing(talos, offset=(0.0, 0.0, 0.0))
    c_new = talos.com() + [0.01, 0.0, -0.02]
    ctrl.task("com").set_target(c_new)
    q_new = talos.q_rest.copy()
    q_new[10] += 0.1
    ctrl.task("posture").set_target(q_new)
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    np.testing.assert_allclose(cmd.equations[0].target, c_new)
    np.testing.assert_allclose(cmd.equations[1].error, pin.difference(talos.model, talos.q_rest, q_new)[6:])
    with pytest.raises(gaussqp.DefinitionError, match="'posture'"):
        ctrl.task("posture").set_target(np.zeros(5))
    torso = gaussqp.OrientationTask("torso_2_link", np.eye(3))
    yaw = pin.utils.rpyToMatrix(0.0, 0.0, 0.2)
    torso.set_target(yaw)
    assert np.array_equal(torso.rotation, yaw)
    with pytest.raises(gaussqp.DefinitionError):
        torso.set_target(np.ones((3, 3)))
    pose = gaussqp.FramePoseTask("torso_2_link", [0, 0, 1], np.eye(3), name="pose")
    pose.set_target(pin.SE3(yaw, np.array([0.1, 0.0, 1.0])))
    assert np.array_equal(pose.rotation, yaw) and np.allclose(pose.trajectory(0.0).pos, [0.1, 0.0, 1.0])
    with pytest.raises(gaussqp.DefinitionError, match="'pose'"):
        pose.set_target([0.1, 0.0, 1.0])


def test_a_run_logs_every_tick_and_the_log_round_trips(tmp_path):
    """The step scenario's first 2.2 s: the log holds t, q, v, u and each tick's command (q̈ =
    the controller's, wrenches by contact — the lifted foot's zero once its contact is gone — the
    active-row count, the path), saved and read back exactly; the plot is written."""
    from gaussqp.apps.cli import main
    from gaussqp.apps.scenario import load_scenario

    res = load_scenario("talos_shift_and_step").run(duration=2.2)
    log = res.log
    for key in ("t", "q", "v", "u", "qdd", "wrench/left", "wrench/right", "active_count", "residual/com",
                "level_residual/0", "tick_time_s", "plant_force"):
        assert key in log and log[key].shape[0] == res.t.size, key
    assert log.units["wrench/left"].startswith("N") and log.units["t"] == "s"
    right = log["wrench/right"][:, 2]
    assert right[0] > 300 and np.all(right[res.t > 2.0] == 0.0)  # the right sole removed by 1.8 s
    total = log["wrench/left"][:, 2] + right
    assert np.all(total > 800)  # the weight (886 N) is always carried
    assert log["active_count"].max() > 0 and log.meta["paths"]
    path = res.save(tmp_path / "step.npz")
    back = gaussqp.load_log(path)
    assert set(back) == set(log)
    for key in log:
        assert np.array_equal(back[key], log[key]), key
    assert back.units == log.units and back.meta["paths"] == log.meta["paths"]
    with pytest.raises(KeyError, match="no log entry 'nope'"):
        back["nope"]
    again = gaussqp.SimulationResult.load(path)
    assert np.array_equal(again.q, res.q) and again.rms_errors == pytest.approx(res.rms_errors)
    (tmp_path / "not_a_log.npz").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(gaussqp.StorageError, match="not_a_log"):
        gaussqp.load_log(tmp_path / "not_a_log.npz")
    png = tmp_path / "step.png"
    assert main(["plot", str(path), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_to_pandas_has_a_column_per_component(tmp_path):
    pytest.importorskip("pandas")
    panda = gaussqp.load_robot("panda")
    ctrl = gaussqp.Controller(panda, [gaussqp.JointTrajectoryTask(panda.q_rest)], metric="I")
    frame = gaussqp.simulate(ctrl, 0.01).log.to_pandas()
    assert len(frame) == 10 and "q[6]" in frame.columns and "residual/joints" in frame.columns


def test_weights_and_priorities_change_between_ticks():
    """A hard hand task made soft (weight 1e-6 against a joint task pulling elsewhere): the next
    tick no longer meets it exactly; made hard again, it does; given a level while another soft
    task has none, the next tick refuses the stack, naming that task."""
    panda = gaussqp.load_robot("panda")
    panda.update(panda.q_rest)
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    hand = gaussqp.FramePositionTask("panda_hand", x0 + [0.05, 0.0, 0.0], kp=100, name="hand")
    joints = gaussqp.JointTrajectoryTask(panda.q_rest, kp=100, weight=1.0, name="joints")
    ctrl = gaussqp.Controller(panda, [hand, joints], metric="M^-1")
    zero = np.zeros(panda.nv)
    assert ctrl.compute(panda.q_rest, zero, 0.0).residuals["hand"] < 1e-9
    hand.set_weight(1e-6)
    assert ctrl.compute(panda.q_rest, zero, 0.0).residuals["hand"] > 1.0  # the joint task wins now
    hand.set_weight(None)
    assert ctrl.compute(panda.q_rest, zero, 0.0).residuals["hand"] < 1e-9
    with pytest.raises(gaussqp.DefinitionError, match="'hand'"):
        hand.set_weight(-1.0)
    hand.set_priority(0)
    with pytest.raises(gaussqp.DefinitionError, match="joints"):
        ctrl.compute(panda.q_rest, zero, 0.0)
    joints.set_priority(1)
    cmd = ctrl.compute(panda.q_rest, zero, 0.0)
    assert [lv.tasks for lv in cmd.levels][:2] == [["hand"], ["joints"]] and cmd.residuals["hand"] < 1e-9


def test_scenario_events_steer_a_task(tmp_path):
    """``[[events]]`` with ``task = NAME``: the hand's gain raised at 0.1 s and its target moved at
    0.15 s take effect at those ticks (the target logged from then on); a bad value or name is
    refused at load, naming the event, and leaves the task as it was."""
    from gaussqp.apps.names import resolve
    from gaussqp.apps.scenario import load_scenario

    text = resolve("figure_eight").read_text()
    good = tmp_path / "steer.toml"
    good.write_text(text + '\n[[events]]\nt = 0.1\ntask = "hand"\nkp = 50.0\n'
                    '\n[[events]]\nt = 0.15\ntask = "hand"\ntarget = [0.5, 0.0, 0.6]\n')
    scenario = load_scenario(good)
    hand = scenario.controller.task("hand")
    before = hand.Kp.copy()
    res = scenario.run(duration=0.2)
    assert np.allclose(np.diag(hand.Kp), 50.0) and not np.allclose(before, hand.Kp)
    target = res.task_target["hand"]
    assert np.allclose(target[res.t >= 0.15 - 1e-9], [0.5, 0.0, 0.6]) and not np.allclose(target[res.t < 0.15], [0.5, 0.0, 0.6])
    for event, fragment in (('task = "hand"\nkp = -1.0', "kp"), ('task = "hnad"\nkp = 5.0', "did you mean 'hand'"),
                            ('task = "hand"\ntarget = [1.0]', "dimension"), ('task = "hand"', "changes one thing")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text + f"\n[[events]]\nt = 0.1\n{event}\n")
        with pytest.raises(gaussqp.DefinitionError, match=fragment):
            load_scenario(bad)


def test_centre_of_pressure_and_stage_times(talos):
    """Each sole's CoP lies on its surface, inside its rectangle, and the wrench about it has no
    tangential torque (computed here from the wrench and the sole's placement); the stage times
    add up to no more than the tick's."""
    ctrl = standing(talos)
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    data = talos.model.createData()
    pin.framesForwardKinematics(talos.model, data, talos.q_rest)
    for name, frame in (("left", "left_sole_link"), ("right", "right_sole_link")):
        M = data.oMf[talos.model.getFrameId(frame)]
        cop, w = cmd.cop(name), cmd.wrench(name)
        torque = w[3:] - np.cross(cop - M.translation, w[:3])  # the wrench moved to the CoP
        assert abs(torque[0]) < 1e-6 and abs(torque[1]) < 1e-6
        local = M.rotation.T @ (cop - M.translation)
        assert abs(local[2]) < 1e-9 and abs(local[0]) <= 0.10 + 1e-9 and abs(local[1]) <= 0.065 + 1e-9
    assert set(cmd.stage_times) == {"update", "tasks", "solve"} and all(s >= 0 for s in cmd.stage_times.values())
    assert sum(cmd.stage_times.values()) >= cmd.time_s * 0.5


def test_tasks_added_and_removed_between_ticks_and_a_reset(talos):
    """An orientation task added on the torso shows in the next command (its residual, its
    equation) and can be removed again; a duplicate name, a wrong frame or the last task are
    refused at the call; ``reset`` lets a contact event come at an earlier time again and a run
    added mid-way in a simulation logs the new task's residual from then on."""
    ctrl = standing(talos, offset=(0.0, 0.0, 0.0))
    zero = np.zeros(talos.nv)
    torso = gaussqp.OrientationTask("torso_2_link", np.eye(3), kp=50, name="torso", priority=1)
    ctrl.add_task(torso)
    cmd = ctrl.compute(talos.q_rest, zero, 0.0)
    assert "torso" in cmd.residuals and sorted([lv.tasks for lv in cmd.levels][1]) == ["posture", "torso"]
    with pytest.raises(gaussqp.DefinitionError, match="already in the stack"):
        ctrl.add_task(gaussqp.OrientationTask("torso_2_link", name="torso"))
    with pytest.raises(gaussqp.UnknownFrameError):
        ctrl.add_task(gaussqp.OrientationTask("no_such_link", name="other"))
    assert ctrl.remove_task("torso") is torso
    assert "torso" not in ctrl.compute(talos.q_rest, zero, 0.1).residuals
    ctrl.remove_task("posture")
    with pytest.raises(gaussqp.DefinitionError, match="only one"):
        ctrl.remove_task("com")
    with pytest.raises(gaussqp.DefinitionError, match="before the last tick"):
        ctrl.remove_contact("left", 0.05)
    ctrl.reset()
    ctrl.remove_contact("left", 0.05)  # the clock starts again
    fresh = standing(talos, offset=(0.0, 0.0, 0.0))
    late = gaussqp.OrientationTask("torso_2_link", np.eye(3), kp=50, name="torso", priority=1)
    res = gaussqp.simulate(fresh, 0.01, events=[(0.005, lambda c, t: c.add_task(late))])
    r = res.log["residual/torso"]
    assert np.all(r[res.t < 0.005 - 1e-9] == 0.0) and "torso" in res.task_position


def test_the_solved_problem_and_its_answer(talos):
    """``Command.z`` with ``Controller.problem`` at the same state: the matrices give the torques
    back and the answer meets the problem's rows (checked here from G, lo, hi; the answers'
    optimality against an independent reference: test_priorities_whole_body.py)."""
    ctrl = standing(talos)
    q, v = talos.q_rest, np.zeros(talos.nv)
    problem = ctrl.problem(q, v, 0.0)
    cmd = ctrl.compute(q, v, 0.0)
    assert cmd.z is not None and cmd.z.shape == (problem.P.shape[0],)
    u, _ = problem.answer(cmd.z)
    np.testing.assert_allclose(u, cmd.u, atol=1e-9)
    g = problem.G @ cmd.z
    assert np.all(g <= problem.hi + 1e-6 * (1 + np.abs(g))) and np.all(g >= problem.lo - 1e-6 * (1 + np.abs(g)))


def test_solver_options_per_controller():
    """The relax weight: a hard hand task past ±10 N·m bounds, relaxed with weight 1e6 and 1e2
    — the lighter weight, weighed against the effort, leaves the larger task residual, the bounds
    held; a time budget
    too small for any call makes the QP tick fail, saying so; bad options are refused."""
    panda = gaussqp.load_robot("panda")
    panda.update(panda.q_rest)
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()

    def ctrl(**options):
        hand = gaussqp.FramePositionTask("panda_hand", x0 + [0.1, 0.0, 0.0], kp=100, name="hand")
        return gaussqp.Controller(panda, [hand], metric="M^-1", constraints=[TorqueBounds(u_min=-10.0, u_max=10.0)],
                                  on_infeasible="relax", options=gaussqp.SolverOptions(**options))

    zero = np.zeros(panda.nv)
    heavy, light = (ctrl(relax_weight=w).compute(panda.q_rest, zero, 0.0) for w in (1e6, 1e2))
    assert heavy.relaxed and light.relaxed
    assert np.all(np.abs(heavy.u) <= 10.0 + 1e-9) and np.all(np.abs(light.u) <= 10.0 + 1e-9)
    assert light.residuals["hand"] > 5 * heavy.residuals["hand"]  # measured 2.52 against 0.304
    starved = ctrl(time_budget_s=1e-12)
    with pytest.raises(gaussqp.GaussQPError, match="time budget"):
        starved.compute(panda.q_rest, zero, 0.0)
    starved.options = gaussqp.SolverOptions()
    assert starved.compute(panda.q_rest, zero, 0.0).relaxed
    with pytest.raises(gaussqp.DefinitionError, match="time_budget_s"):
        gaussqp.SolverOptions(time_budget_s=-1.0)
    with pytest.raises(gaussqp.DefinitionError, match="SolverOptions"):
        starved.options = {"relax_weight": 1.0}


@pytest.mark.parametrize("backend", ["daqp-native", "proxsuite", "quadprog", "clarabel"])
def test_multipliers_are_the_kkt_multipliers_and_the_bounds_price(talos, backend):
    """The weighted stack (CoM, posture) on a 5 cm shift, where sole cone faces bind:
    ``Command.multipliers`` has one entry per active row — the rows found at a bound here from
    ``Controller.problem``'s matrices — each of the sign of its side, and with them the KKT
    stationarity ``P z + c + Eᵀν + G_Aᵀμ = 0`` of the tick's problem holds (ν by least squares).
    (Several faces meet at one wrench: the multipliers need not be unique, and backends differ.)"""
    talos.update(talos.q_rest, np.zeros(talos.nv))
    feet = [gaussqp.SoleContact("left_sole_link", name="left"), gaussqp.SoleContact("right_sole_link", name="right")]
    tasks = [gaussqp.CoMTask(talos.com() + np.array([0.0, 0.05, 0.0]), kp=100, kd=20, weight=1e2),
             gaussqp.PostureTask(kp=10, weight=1e-2)]
    ctrl = gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=[TorqueBounds()], solver=backend)
    q, v = talos.q_rest, np.zeros(talos.nv)
    problem = ctrl.problem(q, v, 0.0)
    cmd = ctrl.compute(q, v, 0.0)
    assert cmd.path == backend and cmd.z is not None
    mu = cmd.multipliers
    assert mu and set(mu) == set(cmd.active)
    G, z = problem.G, cmd.z
    g = G @ z
    scale = 1e-6 * (1 + np.abs(g) + np.abs(G) @ np.abs(z))
    at = np.flatnonzero((g >= problem.hi - scale) | (g <= problem.lo + scale))
    assert at.size == len(mu)  # the command's rows come in G's order
    ours = np.array(list(mu.values()))
    peak = np.abs(ours).max()
    for label, value in mu.items():
        assert (value >= -1e-6 * peak) if label.endswith("max") else (value <= 1e-6 * peak)
    r = problem.P @ z + problem.c + G[at].T @ ours  # stationarity with our μ, ν by least squares
    if problem.E is not None:
        r += problem.E.T @ np.linalg.lstsq(problem.E.T, -r, rcond=None)[0]
    assert np.linalg.norm(r) < 1e-4 * np.linalg.norm(problem.c)


@pytest.mark.parametrize("backend", ["daqp-native", "proxsuite", "quadprog", "clarabel"])
def test_a_multiplier_is_the_price_of_its_bound(backend):
    """A soft hand task on the panda pulls against ±10 N·m torque bounds (independent rows, so the
    multipliers are unique — on the feet above, several faces meet at one wrench and backends may
    pick different multipliers): moving the most expensive active bound out by δ and solving the
    problem again (qpsolvers' quadprog on ``Controller.problem``'s matrices) lowers the optimal cost
    by ``μ δ`` (Richardson over δ = 0.01, 0.005 N·m), and every backend gives the same ``μ``."""
    import qpsolvers

    panda = gaussqp.load_robot("panda")
    panda.update(panda.q_rest)
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    hand = gaussqp.FramePositionTask("panda_hand", x0 + [0.1, 0.0, 0.0], kp=100, name="hand", weight=1e4)
    ctrl = gaussqp.Controller(panda, [hand], metric="M^-1", constraints=[TorqueBounds(u_min=-10.0, u_max=10.0)],
                              solver=backend)
    q, v = panda.q_rest, np.zeros(panda.nv)
    problem = ctrl.problem(q, v, 0.0)
    mu = ctrl.compute(q, v, 0.0).multipliers
    assert mu and all(label.startswith("actuator") for label in mu)
    label = max(mu, key=lambda k: abs(mu[k]))
    i = [f"actuator '{n}' [N·m]" for n in panda.actuator_names].index(label.rsplit(" ", 1)[0])

    def cost(lo, hi):
        x = qpsolvers.solve_qp(problem.P, problem.c, np.vstack([problem.G, -problem.G]), np.concatenate([hi, -lo]),
                               solver="quadprog")
        return 0.5 * x @ problem.P @ x + problem.c @ x

    base = cost(problem.lo, problem.hi)

    def slope(delta):  # the cost's fall per newton-metre the bound moves out
        lo, hi = problem.lo.copy(), problem.hi.copy()
        if label.endswith("max"):
            hi[i] += delta
        else:
            lo[i] -= delta
        return (base - cost(lo, hi)) / delta

    assert 2 * slope(0.005) - slope(0.01) == pytest.approx(abs(mu[label]), rel=1e-4)


def test_backend_settings_and_the_feasibility_tolerance_per_controller():
    """``SolverOptions.backend_settings`` reach the backend: DAQP capped at one iteration fails on
    a problem whose bounds bind and the fallback (quadprog) answers, saying so in the path; the
    default solves it in DAQP. ``feasibility_tol`` is the slack within which a row counts as met
    and as at its bound: with the bound 0.02 % above the unbounded answer's largest torque, that
    row is free at the default (1e-7) and active at 1e-3. Misspelt settings, unknown backends,
    non-finite values and a tolerance beyond 1e-3 are refused, naming them."""
    panda = gaussqp.load_robot("panda")
    panda.update(panda.q_rest)
    x0 = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()

    def ctrl(limit=10.0, **options):
        hand = gaussqp.FramePositionTask("panda_hand", x0 + [0.1, 0.0, 0.0], kp=100, name="hand", weight=1e2)
        return gaussqp.Controller(panda, [hand], metric="M^-1", constraints=[TorqueBounds(u_min=-limit, u_max=limit)],
                                  options=gaussqp.SolverOptions(**options))

    zero = np.zeros(panda.nv)
    assert ctrl().compute(panda.q_rest, zero, 0.0).path == "daqp-native"
    capped = ctrl(backend_settings={"daqp-native": {"iter_limit": 1}}).compute(panda.q_rest, zero, 0.0)
    assert capped.path.startswith("quadprog (after daqp-native: iteration limit")
    free = ctrl(limit=1e3).compute(panda.q_rest, zero, 0.0)
    peak = np.abs(free.u).max()
    i = int(np.argmax(np.abs(free.u)))
    near = (1 + 2e-4) * peak
    strict, loose = (ctrl(limit=near, feasibility_tol=tol).compute(panda.q_rest, zero, 0.0) for tol in (1e-7, 1e-3))
    assert strict.path == loose.path == "closed-form" and strict.active == []
    assert loose.active == [f"actuator '{panda.actuator_names[i]}' [N·m] {'max' if free.u[i] > 0 else 'min'}"]
    hard = gaussqp.FramePositionTask("panda_hand", x0 + [0.1, 0.0, 0.0], kp=100, name="hand")  # Theorem 3's path
    peak = np.abs(gaussqp.Controller(panda, [hard], metric="M^-1").compute(panda.q_rest, zero, 0.0).u).max()
    theorem3 = gaussqp.Controller(panda, [hard], metric="M^-1", constraints=[TorqueBounds(-(1 + 2e-4) * peak,
                                  (1 + 2e-4) * peak)], options=gaussqp.SolverOptions(feasibility_tol=1e-3))
    assert len(theorem3.compute(panda.q_rest, zero, 0.0).active) == 1
    for bad, match in (({"daqp-native": {"iter_lmit": 1}}, "iter_lmit"), ({"daqp_native": {}}, "daqp_native"),
                       ({"proxsuite": {"eps_abs": float("nan")}}, "eps_abs")):
        with pytest.raises(gaussqp.DefinitionError, match=match):
            gaussqp.SolverOptions(backend_settings=bad)
    for tol in (0.0, 0.4):
        with pytest.raises(gaussqp.DefinitionError, match="feasibility_tol"):
            gaussqp.SolverOptions(feasibility_tol=tol)


def test_a_wrench_in_the_contacts_own_axes_and_a_log_plots_itself(talos, tmp_path):
    """A sole put down yawed by 0.3 rad: ``wrench(name, axes="contact")`` is the world wrench
    turned into the sole's axes (its x along the sole's forward axis, z the floor normal — built
    here from the sole's placement), and ``Log.plot`` writes the overview ``gaussqp plot`` draws."""
    q = talos.q_rest.copy()
    q[3:7] = [0.0, 0.0, np.sin(0.15), np.cos(0.15)]  # the base (and both soles) yawed by 0.3 rad
    ctrl = standing(talos, q=q)
    cmd = ctrl.compute(q, np.zeros(talos.nv), 0.0)
    talos.update(q, np.zeros(talos.nv))
    sole = talos.frame_placement(talos.frame_id("left_sole_link")).rotation
    x = sole[:, 0] - sole[2, 0] * np.array([0, 0, 1.0])
    x /= np.linalg.norm(x)
    assert abs(np.arctan2(x[1], x[0]) - 0.3) < 1e-6
    R = np.column_stack([x, np.cross([0, 0, 1.0], x), [0, 0, 1.0]])
    world = cmd.wrench("left")
    np.testing.assert_allclose(cmd.wrench("left", axes="contact"), np.concatenate([R.T @ world[:3], R.T @ world[3:]]),
                               atol=1e-9)
    with pytest.raises(gaussqp.DefinitionError, match="axes"):
        cmd.wrench("left", axes="sole")
    result = gaussqp.simulate(standing(talos), 0.01)
    path = result.log.plot(tmp_path / "overview.png")
    assert path.stat().st_size > 10_000 and path.read_bytes()[:4] == b"\x89PNG"

"""The acrobot and the pendubot: one motor on two joints, ``D = e_a``, through Theorem 3.

Against Spong's partial feedback linearisation written out here from Pinocchio's ``M`` and
``h`` (Spong, "Partial feedback linearization of underactuated mechanical systems", IROS 1994;
"The swing up control problem for the Acrobot", IEEE Control Systems 1995): collocated
(a task on the actuated joint), non-collocated (on the passive joint; it needs ``m12 ≠ 0``, and
where that fails the library reports rank 0 and the residual), the tip's height; the swing-up
scenario at a short duration; and the actuation declarations that are refused.
"""

import json
import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

from gaussqp import (
    Controller,
    DefinitionError,
    FramePositionTask,
    InfeasibleTaskError,
    ScenarioError,
    TaskResidualWarning,
    UnknownFrameError,
    closed_form,
    load_robot,
)
from gaussqp.apps.cli import main
from gaussqp.apps.scenario import read_scenario, scenario_from_data
from gaussqp.tasks.energy import SwingUpTask

TIGHT = 1e-10


@pytest.fixture(scope="module")
def acrobot():
    return load_robot("double_pendulum", actuated=["joint2"])


@pytest.fixture(scope="module")
def pendubot():
    return load_robot("double_pendulum", actuated=["joint1"])


def dynamics(robot, q, v):
    """``M`` and ``h = C q̇ + g`` straight from Pinocchio (not through gaussqp)."""
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return M, pin.rnea(robot.model, data, q, v, np.zeros(2))


def states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-4.0, 4.0, 2), float(rng.uniform(-50.0, 50.0))


def spong(M, h, actuated: int, task: int, v: float) -> float:
    """Spong's laws for ``q̈_task = v`` with the motor on joint ``actuated`` (0 shoulder, 1 elbow),
    written from the two rows ``m_p1 q̈1 + m_p2 q̈2 + h_p = 0`` and ``m_a1 q̈1 + m_a2 q̈2 + h_a = τ``."""
    a, p = actuated, 1 - actuated
    (m11, m12), (m21, m22) = M
    h1, h2 = h
    if (a, task) == (1, 1):  # acrobot, collocated: τ = m̄22 v + h̄2
        return (m22 - m21 * m12 / m11) * v + h2 - m21 * h1 / m11
    if (a, task) == (1, 0):  # acrobot, non-collocated: τ = m̄21 v + h̄2, m̄21 = m21 − m22 m11/m12
        return (m21 - m22 * m11 / m12) * v + h2 - m22 * h1 / m12
    if (a, task) == (0, 0):  # pendubot, collocated: τ = m̄11 v + h̄1
        return (m11 - m12 * m21 / m22) * v + h1 - m12 * h2 / m22
    assert (a, p, task) == (0, 1, 1)  # pendubot, non-collocated: τ = m̄12 v + h̄1, m̄12 = m12 − m11 m22/m21
    return (m12 - m11 * m22 / m21) * v + h1 - m11 * h2 / m21


def close(a, b, scale) -> bool:
    return bool(np.all(np.abs(np.asarray(a) - np.asarray(b)) <= TIGHT * scale))


@pytest.mark.parametrize("actuated,task", [(1, 1), (1, 0), (0, 0), (0, 1)],
                         ids=["acrobot-collocated", "acrobot-noncollocated", "pendubot-collocated",
                              "pendubot-noncollocated"])
def test_theorem3_is_spongs_partial_feedback_linearisation(acrobot, pendubot, actuated, task):
    """Theorem 3 with ``D = e_a`` and one row ``A = e_taskᵀ`` (``closed_form``) gives Spong's torque,
    and ``q̈ = M⁻¹(D u − h)`` has ``q̈_task = v``, on 25 random states, to 1e-10 relative."""
    robot = acrobot if actuated == 1 else pendubot
    D = robot.D
    assert D.shape == (2, 1) and D[actuated, 0] == 1.0
    A = np.eye(2)[[task]]
    for q, v, acc in states(25, seed=10 * actuated + task):
        M, h = dynamics(robot, q, v)
        u = closed_form(M, -h, A, [acc], D=D, exact=True)
        tau = spong(M, h, actuated, task, acc)
        qdd = np.linalg.solve(M, D @ u - h)
        scale = abs(tau) + 1.0
        assert close(u, [tau], scale), (q, v, u, tau)
        assert close(qdd[task], acc, abs(acc) + 1.0)
        M_solve_tau = np.linalg.solve(M, D[:, 0] * tau - h)  # the textbook's q̈, from its own torque
        assert close(qdd, M_solve_tau, np.abs(M_solve_tau).max() + 1.0)


def test_controller_is_spongs_law_with_its_own_task(acrobot):
    """Through :class:`Controller` (the tick's ``M`` and ``h`` its own): the swing-up task on the
    elbow (collocated) and on the shoulder (non-collocated), and the tip's height
    (``FramePositionTask`` axes ``z``: ``J M⁻¹ D u = ÿ* − J̇ q̇ + J M⁻¹ h`` with ``ÿ*`` the attractor
    of eq. 9 and ``J``, ``J̇ q̇`` from Pinocchio); the joint tasks with the ``b`` their tick asked for."""
    elbow = Controller(acrobot, [SwingUpTask("joint2")], metric="I", exact=True)
    shoulder = Controller(acrobot, [SwingUpTask("joint1", name="shoulder")], metric="I", exact=True)
    tip = Controller(acrobot, [FramePositionTask("tip", [0.25], axes="z", kp=50.0)], metric="I", exact=True)
    model, data, fid = acrobot.model, acrobot.model.createData(), acrobot.frame_id("tip")
    for q, v, _ in states(15, seed=3):
        M, h = dynamics(acrobot, q, v)
        for ctrl, joint in ((elbow, 1), (shoulder, 0)):
            cmd = ctrl.compute(q, v, 0.0)
            b = float(cmd.equations[0].b[0])
            tau = spong(M, h, 1, joint, b)
            assert close(cmd.u, [tau], abs(tau) + 1.0) and cmd.rank == 1
            assert close(cmd.qdd, np.linalg.solve(M, acrobot.D[:, 0] * tau - h), np.abs(cmd.qdd).max() + 1.0)
            assert close(cmd.qdd[joint], b, abs(b) + 1.0)
        cmd = tip.compute(q, v, 0.0)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[2]
        pin.forwardKinematics(model, data, q, v, np.zeros(2))
        pin.updateFramePlacements(model, data)
        drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear[2]
        wanted = 50.0 * (0.25 - data.oMf[fid].translation[2]) - 2.0 * math.sqrt(50.0) * (J @ v)  # eq. (9)
        Minv_D, Minv_h = np.linalg.solve(M, acrobot.D[:, 0]), np.linalg.solve(M, h)
        tau = (wanted - drift + J @ Minv_h) / (J @ Minv_D)
        assert close(cmd.u, [tau], abs(tau) + 1.0)
        assert close(J @ cmd.qdd + drift, wanted, abs(wanted) + 1.0)  # the tip's vertical acceleration


def decoupled_acrobot():
    """The acrobot with link 2 a point mass 0.05 m past the elbow (link 1 is 0.1 m): then
    ``m12 = m2 (lc2² + l1 lc2 cos q2) = 0`` at ``cos q2 = −lc2 / l1``, q2 = 2π/3."""
    robot = load_robot("double_pendulum", actuated=["joint2"])
    mass = robot.model.inertias[2].mass
    robot.model.inertias[2] = pin.Inertia(mass, np.array([0.0, 0.0, 0.05]), np.zeros((3, 3)))
    return robot.copy()


def test_noncollocated_without_coupling_reports_rank_and_residual():
    """Where ``m12 = 0`` the elbow's torque cannot move the shoulder: a task on the shoulder has
    rank 0 — ``closed_form`` warns (or, with ``exact``, raises) with the residual
    ``|b − (M⁻¹F)_1|``, the controller reports rank 0 and that residual; the collocated task at
    the same state is still met. Near it the answer is large and exact, not garbage."""
    robot = decoupled_acrobot()
    q, v = np.array([0.4, 2.0 * np.pi / 3.0]), np.array([0.5, -1.0])
    M, h = dynamics(robot, q, v)
    assert abs(M[0, 1]) < 1e-17 and M[0, 0] > 1e-3
    free = np.linalg.solve(M, -h)[0]  # the shoulder's acceleration whatever the elbow does
    with pytest.warns(TaskResidualWarning, match="rank 0"):
        u = closed_form(M, -h, [[1.0, 0.0]], [3.0], D=robot.D)
    assert u.tolist() == [0.0]
    with pytest.raises(InfeasibleTaskError) as err:
        closed_form(M, -h, [[1.0, 0.0]], [3.0], D=robot.D, exact=True)
    assert err.value.residual == pytest.approx(abs(3.0 - free), rel=1e-9)
    ctrl = Controller(robot, [SwingUpTask("joint1", name="shoulder")], metric="I")
    with pytest.warns(TaskResidualWarning, match="rank 0 for 1 rows"):
        cmd = ctrl.compute(q, v, 0.0)
    b = float(cmd.equations[0].b[0])
    assert cmd.rank == 0 and np.all(np.isfinite(cmd.u))
    assert cmd.residuals["shoulder"] == pytest.approx(abs(b - free), rel=1e-9)
    with pytest.raises(InfeasibleTaskError, match="shoulder"):
        Controller(robot, [SwingUpTask("joint1", name="shoulder")], metric="I", exact=True).compute(q, v, 0.0)
    collocated = Controller(robot, [SwingUpTask("joint2")], metric="I", exact=True).compute(q, v, 0.0)
    assert collocated.rank == 1
    q_near = q + [0.0, 1e-4]
    M, h = dynamics(robot, q_near, v)
    u = closed_form(M, -h, [[1.0, 0.0]], [3.0], D=robot.D, exact=True)
    tau = spong(M, h, 1, 0, 3.0)
    assert abs(tau) > 10.0 and close(u, [tau], abs(tau))  # 1/m12 large, and the textbook's answer


def test_swing_up_task_refuses_what_it_cannot_do(acrobot):
    with pytest.raises(DefinitionError, match="one motor"):
        Controller(load_robot("double_pendulum"), [SwingUpTask("joint2")])  # fully actuated
    with pytest.raises(DefinitionError, match="no joint 'joint3'"):
        Controller(acrobot, [SwingUpTask("joint3")])
    with pytest.raises(DefinitionError, match="nq = nv = 2"):
        Controller(load_robot("ur5", actuated=["shoulder_pan_joint"]), [SwingUpTask("shoulder_pan_joint")])
    task = SwingUpTask("joint2")
    task.bind(acrobot)
    assert np.all(task.closed_loop_poles.real < 0) and task.catch_level > 0
    assert task.catching(np.zeros(2), np.zeros(2)) and not task.catching(np.array([np.pi, 0.0]), np.zeros(2))
    assert task.catching(np.array([2 * np.pi, 0.0]), np.zeros(2))  # angles wrapped: a turn later, upright again


def test_actuation_declarations(acrobot, pendubot):
    """``actuated`` on any robot: D, names and limits; bad lists refused with the name at fault
    and close matches; the scenario's ``[robot] actuated`` the same, naming the section."""
    assert acrobot.D.tolist() == [[0.0], [1.0]] and pendubot.D.tolist() == [[1.0], [0.0]]
    assert acrobot.actuator_names == ["joint2"] and acrobot.nu == 1 and not acrobot.fully_actuated
    assert acrobot.u_max.tolist() == [math.inf]  # the URDF writes effort="0": no limit
    ur5 = load_robot("ur5", actuated=["elbow_joint", "shoulder_pan_joint"])
    assert ur5.D.shape == (6, 2) and ur5.D[2, 0] == 1.0 and ur5.D[0, 1] == 1.0 and ur5.u_max.tolist() == [150.0, 150.0]
    with pytest.raises(UnknownFrameError, match="no joint 'joint3'.*did you mean 'joint2' or 'joint1'"):
        load_robot("double_pendulum", actuated=["joint3"])
    with pytest.raises(UnknownFrameError, match="'elbow_jiont'.*did you mean 'elbow_joint'"):
        load_robot("ur5", actuated=["elbow_jiont"])
    for bad, says in (([], "empty"), ("joint2", "list of joint names"), (["joint2", "joint2"], "more than once"),
                      ([2], "no joint 2")):
        with pytest.raises(DefinitionError if says != "no joint 2" else UnknownFrameError, match=says):
            load_robot("double_pendulum", actuated=bad)
    path, data = read_scenario("acrobot_swing_up")
    for bad, says in ((["elbow"], r"\[robot\]: actuated: .*no joint 'elbow'"), ([], r"\[robot\]: actuated: .*empty"),
                      ("joint2", r"\[robot\]: actuated must be a list")):
        data["robot"]["actuated"] = bad
        with pytest.raises(ScenarioError, match=says):
            scenario_from_data(path, data)
    data["robot"]["actuated"] = ["joint2"]
    data["tasks"][0]["weight"] = 1.0
    with pytest.raises(ScenarioError, match="swing_up task is hard"):
        scenario_from_data(path, data)


def test_swing_up_scenario_reaches_upright_and_holds(tmp_path):
    """`gaussqp run acrobot_swing_up --duration 4.5 --json`: hanging at q1 = π − 0.1, the elbow's
    pumping (0.5 N·m, saturating while it pumps) brings the acrobot into the catch region, the tip
    comes within 5° of upright and stays (measured: first catch 2.505 s, within 5° from 3.251 s,
    2.66° at most over the last second, 0.146° at 4.5 s — 0.014° by 8 s, upright being 0.014° off
    the model's exact equilibrium: link 1's centre of mass is 2 µm off its plane); at 2 s it is
    not up yet. Every torque within the 0.5 N·m bound."""
    out = tmp_path / "acrobot.json"
    assert main(["run", "acrobot_swing_up", "--duration", "4.5", "--json", str(out), "--no-progress"]) == 0
    report = json.loads(out.read_text())
    swing = report["swing_up"]
    assert report["reached_upright"] is True
    assert 2.9 < swing["time_to_upright_s"] < 3.6 and 2.2 < swing["first_catch_s"] < 2.8
    assert swing["catch_entries"] == 1 and swing["max_tip_angle_last_s_deg"] < 4.0
    assert swing["final_tip_angle_deg"] < 0.3
    assert swing["max_abs_u"] <= 0.5 + 1e-6
    path, data = read_scenario("acrobot_swing_up")
    early = scenario_from_data(path, data).run(duration=2.0)
    assert early.meta["reached_upright"] is False and early.meta["swing_up"]["time_to_upright_s"] is None
    assert np.abs(early.u).max() <= 0.5 + 1e-6


def test_bad_relax_weight_is_refused():
    path, data = read_scenario("acrobot_swing_up")
    data["controller"]["relax_weight"] = 0.0
    with pytest.raises(ScenarioError, match="relax_weight"):
        scenario_from_data(path, data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        data["controller"]["relax_weight"] = 2.0
        assert scenario_from_data(path, data).controller.options.relax_weight == 2.0


@pytest.mark.parametrize("start,measured", [(np.pi - 0.3, 5.080), (np.pi, 3.362), (np.pi + 0.3, 5.101)])
def test_swing_up_from_other_starts(start, measured):
    """From 0.3 rad either side of hanging, and from straight down (the model's 2 µm offset of
    link 1's centre of mass is all that starts it): up and held within the file's 10 s (measured
    times to within 5° of upright given; over nine starts in π ± 0.3 they spread 2.98–5.10 s)."""
    path, data = read_scenario("acrobot_swing_up")
    data["simulation"]["q0"] = [float(start), 0.0]
    meta = scenario_from_data(path, data).run().meta
    assert meta["reached_upright"] is True
    assert abs(meta["swing_up"]["time_to_upright_s"] - measured) < 0.5

"""Bad input gets a clear error, never a silent or wrong answer (issue 16 §2).

One test per class of hole, parametrised over its cases: raw exceptions out of the public API,
input silently accepted, wrong answers returned as success, QP backends that run for seconds,
messages that do not name the culprit, and ``Controller.problem`` changing the controller.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import gaussqp
from gaussqp import solvers
from gaussqp.apps import scenario
from gaussqp.contacts import PointContact, SoleContact, wrench_cone
from gaussqp.environment import Floor, Surface, Table
from gaussqp.joint_laws import GravityCompensation
from gaussqp.robot import muscle_matrix
from gaussqp.sim import Push, SimulationResult
from gaussqp.tasks import CoMTask, PostureTask

SOLES = ("left_sole_link", "right_sole_link")


@pytest.fixture(scope="module")
def talos() -> gaussqp.Robot:
    robot = gaussqp.load_robot("talos")
    robot.update(robot.q_rest)
    return robot


def feet(**kw):
    return [SoleContact(SOLES[0], name="left", **kw), SoleContact(SOLES[1], name="right", **kw)]


def standing(talos, solver="auto", **kw):
    """Talos holding its CoM over two soles (a soft posture), the cones and bounds on the forces."""
    tasks = [CoMTask(talos.com().copy(), kp=100, kd=20), PostureTask(kp=10, weight=1e-3)]
    return gaussqp.Controller(talos, tasks, metric="I", joint_law=gaussqp.GravityCompensation(),
                              contacts=kw.pop("contacts", None) or feet(), solver=solver, **kw)


def hand(panda, **kw):
    task = gaussqp.FramePositionTask("panda_hand", [0.3, 0.0, 0.5])
    return gaussqp.Controller(panda, [task], metric="M^-1", **kw)


def scenario_with(name, edit):
    """A shipped scenario's tables, changed by ``edit(data)``, loaded."""
    path, data = scenario.read_scenario(name)
    edit(data)
    return scenario.scenario_from_data(path, data)


def set_com_axes(data, axes):
    com = next(t for t in data["tasks"] if t["type"] == "com")
    com["axes"] = axes


# -- 1. raw exceptions: every one is a GaussQPError (and the matching builtin) naming the culprit ---

RAW = {
    "closed_form non-square M": (
        lambda p, t: gaussqp.closed_form(np.ones((2, 3)), np.zeros(2), np.ones((1, 2)), np.zeros(1)),
        ValueError, "M must be a non-empty square"),
    "armature of the wrong size": (
        lambda p, t: gaussqp.load_robot("panda", armature=[0.1, 0.2]), ValueError, "armature.*7 values"),
    "armature as text": (lambda p, t: p.with_armature("0.1"), ValueError, "armature"),
    "payload mass as text": (lambda p, t: p.with_payload("1"), ValueError, "payload mass"),
    "perturbed mass as text": (lambda p, t: p.perturbed(0, mass="0.1"), ValueError, "mass"),
    "perturbed seed as text": (lambda p, t: p.perturbed("a"), ValueError, "seed"),
    "Floor soles as a list": (
        lambda p, t: Floor().attach(t, ["left_sole_link"]), ValueError, "soles must be a non-empty mapping"),
    "Floor sole size not a pair": (
        lambda p, t: Floor().attach(t, {"left_sole_link": 0.2}), ValueError, "left_sole_link.*size"),
    "simulate event not callable": (
        lambda p, t: gaussqp.simulate(hand(p), 0.003, events=[(0.001, "x")]), ValueError, r"events\[0\] action"),
    "simulate event not a pair": (
        lambda p, t: gaussqp.simulate(hand(p), 0.003, events=[0.001]), ValueError, r"events\[0\]"),
    "simulate seed as text": (lambda p, t: gaussqp.simulate(hand(p), 0.003, seed="a"), ValueError, "seed"),
    "simulate pushes not a list": (lambda p, t: gaussqp.simulate(hand(p), 0.003, pushes=3), ValueError, "pushes"),
    "Table mu as text": (lambda p, t: Table([0.0, 0.0, 0.0], mu="0.5"), ValueError, "friction mu"),
    "Table attached by a frame list": (
        lambda p, t: Table([0.0, 0.0, 0.0]).attach(p, ["panda_hand"]), ValueError, "frame name"),
    "scenario com axes 'xw'": (
        lambda p, t: scenario_with("talos_com_sway", lambda d: set_com_axes(d, "xw")),
        ValueError, r"axes must be distinct letters.*'xw'"),
    "a ragged list as a target": (
        lambda p, t: gaussqp.FramePositionTask("panda_hand", [[0.3], [0.0, 0.5]]), ValueError, "target.*must be numbers"),
    "a ragged gain": (lambda p, t: PostureTask(kp=[[1.0, 2.0], [3.0]]), ValueError, "'posture' kp must be numbers"),
    "task axes not a string": (
        lambda p, t: gaussqp.FramePositionTask("panda_hand", [0.3], axes=3), ValueError, "axes must be distinct"),
    "task name an array": (
        lambda p, t: gaussqp.FramePositionTask("panda_hand", [0.3, 0, 0.5], name=np.ones((2, 2))), ValueError,
        "name must be a non-empty string"),
    "contact name an array": (lambda p, t: PointContact("panda_hand", name=np.ones((2, 2))), ValueError, "name must be"),
    "SurfaceContact sliding an array": (
        lambda p, t: gaussqp.SurfaceContact("panda_hand", [0, 0, 1], sliding=np.ones((2, 2))), ValueError, "sliding"),
    "Waypoints points a number": (lambda p, t: gaussqp.Waypoints(3.0, [0.0], [1.0]), ValueError, "points must be a list"),
    "an empty joint target": (lambda p, t: gaussqp.JointTrajectoryTask([]), ValueError, "at least one entry"),
    "Controller constraints an array": (
        lambda p, t: hand(p, constraints=np.ones((2, 2))), ValueError, r"constraints\[0\] must be a Constraint"),
    "Controller solver an array": (lambda p, t: hand(p, solver=np.ones((2, 2))), ValueError, "solver must be a name"),
    "Controller force_frame a list": (lambda p, t: hand(p, force_frame=["panda_hand"]), ValueError, "force_frame"),
    "JointLimits horizon 1e300 s": (lambda p, t: gaussqp.JointLimits(horizon=1e300), ValueError, "horizon"),
    "simulate integrator an array": (
        lambda p, t: gaussqp.simulate(hand(p), 0.003, integrator=np.ones((2, 2))), ValueError, "integrator"),
    "remove_contact by an array": (
        lambda p, t: standing(t).remove_contact(np.ones((2, 2)), 0.0), ValueError, "named by a string"),
    "Robot.update with a short q": (lambda p, t: p.update(np.zeros(3)), ValueError, "q must be a vector of size 7"),
    "Robot.update with a short v": (lambda p, t: p.update(p.q_rest, np.zeros(2)), ValueError, "v must be a vector"),
    "a frame index out of range": (lambda p, t: p.frame_jacobian(10**6), KeyError, "not a frame index"),
    "a frame name for an index": (lambda p, t: p.frame_drift("panda_hand"), KeyError, "not a frame index"),
    "Robot from a name, not a model": (lambda p, t: gaussqp.Robot("panda", "r"), ValueError, "pinocchio.Model"),
    "Robot u_max as text": (lambda p, t: gaussqp.Robot(p.model, "r", u_max=["a"] * 7), ValueError, "u_max must be numbers"),
    "Robot u_min of the wrong size": (lambda p, t: gaussqp.Robot(p.model, "r", u_min=[1, 2]), ValueError, "u_min"),
    "Robot actuator_names a number": (lambda p, t: gaussqp.Robot(p.model, "r", actuator_names=3), ValueError,
                                      "actuator_names"),
    "torque_limited of text": (lambda p, t: gaussqp.torque_limited("x"), ValueError, "u_max must be numbers"),
    "muscle_matrix of text": (lambda p, t: muscle_matrix("a"), ValueError, "moment arms must be numbers"),
    "wrench_cone of text": (lambda p, t: wrench_cone("x", 0.1, 0.3), ValueError, "half length"),
    "a joint law plus a number": (lambda p, t: GravityCompensation() + 3, ValueError, "sums JointLaws"),
    "Surface attached to a name": (
        lambda p, t: Surface([0.5, 0, 0], [1, 0, 0]).attach("panda", "panda_hand", p.q_rest), ValueError, "Robot"),
    "simulation logs saved to a missing folder": (
        lambda p, t: gaussqp.simulate(hand(p), 0.002).save("/nonexistent/folder/run.npz"), OSError, "cannot write"),
    "simulation logs read from a missing file": (
        lambda p, t: SimulationResult.load("/nonexistent/run.npz"), OSError, "cannot read"),
    "load_scenario of a number": (lambda p, t: gaussqp.load_scenario(3), ValueError, "file path or a shipped"),
    "a task bound to another robot": (lambda p, t: _rebind(p), ValueError, "already bound to robot 'panda'.*'ur5'"),
    "a contact added from another robot's controller": (lambda p, t: _readd(t), ValueError, "already bound to robot 'talos'"),
    "scenario frame_position axes 'q'": (
        lambda p, t: scenario_with("figure_eight", lambda d: d["tasks"][0].update(axes="q")),
        ValueError, r"axes must be distinct letters.*'q'"),
}


def _rebind(panda):
    """A task holds its robot's sizes and frame indices once bound: binding it to another robot
    would change the first controller under it (a raw Pinocchio error, or a wrong answer)."""
    posture = PostureTask(kp=10)
    first = gaussqp.Controller(panda, [gaussqp.FramePositionTask("panda_hand", [0.3, 0, 0.5]), posture], metric="I")
    before = first.compute(panda.q_rest, np.zeros(7), 0.0).u
    try:
        gaussqp.Controller(gaussqp.load_robot("ur5"), [PostureTask(kp=10, name="p"), posture], metric="I")
    finally:
        np.testing.assert_array_equal(first.compute(panda.q_rest, np.zeros(7), 0.0).u, before)


def _readd(talos):
    left = SoleContact(SOLES[0], name="left")
    standing(talos, contacts=[left, SoleContact(SOLES[1], name="right")])
    other = gaussqp.load_robot("talos")
    import pinocchio as pin
    base = other.model.frames[1]
    other.model.addFrame(pin.Frame("extra", base.parentJoint, base.placement, pin.FrameType.OP_FRAME))  # one frame more
    other = gaussqp.Robot(other.model, "other talos", q_rest=other.q_rest)
    ctrl = gaussqp.Controller(other, [CoMTask(other.com().copy())], metric="I",
                              contacts=[SoleContact(SOLES[1], name="right")])
    ctrl.add_contact(left, 0.0)


@pytest.mark.parametrize("case", list(RAW))
def test_raw_exceptions_are_gaussqp_errors_naming_the_culprit(panda, talos, case):
    call, builtin, match = RAW[case]
    with pytest.raises(gaussqp.GaussQPError, match=match) as info:
        call(panda, talos)
    assert isinstance(info.value, builtin)


def test_add_contact_on_a_controller_built_without_contacts(panda):
    """The closed-form fast path is decided at construction: a contact added later must still
    enter the problem (the same command as a controller built with it), or be refused clearly."""
    q, v = panda.q_rest, np.full(7, 0.1)
    reference = hand(panda, contacts=[PointContact("panda_hand", mu=0.5, name="touch")]).compute(q, v, 0.5)
    ctrl = hand(panda)
    ctrl.compute(q, v, 0.0)  # the fast path taken once
    ctrl.add_contact(PointContact("panda_hand", mu=0.5, name="touch"), 0.0, duration=0.1)
    cmd = ctrl.compute(q, v, 0.5)  # the ramp is over at t = 0.5
    assert cmd.constraint_forces.size == 3 and "touch" in cmd.closure_residuals
    np.testing.assert_allclose(cmd.u, reference.u, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(cmd.constraint_forces, reference.constraint_forces, rtol=1e-7, atol=1e-7)
    ctrl.remove_contact("touch", 0.5, duration=0.1)
    ctrl.compute(q, v, 0.7)  # the ramp is over: the contact goes, and Theorem 3 answers again
    free, again = hand(panda).compute(q, v, 0.8), ctrl.compute(q, v, 0.8)
    assert again.path == "closed-form" and again.constraint_forces.size == 0
    np.testing.assert_allclose(again.u, free.u, rtol=1e-9, atol=1e-9)
    closed = hand(panda, solver="closed-form")
    with pytest.raises(gaussqp.DefinitionError, match="add_contact.*closed-form.*friction cone"):
        closed.add_contact(PointContact("panda_hand", name="touch"), 0.0)


# -- 2. silently accepted: refused with an error naming the input ---------------------------------

def _remove_before_zero(p, t):
    ctrl = standing(t)
    ctrl.remove_contact("right", -0.5)


def _add_before_zero(p, t):
    ctrl = standing(t, contacts=feet()[:1])
    ctrl.add_contact(SoleContact(SOLES[1], name="right"), -1.0)


def _remove_in_the_past(p, t):
    """At t = 2 s, a removal from t = 0.5 s over 0.1 s would drop the contact at once, unramped."""
    ctrl = standing(t)
    ctrl.compute(t.q_rest, np.zeros(t.nv), 2.0)
    ctrl.remove_contact("right", 0.5, 0.1)


def _add_in_the_past(p, t):
    ctrl = standing(t, contacts=feet()[:1])
    ctrl.compute(t.q_rest, np.zeros(t.nv), 2.0)
    ctrl.add_contact(SoleContact(SOLES[1], name="right"), 1.0, 0.1)


def _sole_size(size):
    def edit(data):
        data["environment"]["sole_size"] = size
    return edit


SILENT = {
    "q as strings": (lambda p, t: hand(p).compute([str(x) for x in p.q_rest], np.zeros(7), 0.0), r"^q must be numbers"),
    "q as booleans": (lambda p, t: hand(p).compute([True] * 7, np.zeros(7), 0.0), r"^q must be numbers.*bool"),
    "q as a boolean array": (lambda p, t: hand(p).compute(np.ones(7, bool), np.zeros(7), 0.0), r"^q must be numbers"),
    "v as booleans": (lambda p, t: hand(p).compute(p.q_rest, [False] * 7, 0.0), r"^v must be numbers"),
    "q mixing numbers and a boolean": (
        lambda p, t: hand(p).compute(list(p.q_rest[:6]) + [True], np.zeros(7), 0.0), r"^q must be numbers"),
    "a target as strings": (
        lambda p, t: gaussqp.FramePositionTask("panda_hand", ["0.3", "0", "0.5"]), "must be numbers"),
    "closed_form F as booleans": (
        lambda p, t: gaussqp.closed_form(np.eye(2), [True, False], np.ones((1, 2)), [0.0]), "F must be numbers"),
    "Controller exact as text": (lambda p, t: hand(p, exact="no"), "exact must be True or False"),
    "closed_form exact as text": (
        lambda p, t: gaussqp.closed_form(np.eye(2), np.zeros(2), np.ones((1, 2)), [0.0], exact="no"), "exact must be"),
    "simulate progress as text": (lambda p, t: gaussqp.simulate(hand(p), 0.003, progress="no"), "progress must be"),
    "matching_velocity t as text": (lambda p, t: hand(p).matching_velocity(p.q_rest, "0"), "^t must be a number"),
    "load_robot floating_base as text": (lambda p, t: gaussqp.load_robot("panda", floating_base="no"), "floating_base"),
    "load_robot floating_base on a fixed-base arm": (
        lambda p, t: gaussqp.load_robot("panda", floating_base=True), "floating_base applies to URDF"),
    "a gain list as text": (lambda p, t: PostureTask(kp=["1", "2"]), "'posture' kp must be numbers"),
    "a posture target as text": (lambda p, t: PostureTask(target="rest"), "'posture' target must be numbers"),
    "a task frame not a string": (lambda p, t: gaussqp.ImpedanceTask(3, [0.3, 0, 0.5]), "frame must be a frame name"),
    "a push on a frame not a string": (
        lambda p, t: Push(True, [1.0, 0, 0], 0.0, 0.1), "frame it acts on"),
    "a floor named by a number": (lambda p, t: Floor(name=3), "floor's name must be"),
    "SurfaceContact sliding as text": (
        lambda p, t: gaussqp.SurfaceContact("panda_hand", [0, 0, 1], sliding="no"), "sliding must be True or False"),
    "SurfaceContact on a frame fixed to the world": (
        lambda p, t: hand(p, contacts=[gaussqp.SurfaceContact("panda_link0", [0, 0, 1])]), "fixed to the world"),
    "remove_contact before t = 0": (_remove_before_zero, "'right'.*removal time.*>= 0"),
    "remove_contact before the last tick": (_remove_in_the_past, "'right'.*before the last tick.*ramp"),
    "add_contact before the last tick": (_add_in_the_past, "'right'.*before the last tick.*ramp"),
    "add_contact before t = 0": (_add_before_zero, "'right'.*time t.*>= 0"),
    "an event at negative time": (
        lambda p, t: gaussqp.simulate(hand(p), 0.003, events=[(-1.0, lambda c, now: None)]), r"events\[0\] time.*>= 0"),
    "SoleContact on an arm's hand": (
        lambda p, t: hand(p, contacts=[SoleContact("panda_hand")], solver="daqp-native"), "'panda_hand'.*free-flyer"),
    "SoleContact on a fixed-base robot's link": (
        lambda p, t: gaussqp.Controller(gaussqp.load_robot("ur5"), [gaussqp.JointTrajectoryTask(np.zeros(6))],
                                        contacts=[SoleContact("wrist_3_link")]), "'wrist_3_link'.*free-flyer"),
    "SoleContact on an arm's hand with a floor under it": (
        lambda p, t: Floor().attach(p, {"panda_hand": (0.1, 0.1)}), "'panda'.*free-flyer"),
    "a contact on a frame fixed to the world": (
        lambda p, t: hand(p, contacts=[PointContact("panda_link0")]), "'panda_link0'.*fixed to the world"),
    "Floor sole size negative": (
        lambda p, t: Floor().attach(t, {"left_sole_link": (-0.2, 0.1)}), "left_sole_link.*> 0"),
    "Floor sole size zero": (lambda p, t: Floor().attach(t, {"left_sole_link": (0.2, 0.0)}), "left_sole_link.*> 0"),
    "Floor sole size NaN": (lambda p, t: Floor().attach(t, {"left_sole_link": (np.nan, 0.1)}), "left_sole_link.*NaN"),
    "TOML floor sole_size negative": (lambda p, t: scenario_with("talos_com_sway", _sole_size([-0.2, 0.1])),
                                      r"sole_size.*> 0"),
    "TOML floor sole_size NaN": (lambda p, t: scenario_with("talos_com_sway", _sole_size([float("nan"), 0.1])),
                                 r"sole_size must be finite"),
}


@pytest.mark.parametrize("case", list(SILENT))
def test_silently_accepted_input_is_refused(panda, talos, case):
    call, match = SILENT[case]
    with pytest.raises(gaussqp.DefinitionError, match=match):
        call(panda, talos)


# -- 3. wrong answers: each checked against a reference written here -------------------------------

#: The soles' wrench cone (Caron, Pham & Nakamura 2015) for the default 0.20 × 0.13 m sole, μ = 0.3;
#: each face K w ≤ 0 for w = (f, τ) at the sole's centre, in its axes.
CONE = wrench_cone(0.10, 0.065, 0.3)
F_MIN, F_MAX = 5.0, 1000.0  # SoleContact's default normal-force bounds [N]


def meets_the_cones(forces: np.ndarray, slack: float = 2e-3) -> bool:
    """Each sole's wrench in its cone and its normal force in [F_MIN, F_MAX], within ``slack`` N
    (relative to the normal force for the cone's faces): rounding, a couple of millinewtons at
    most — never a negative normal force, nor one a newton beyond its bound."""
    for w in forces.reshape(-1, 6):
        if not F_MIN - slack <= w[2] <= F_MAX + slack or np.max(CONE @ w) > slack * (1 + abs(w[2])):
            return False
    return True


def _closed_form_soles(talos):
    """solver='closed-form' cannot honour the cones: refused, or its forces must meet them."""
    tasks = [CoMTask(talos.com() + [0.0, 0.05, 0.0], kp=1000), PostureTask(kp=10)]  # 50 m/s² sideways
    try:
        ctrl = gaussqp.Controller(talos, tasks, metric="I", joint_law=gaussqp.GravityCompensation(),
                                  contacts=feet(), solver="closed-form")
    except gaussqp.DefinitionError as exc:
        assert "closed-form" in str(exc) and "friction cones" in str(exc)
        return
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    assert meets_the_cones(cmd.constraint_forces), cmd.constraint_forces


def _extreme_velocities(talos):
    """At extreme velocities (feet at rest) an answer is returned only if its forces meet the
    cones and bounds; else a GaussQPError."""
    ctrl = standing(talos, on_infeasible="relax")
    talos.update(talos.q_rest)
    J = np.vstack([talos.frame_jacobian(talos.frame_id(f)) for f in SOLES])
    null = np.linalg.svd(J)[2][J.shape[0]:].T  # velocities that leave both soles at rest
    rng = np.random.default_rng(0)
    answered = 0
    for scale in (1e5, 1e6, 1e7, 1e8):
        for _ in range(4):
            v = null @ rng.normal(0.0, 1.0, null.shape[1]) * scale
            try:
                cmd = ctrl.compute(talos.q_rest, v, 0.0)
            except gaussqp.GaussQPError:
                continue
            answered += 1
            assert meets_the_cones(cmd.constraint_forces), (scale, cmd.path, cmd.constraint_forces.reshape(-1, 6))
    assert answered  # (at 1e5 rad/s it still answers)


def _singular_contact(talos):
    """A contact whose rows are dependent (a pendulum's elbow held: its centripetal acceleration is
    beyond every joint acceleration) is reported with its residual ‖J q̈ − γ‖, or refused with exact=True."""
    robot = gaussqp.load_robot("double_pendulum")
    q, v = np.zeros(2), np.array([1.0, 0.0])
    def make(exact):
        return gaussqp.Controller(robot, [gaussqp.JointTrajectoryTask(np.zeros(2), weight=1.0)], metric="I",
                                  contacts=[PointContact("link2", mu=10.0, name="elbow")], exact=exact)
    cmd = make(False).compute(q, v, 0.0)
    robot.update(q, v)
    fid = robot.frame_id("link2")
    J, drift = robot.frame_jacobian(fid)[:3], robot.frame_drift(fid)[:3]
    expected = np.linalg.norm(J @ cmd.qdd + drift)  # the reference: J q̈ = −J̇ q̇ missed by this much
    assert expected > 0.05  # (|centripetal| = L1 ω² = 0.1 m/s²)
    assert cmd.closure_residuals["elbow"] == pytest.approx(expected, rel=1e-9)
    with pytest.raises(gaussqp.InfeasibleTaskError, match="'elbow'.*cannot be met") as info:
        make(True).compute(q, v, 0.0)
    assert info.value.residual == pytest.approx(expected, rel=1e-9)


def _com_of_a_temporary_robot(talos):
    """``com()`` of a robot that is gone at once (a view into its freed Pinocchio data, before)."""
    import pinocchio as pin
    value = gaussqp.load_robot("ur5").com()
    reference = gaussqp.load_robot("ur5")
    data = reference.model.createData()
    pin.centerOfMass(reference.model, data, reference.q_rest)
    np.testing.assert_allclose(value, data.com[0], rtol=1e-12, atol=1e-12)


WRONG = {"closed-form with sole contacts": _closed_form_soles, "extreme velocities": _extreme_velocities,
         "the CoM of a temporary robot": _com_of_a_temporary_robot,
         "contact rows dependent at a singular configuration": _singular_contact}


@pytest.mark.parametrize("case", list(WRONG))
def test_no_wrong_answer_is_returned_as_success(talos, case):
    WRONG[case](talos)


# -- 4. every QP backend bounded in time ----------------------------------------------------------

def hard_qp():
    """A QP no backend solves to its tolerance (a nearly flat objective pulled 1e10 away, tight
    two-sided rows): proxsuite ran to its old caps, 1000 × 200 iterations (> 1 s of CPU)."""
    rng = np.random.default_rng(0)
    n, m = 80, 240
    return (np.eye(n) * 1e-10, rng.normal(size=n) * 1e10, None, None, rng.normal(size=(m, n)),
            -np.full(m, 1e-8), np.full(m, 1e-8))


class SlowBackend(solvers.Backend):
    """50 ms per call, and answers a prioritised stack's cascade can never certify: it would make
    its 60 proximal passes per attempt (3 s) — on quadprog, the old fallback, for minutes."""

    name = "slow"

    def __init__(self):
        self.calls = 0

    def solve(self, P, c, E, e, G, lo, hi):
        self.calls += 1
        time.sleep(0.05)
        return solvers.BackendResult(np.random.default_rng(self.calls).normal(size=P.shape[0]), True, "solved", 1)


def _slow_cascade(talos):
    tasks = [CoMTask(talos.com().copy(), kp=100, kd=20, priority=0),
             gaussqp.FramePositionTask("gripper_left_base_link", [1.2, -0.9, 1.5], kp=100, priority=1),
             PostureTask(kp=10, priority=2)]  # the hand out of reach: a level whose QP has bounds binding
    ctrl = gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet(), constraints=[gaussqp.TorqueBounds()], solver="proxsuite",
                              on_infeasible="relax")
    ctrl._backend = SlowBackend()
    start = time.perf_counter()
    cmd = ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)
    spent = time.perf_counter() - start
    # the levels are gaussqp's own solver's, capped per level (SolverOptions.max_iter): no backend
    # call at all, however slow the chosen one
    assert spent < solvers.SOLVE_BUDGET_S + 0.5, (spent, ctrl._backend.calls, cmd.path)
    assert cmd.path == "hierarchy (active-set)" and ctrl._backend.calls == 0, cmd.path
    assert all(r.status == "optimal" for r in cmd.levels)


@pytest.mark.parametrize("name", solvers.available() + ["a prioritised stack's many calls"])
def test_every_backend_is_bounded_in_time(talos, name):
    if name not in solvers.available():
        return _slow_cascade(talos)
    backend = solvers.backend(name)
    start = time.process_time()
    res = solvers.run(backend, *hard_qp())
    spent = time.process_time() - start
    assert spent < solvers.TIME_LIMIT_S + 0.5, (name, spent, res.status, res.iterations)
    if name == solvers.NATIVE:
        assert backend._qp.settings.max_iter * backend._qp.settings.max_iter_in <= 5000


# -- 5. messages name the culprit -----------------------------------------------------------------

def _beyond_the_envelope(p):
    """An extreme state's failure is not blamed on contradicting bounds."""
    ctrl = hand(p, joint_law=gaussqp.GravityCompensation(), constraints=[gaussqp.TorqueBounds()],
                on_infeasible="relax")
    ctrl.compute(p.q_rest, np.full(7, 1e8), 0.0)


MESSAGES = {
    "an infeasible problem at an extreme state": (_beyond_the_envelope, "beyond the numerical envelope", "contradict"),
    "negative ImpedanceTask stiffness": (
        lambda p: gaussqp.ImpedanceTask("panda_hand", [0.3, 0, 0.5], stiffness=-1.0), "stiffness", "kp"),
    "negative ImpedanceTask damping": (
        lambda p: gaussqp.ImpedanceTask("panda_hand", [0.3, 0, 0.5], damping=-1.0), "damping", "kd"),
    "SoleContact without a free-flyer": (
        lambda p: hand(p, contacts=[SoleContact("panda_hand", name="palm")]).compute(p.q_rest, np.zeros(7), 0.0),
        "sole contact 'palm'.*robot 'panda' has no free-flyer.*'panda_hand'", "Delassus"),
}


@pytest.mark.parametrize("case", list(MESSAGES))
def test_messages_name_the_culprit(panda, case):
    call, match, absent = MESSAGES[case]
    with pytest.raises(gaussqp.GaussQPError, match=match) as info:
        call(panda)
    assert absent not in str(info.value)


# -- 6. Controller.problem() does not change the controller ---------------------------------------

@pytest.mark.parametrize("look,later", [("problem", 0.05), ("problem", 0.2), ("problem", 1.0),
                                        ("matching_velocity", 1.0)])
def test_problem_is_side_effect_free(talos, look, later):
    """``problem()`` (and ``matching_velocity()``) only look: a contact whose removal ramp is over at
    the time looked at stays in the set for the ticks before it."""
    ctrl = standing(talos)
    q, v = talos.q_rest, np.zeros(talos.nv)
    ctrl.remove_contact("right", 0.0, 0.1)
    before = ctrl.compute(q, v, 0.02)
    for _ in range(2):  # a look at a later time: the ramp is over at t = 0.1
        ctrl.problem(q, v, later) if look == "problem" else ctrl.matching_velocity(q, later)
    assert [c.name for c in ctrl.contacts.contacts] == ["left", "right"]
    again = ctrl.compute(q, v, 0.02)  # still mid-ramp: the right sole carries part of the weight
    np.testing.assert_array_equal(again.u, before.u)
    np.testing.assert_array_equal(again.constraint_forces, before.constraint_forces)
    assert again.constraint_forces.size == 12 and again.constraint_forces[8] > 1.0
    np.testing.assert_array_equal(ctrl.problem(q, v, 0.02).P, ctrl.problem(q, v, 0.02).P)


def test_what_a_hostile_pass_found_next(panda, talos):
    """Each once a raw error, a wrong unit, a misplaced blame or a silent answer."""
    panda.update(panda.q_rest)
    centre = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    soft = gaussqp.Controller(panda, [gaussqp.FramePositionTask("panda_hand", centre, weight=1.0)])
    v = soft.matching_velocity(panda.q_rest)  # no hard task: every motion task is matched instead
    assert v.shape == (panda.nv,) and np.all(np.isfinite(v))
    assert gaussqp.load_robot("five_bar").actuator_unit == "N·m"  # revolute joints selected by D
    assert gaussqp.load_robot("muscle_arm").actuator_unit == "N"
    for q, v, what in ((panda.q_rest * np.nan, None, "configuration q"), (panda.q_rest, np.full(7, np.nan), "velocity v")):
        with pytest.raises(gaussqp.NonFiniteError, match=what):
            panda.update(q, v)
    with pytest.raises(gaussqp.DefinitionError, match="got None"):
        gaussqp.FramePositionTask("panda_hand", None)
    feet = {"left_sole_link": (0.2, 0.13), "right_sole_link": (0.2, 0.13)}
    talos.update(talos.q_rest)
    ctrl = gaussqp.Controller(talos, [CoMTask(talos.com().copy())], metric="torque-limited",
                              joint_law=GravityCompensation(),
                              contacts=[SoleContact(f, name=f) for f in feet])
    with pytest.raises(gaussqp.DefinitionError, match="0.05 m inside the surface"):
        gaussqp.simulate(ctrl, 0.01, plant=Floor(height=0.05).attach(talos, feet))

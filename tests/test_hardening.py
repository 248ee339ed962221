"""Issue 7: no crash, no silent wrong answer, no raw traceback.

Each class of failure found by fuzzing has a test here that failed before the fix: shapes that
reached Eigen (SIGSEGV), backend answers that violated their rows and were returned as optimal,
inconsistent hard stacks answered differently by different backends, raw exceptions from the
public API, contradictory joint-limit rows, and wrong input accepted silently.
"""

import math

import numpy as np
import pytest
from conftest import examples
from hypothesis import given, settings
from hypothesis import strategies as st

import gaussqp
from gaussqp import qp, solvers
from gaussqp.constraints import JointLimits, LinearInequality, TorqueBounds
from gaussqp.solvers import Backend, BackendResult

ALL_SOLVERS = ["auto"] + solvers.available()


def hand(**kw):
    return gaussqp.FramePositionTask("panda_hand", [0.3, 0.0, 0.5], **kw)


def finite_command(cmd) -> bool:
    return (all(np.all(np.isfinite(x)) for x in (cmd.u, cmd.qdd, cmd.constraint_forces))
            and all(math.isfinite(r) for r in cmd.residuals.values()))


# -- 1. shapes that used to reach Eigen and kill the process -------------------------------------
def test_empty_task_is_no_task():
    u1 = np.array([1.0, -2.0, 0.5, 0.0])
    u = gaussqp.closed_form(np.eye(4), np.zeros(4), np.zeros((0, 4)), np.zeros(0), u1=u1)
    np.testing.assert_array_equal(u, u1)


def test_actuation_without_actuators_is_refused(panda):
    with pytest.raises(gaussqp.ShapeError, match="at least one column"):
        gaussqp.closed_form(np.eye(4), np.zeros(4), np.ones((2, 4)), np.ones(2), D=np.zeros((4, 0)))
    with pytest.raises(gaussqp.ShapeError, match="at least one column"):
        gaussqp.Robot(panda.model, "p0", D=np.zeros((7, 0)))


def test_pinv_of_empty_matrix_never_reaches_eigen():
    from gaussqp.linalg import pinv_solve

    for shape in ((0, 3), (3, 0), (0, 0)):
        z, rank = pinv_solve(np.zeros(shape), np.zeros(shape[0]))
        assert rank == 0 and z.shape == (shape[1],) and not z.any()


# -- 2. answers that are wrong and called right ---------------------------------------------------
class Liar(Backend):
    """A backend that reports success with an answer far outside every bound."""

    name = "liar"

    def solve(self, P, c, E, e, G, lo, hi):
        z = np.linalg.lstsq(E, e, rcond=None)[0]  # meets the hard rows ...
        z += 1e3 * (np.eye(P.shape[0]) - np.linalg.pinv(E) @ E) @ np.ones(P.shape[0])  # ... far outside the bounds
        return BackendResult(z, True, "optimal", 1)


class Raiser(Backend):
    name = "raiser"

    def solve(self, P, c, E, e, G, lo, hi):
        raise RuntimeError("backend blew up")


def binding_controller(panda, solver="daqp-native", **kw):
    """The hand asked to accelerate hard: the closed form violates the torque bounds."""
    task = gaussqp.FramePositionTask("panda_hand", [0.6, 0.3, 0.2], kp=70.0)  # binds, still feasible
    return gaussqp.Controller(panda, [task], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              constraints=[TorqueBounds()], solver=solver, **kw)


def test_a_violating_answer_is_a_failure_and_the_fallback_answers(panda):
    ctrl = binding_controller(panda)
    honest = ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    ctrl._bound_active = False
    ctrl._backend = Liar()
    cmd = ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    assert cmd.path.startswith("quadprog (after liar: its answer violates actuator")
    assert np.all(np.abs(cmd.u) <= panda.u_max * (1 + 1e-7))
    np.testing.assert_allclose(cmd.u, honest.u, rtol=1e-6, atol=1e-6)


def test_when_every_backend_fails_a_feasible_problem_it_says_so(panda):
    ctrl = binding_controller(panda)
    ctrl._backend, ctrl._fallback = Liar(), Raiser()
    with pytest.raises(gaussqp.InfeasibleProblemError) as info:
        ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    assert "liar: its answer violates" in str(info.value) and "raiser: RuntimeError: backend blew up" in str(info.value)
    # bounds that do not bind: the unbounded answer is feasible, so this is a solver failure
    loose = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                               constraints=[TorqueBounds()], solver="daqp-native")
    loose._backend, loose._fallback = Raiser(), Liar()
    with pytest.raises(gaussqp.SolverError, match="numerical failure, not an infeasible problem"):
        loose.compute(panda.q_rest, np.zeros(7), 0.0)


@pytest.mark.parametrize("solver", ALL_SOLVERS)
@settings(max_examples=examples(12), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), log_speed=st.floats(-1.0, 9.0), relax=st.booleans())
def test_every_returned_answer_is_finite_and_within_its_bounds(panda, solver, seed, log_speed, relax):
    """Random states up to |q̇| ~ 1e9 rad/s: an answer within the bounds, or a GaussQPError — and
    an answer wherever one exists. With ``relax`` every state up to |q̇| ~ 1e4 rad/s must be
    answered (measured: 30 of 30 random states at 1e2, 1e3 and 1e4 on every backend; at 1e5 only
    12 of 30 on Clarabel, OSQP, ProxQP and proxsuite — the numerical envelope, where the Coriolis
    terms are 1e9 times the bounds). Without it, an error below 1e4 must be an
    InfeasibleProblemError, and the problem really infeasible: the relaxed answer
    leaves the hand a residual (measured ≥ 0.55 m/s² over 118 infeasible states below 1e7, ≥ 0.055
    in a wide search; a spurious error would leave ~1e-5, the relaxed tasks weighing RELAX_WEIGHT)."""
    rng = np.random.default_rng(seed)
    ctrl = binding_controller(panda, solver=solver, on_infeasible="relax" if relax else "raise")
    q = panda.q_rest + rng.uniform(-0.8, 0.8, 7)
    v = rng.normal(0.0, 1.0, 7) * 10.0**log_speed
    try:
        cmd = ctrl.compute(q, v, 0.0)
    except gaussqp.GaussQPError as exc:
        if log_speed > 4.0:
            return  # beyond the envelope: an error is all that is promised
        assert not relax, f"relax gave no answer at |q̇| ~ 1e{log_speed:.2f} rad/s: {exc}"[:400]
        assert isinstance(exc, gaussqp.InfeasibleProblemError), exc
        relaxed = binding_controller(panda, solver=solver, on_infeasible="relax").compute(q, v, 0.0)
        assert relaxed.relaxed and relaxed.residuals["panda_hand"] > 1e-3, relaxed.residuals
        return
    assert finite_command(cmd)
    assert np.all(np.abs(cmd.u) <= panda.u_max * (1 + 1e-6) + 1e-9), (cmd.path, cmd.u)


def two_conflicting_tasks():
    """Two hard tasks on one frame asking for different positions: the stack cannot be met."""
    return [gaussqp.FramePositionTask("panda_hand", [0.3, 0.0, 0.5], name="here"),
            gaussqp.FramePositionTask("panda_hand", [0.4, 0.1, 0.4], name="there")]


@pytest.mark.parametrize("solver", solvers.available())
def test_an_inconsistent_hard_stack_has_one_answer_on_every_backend(panda, solver):
    q, v = panda.q_rest, np.zeros(7)
    reference = gaussqp.Controller(panda, two_conflicting_tasks(), metric="M^-1",
                                   joint_law=gaussqp.GravityCompensation(), solver="closed-form")
    with pytest.warns(gaussqp.TaskResidualWarning, match="'here'"):  # said, not silent
        expected = reference.compute(q, v, 0.0)
    assert expected.residuals["here"] > 1.0  # really inconsistent
    ctrl = gaussqp.Controller(panda, two_conflicting_tasks(), metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              constraints=[TorqueBounds(u_max=1e4)], solver=solver)
    cmd = ctrl.compute(q, v, 0.0)
    assert not cmd.path.startswith("closed")
    scale = 1.0 + np.linalg.norm(expected.u)
    assert np.linalg.norm(cmd.u - expected.u) / scale <= 10 * solvers.ACCURACY[solver], cmd.path


def test_consistent_equalities_keep_the_least_squares_solutions(rng):
    E = rng.normal(size=(3, 6))
    E = np.vstack([E, E[0] + E[1], E[2]])  # dependent rows, and e inconsistent on them
    e = rng.normal(size=5)
    Er, er = qp.consistent_equalities(E, e)
    assert Er.shape == (3, 6)
    z = np.linalg.lstsq(Er, er, rcond=None)[0]
    np.testing.assert_allclose(z, np.linalg.pinv(E) @ e, atol=1e-10)
    np.testing.assert_allclose(Er.T @ (Er @ z - er), 0.0, atol=1e-10)


def test_backend_exceptions_become_failures_naming_the_backend():
    res = solvers.run(Raiser(), np.eye(2), np.zeros(2), None, None, None, None, None)
    assert not res.found and res.status == "RuntimeError: backend blew up"


@pytest.mark.parametrize("name", ["proxsuite", "daqp-native", "daqp", "proxqp", "osqp", "clarabel"])
def test_iterations_are_capped(name):
    """An infeasible, badly scaled problem: the backend stops within its iteration cap."""
    P = np.diag([1e-8, 1e8, 1.0])
    G = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    res = solvers.run(solvers.backend(name), P, np.array([1e6, -1e6, 0.0]), None, None, G,
                      np.array([1.0, -np.inf]), np.array([np.inf, -1.0]))
    assert not res.found
    assert res.iterations is None or res.iterations <= 40 * solvers.MAX_ITER


# -- 3. raw exceptions from the public API --------------------------------------------------------
BAD_CALLS = {
    "q of text": lambda p, c: c.compute(["a"] * 7, np.zeros(7), 0.0),
    "complex q": lambda p, c: c.compute(p.q_rest + 1j, np.zeros(7), 0.0),
    "tasks=None": lambda p, c: gaussqp.Controller(p, None),
    "a string as a task": lambda p, c: gaussqp.Controller(p, ["hand"]),
    "a function as joint law": lambda p, c: gaussqp.Controller(p, [hand()], joint_law=lambda s: s.h),
    "u_max of the wrong size": lambda p, c: gaussqp.Controller(p, [hand()], constraints=[TorqueBounds(u_max=[1, 2])]),
    "dt = 0": lambda p, c: gaussqp.simulate(c, 1.0, dt=0),
    "duration = inf": lambda p, c: gaussqp.simulate(c, math.inf),
    "duration = 1e15": lambda p, c: gaussqp.simulate(c, 1e15),
    "t = inf": lambda p, c: c.compute(p.q_rest, np.zeros(7), math.inf),
    "t = '0'": lambda p, c: c.compute(p.q_rest, np.zeros(7), "0"),
    "D with NaN": lambda p, c: gaussqp.Robot(p.model, "x", D=np.full((7, 7), np.nan)),
    "robot=None": lambda p, c: gaussqp.Controller(None, [hand()]),
    "figure-eight centre of text": lambda p, c: gaussqp.figure_eight("abc", 4.0),
    "sensor noise not a pair": lambda p, c: gaussqp.simulate(c, 0.01, sensor_noise=1.0),
    # -- 4. wrong input that used to be accepted silently
    "negative kd": lambda p, c: hand(kd=-1.0),
    "negative damping": lambda p, c: gaussqp.ImpedanceTask("panda_hand", [0.3, 0, 0.5], damping=-1.0),
    "negative stiffness": lambda p, c: gaussqp.ImpedanceTask("panda_hand", [0.3, 0, 0.5], stiffness=-1.0),
    "RestPosture kp < 0": lambda p, c: gaussqp.RestPosture(kp=-1.0),
    "kp = True": lambda p, c: hand(kp=True),
    "kp = 'high'": lambda p, c: hand(kp="high"),
    "mu = NaN": lambda p, c: gaussqp.SurfaceContact("panda_hand", [0, 0, 1], sliding=False, mu=math.nan),
    "LinearInequality lo = NaN": lambda p, c: LinearInequality(np.ones((1, 14)), [1.0], lo=[math.nan]),
    "LinearInequality lo > h": lambda p, c: LinearInequality(np.ones((1, 14)), [1.0], lo=[2.0]),
    "rcond = NaN": lambda p, c: gaussqp.Controller(p, [hand()], rcond=math.nan),
    "rcond < 0": lambda p, c: gaussqp.Controller(p, [hand()], rcond=-1e-3),
    "metric of the wrong size": lambda p, c: gaussqp.Controller(p, [hand()], metric=np.eye(3)),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_input_is_a_gaussqp_error(panda, case):
    ctrl = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation())
    with pytest.raises(gaussqp.GaussQPError):
        BAD_CALLS[case](panda, ctrl)


@settings(max_examples=examples(60), deadline=None)
@given(value=st.one_of(st.none(), st.booleans(), st.text(max_size=5), st.complex_numbers(),
                       st.lists(st.floats(allow_nan=True), max_size=9), st.floats(allow_nan=True)))
def test_any_state_is_an_answer_or_a_gaussqp_error(panda, value):
    """Any value for q, v or t: an answer or a GaussQPError — and an answer whenever the value is
    a valid one (7 finite numbers within ±10 for q and v, any finite float for t: this controller
    has no bound to break), so an error is never the easy way out."""
    ctrl = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation())
    vector = (isinstance(value, list) and len(value) == 7
              and all(isinstance(x, float) and math.isfinite(x) and abs(x) <= 10.0 for x in value))
    scalar = type(value) is float and math.isfinite(value)
    for args, valid in (((value, np.zeros(7), 0.0), vector), ((panda.q_rest, value, 0.0), vector),
                        ((panda.q_rest, np.zeros(7), value), scalar)):
        try:
            cmd = ctrl.compute(*args)
        except gaussqp.GaussQPError as exc:
            assert not valid, f"a valid {value!r:.80} was refused: {exc}"
            continue
        assert finite_command(cmd)


@pytest.mark.parametrize("q_scale,v_scale,t", [(0.0, 0.0, 0.0), (3.0, 0.0, 1e9), (10.0, 10.0, -7.5), (0.5, 1e-300, 1e-300)])
def test_valid_states_are_answered(panda, q_scale, v_scale, t):
    """The deterministic side of the test above: valid states, each answered (finite command)."""
    rng = np.random.default_rng(0)
    ctrl = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation())
    cmd = ctrl.compute(list(q_scale * rng.uniform(-1, 1, 7)), list(v_scale * rng.uniform(-1, 1, 7)), t)
    assert finite_command(cmd) and cmd.residuals["panda_hand"] < 1e-9


def test_unknown_frame_suggests_the_closest_names(panda):
    with pytest.raises(gaussqp.UnknownFrameError, match="did you mean 'panda_hand'"):
        gaussqp.Controller(panda, [gaussqp.FramePositionTask("panda_hnd", [0.3, 0, 0.5])])


def test_free_flyer_quaternion_is_checked():
    talos = gaussqp.load_robot("talos")
    q = talos.q_rest.copy()
    q[3:7] *= 1.01
    with pytest.raises(gaussqp.DefinitionError, match="quaternion of joint 'root_joint'.*norm 1.01"):
        talos.configuration(q)
    q = talos.q_rest.copy()
    q[3:7] *= 1 + 1e-4
    fixed = talos.configuration(q)
    assert abs(np.linalg.norm(fixed[3:7]) - 1.0) < 1e-15 and np.linalg.norm(q[3:7]) != 1.0
    zero = talos.q_rest.copy()
    zero[3:7] = 0.0
    with pytest.raises(gaussqp.DefinitionError, match="norm 0"):
        talos.configuration(zero)


# -- 3 (end). a joint already past its limit ------------------------------------------------------
def test_joint_limit_rows_are_never_empty(panda, rng):
    lim = JointLimits(horizon=0.05)
    lim.bind(panda)
    for _ in range(200):
        q = panda.q_rest + rng.uniform(-4, 4, 7)
        v = rng.normal(0, 5, 7)
        rows = lim.rows(panda.update(q, v))
        assert np.all(rows.lo <= rows.hi) and not np.any(np.isnan(rows.lo)) and not np.any(np.isnan(rows.hi))


def test_a_robot_past_its_limit_gets_a_recovery_answer(panda):
    q = panda.q_rest.copy()
    q[3] = panda.model.upperPositionLimit[3] + 0.05  # joint 4 past its upper limit
    v = np.zeros(7)
    v[3] = 0.3  # and still moving out
    ctrl = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              constraints=[TorqueBounds(), JointLimits(horizon=0.05)], on_infeasible="relax")
    cmd = ctrl.compute(q, v, 0.0)
    assert finite_command(cmd)
    assert cmd.qdd[3] <= -v[3] / 0.05 + 1e-6  # its outward velocity is brought to zero over the horizon
    assert np.all(np.abs(cmd.u) <= panda.u_max * (1 + 1e-7))


def test_relax_that_cannot_help_says_why(panda):
    """Rows that contradict each other whatever the tasks: the message must not advise relax."""
    both = LinearInequality(np.hstack([np.zeros((2, 7)), np.vstack([np.eye(7)[0], -np.eye(7)[0]])]), [-1.0, -1.0])
    ctrl = gaussqp.Controller(panda, [hand()], metric="M^-1", joint_law=gaussqp.GravityCompensation(),
                              constraints=[both], on_infeasible="relax")
    with pytest.raises(gaussqp.InfeasibleProblemError) as info:
        ctrl.compute(panda.q_rest, np.zeros(7), 0.0)
    assert "even with every hard task relaxed" in str(info.value)
    assert "Pass on_infeasible='relax'" not in str(info.value)
    assert info.value.problem is not None


# -- the whole-body controller under hostile states -----------------------------------------------
def make_talos_controllers(talos):
    """The weighted stack and the prioritised one (balance above posture), both relaxed, with
    both soles' cones and the torque bounds."""
    from gaussqp.contacts import SoleContact
    from gaussqp.tasks import CoMTask, PostureTask

    talos.update(talos.q_rest)
    c0 = talos.com().copy()
    out = []
    for levels in (False, True):
        feet = [SoleContact("left_sole_link", name="left"), SoleContact("right_sole_link", name="right")]
        tasks = ([CoMTask(c0, priority=0), PostureTask(priority=1)] if levels
                 else [CoMTask(c0), PostureTask(weight=1e-3)])
        out.append(gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                                      contacts=feet, constraints=[TorqueBounds()], on_infeasible="relax"))
    return out


@pytest.fixture(scope="module")
def talos_controllers():
    talos = gaussqp.load_robot("talos")
    return talos, make_talos_controllers(talos)


def hostile_talos_state(talos, seed, log_speed, spread=None):
    """A random configuration (joints and base perturbed by ``spread`` rad, drawn in [0, 1] when
    None) and velocity ``~ 10^log_speed``."""
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    spread = rng.uniform(0.0, 1.0) if spread is None else spread
    q = pin.integrate(talos.model, talos.q_rest, rng.normal(0, spread, talos.nv))
    return q, rng.normal(0, 1, talos.nv) * 10.0**log_speed


@settings(max_examples=examples(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), log_speed=st.floats(-2.0, 6.0), spread=st.floats(0.0, 1.0),
       which=st.integers(0, 1))
def test_whole_body_answers_are_finite_and_bounded_or_errors(talos_controllers, seed, log_speed, spread, which):
    """Hostile states: an answer within the bounds, or a GaussQPError — and, up to |q̇| ~ 0.3 rad/s,
    an answer, weighted or prioritised (relax: only the contacts and the bounds must hold;
    measured on fresh controllers: 300 of 300 random states at |q̇| ~ 0.01, 0.1 and 0.3 rad/s on
    both stacks; on the weighted stack 35 of 40 at 3 rad/s, 0 of 18 at 100 rad/s, where the
    contacts' drift needs more torque than the bounds allow)."""
    talos, controllers = talos_controllers
    q, v = hostile_talos_state(talos, seed, log_speed, spread)
    try:
        cmd = controllers[which].compute(q, v, 0.0)
    except gaussqp.GaussQPError as exc:
        assert log_speed > -0.5, f"no answer at |q̇| ~ 1e{log_speed:.2f} rad/s: {exc}"[:400]
        return
    assert finite_command(cmd)
    assert np.all(np.abs(cmd.u) <= talos.u_max * (1 + 1e-7))


@pytest.mark.parametrize("seed,log_speed", [(153, -2.0), (186, -0.5), (176, -2.0), (176, -0.5)])
def test_prioritised_relax_answers_wherever_the_weighted_relax_does(talos_controllers, seed, log_speed):
    """The two controllers share their contacts (cones, f_min) and torque bounds; relaxed, only
    those must hold. Where the weighted stack finds a point meeting them (checked here against the
    bounds and, independently, against each sole's friction and centre-of-pressure faces), the
    set is not empty, so the prioritised stack must answer too — not claim that "the inequalities
    contradict each other". States found by a sweep of 100 random ones per speed (joints spread
    up to 1 rad), each on fresh controllers: seeds 153 and 186 (the first sweep's 2 of 300,
    answered since), 176 (DAQP exit flag −2 on level 0, its proximal retry and Clarabel
    "AlmostSolved" — that point is now certified, to 4e-16, and taken)."""
    talos = talos_controllers[0]
    weighted, prioritised = make_talos_controllers(talos)  # fresh: no warm start from another test
    q, v = hostile_talos_state(talos, seed, log_speed)
    w = weighted.compute(q, v, 0.0)
    assert w.relaxed and np.all(np.abs(w.u) <= talos.u_max * (1 + 1e-7))
    X, Y, mu = 0.10, 0.065, 0.3
    for f in w.constraint_forces.reshape(2, 6):  # each sole: (f, τ) in its axes
        assert f[2] >= 5.0 - 1e-6 and max(abs(f[0]), abs(f[1])) <= mu * f[2] + 1e-6
        assert abs(f[3]) <= Y * f[2] + 1e-6 and abs(f[4]) <= X * f[2] + 1e-6
    cmd = prioritised.compute(q, v, 0.0)
    assert finite_command(cmd) and np.all(np.abs(cmd.u) <= talos.u_max * (1 + 1e-7))

"""The QP generalisation: equivalence with the closed form, binding bounds (KKT), infeasibility,
soft tasks, the muscle arm."""

import numpy as np
import pytest
from conftest import examples, random_state
from hypothesis import given, settings
from hypothesis import strategies as st

import gaussqp
from gaussqp import qp, solvers
from gaussqp.apps import evaluation
from gaussqp.closed_form import solve as theorem3
from gaussqp.constraints import JointLimits, LinearInequality, Rows, TorqueBounds
from gaussqp.linalg import SPDSolver
from gaussqp.metrics import factor_of
from gaussqp.tasks import TaskEquation

BACKENDS = solvers.available()


def equation(A, b):
    return TaskEquation(A, b, np.zeros(0), np.zeros(0), np.zeros(0))


def rel(a, b):
    return np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b))


@st.composite
def random_problem(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    n = draw(st.integers(2, 7))
    k = draw(st.integers(1, n - 1))
    m = n + draw(st.integers(0, 2))
    X = rng.normal(size=(n, n))
    M = X @ X.T + n * np.eye(n)
    Y = rng.normal(size=(m, m))
    N = Y @ Y.T + m * np.eye(m)
    D = np.eye(n) if m == n else rng.normal(size=(n, m))
    return M, rng.normal(size=n), rng.normal(size=(k, n)), rng.normal(size=k), N, rng.normal(size=m), D


@pytest.mark.parametrize("name", BACKENDS)
@settings(max_examples=examples(25), deadline=None)
@given(p=random_problem())
def test_backends_equal_closed_form_when_bounds_inactive(name, p):
    M, F, A, b, N, u1, D = p
    Ms, L = SPDSolver(M), factor_of(N)
    Dm = None if D.shape[0] == D.shape[1] else D
    ref = theorem3(Ms, F, A, b, L, u1, Dm)
    span = 10.0 * np.abs(ref.u).max() + 10.0
    rows = [Rows(None, "identity", np.full(u1.size, -span), np.full(u1.size, span), ["u"] * u1.size)]
    problem = qp.build(Ms, F, [equation(A, b)], [], L, u1, Dm, rows)
    res = solvers.backend(name).solve(problem.P, problem.c, problem.E, problem.e, problem.G, problem.lo, problem.hi)
    assert res.found, res.status
    u, qdd = problem.answer(res.z)
    assert rel(u, ref.u) <= solvers.ACCURACY[name]
    np.testing.assert_allclose(qdd, ref.qdd, rtol=1e-4, atol=1e-4 * max(1, np.abs(ref.qdd).max()))


def figure_eight_controller(robot, solver, constraints, **kw):
    task = gaussqp.FramePositionTask("panda_hand", gaussqp.figure_eight([0.3, 0.0, 0.5], 4.0), kp=100, name="hand")
    return gaussqp.Controller(robot, [task], metric="M^-1", joint_law=gaussqp.paper_joint_law(),
                              constraints=constraints, solver=solver, **kw)


@pytest.fixture(scope="module")
def figure_eight_states(panda):
    """States visited by the evaluation's closed loop (fast cycle, perfect model)."""
    run = evaluation.run_figure_eight(panda, panda, "M^-1", 4.0, cycles=1.0)
    return [(run.q[i], run.v[i], float(run.t[i])) for i in range(0, run.t.size, 400)]


@pytest.mark.parametrize("name", BACKENDS)
def test_backends_equal_closed_form_on_panda_figure_eight(panda, figure_eight_states, name):
    path = evaluation.hand_path(panda, 4.0)
    cons = [TorqueBounds(), JointLimits(horizon=0.2)]
    reference = evaluation.figure_eight_controller(panda, "M^-1", path)
    ctrl = gaussqp.Controller(panda, reference.tasks, metric="M^-1", joint_law=reference.joint_law,
                              constraints=cons, solver=name)
    auto = gaussqp.Controller(panda, reference.tasks, metric="M^-1", joint_law=reference.joint_law, constraints=cons)
    for q, v, t in figure_eight_states:
        ref = reference.compute(q, v, t)
        cmd = ctrl.compute(q, v, t)
        assert cmd.path == name
        assert rel(cmd.u, ref.u) <= solvers.ACCURACY[name]
        a = auto.compute(q, v, t)
        assert a.path == "closed-form" and np.array_equal(a.u, ref.u)


def kkt_check(problem, z, tol=1e-6):
    """Independent optimality check: stationarity with sign-correct multipliers on the active rows."""
    P, c, E, G = problem.P, problem.c, problem.E, problem.G
    gz = G @ z
    up = np.abs(gz - problem.hi) <= 1e-7 * (1 + np.abs(problem.hi))
    down = np.abs(gz - problem.lo) <= 1e-7 * (1 + np.abs(problem.lo))
    assert np.all(gz <= problem.hi + 1e-7 * (1 + np.abs(problem.hi)))
    assert np.all(gz >= problem.lo - 1e-7 * (1 + np.abs(problem.lo)))
    np.testing.assert_allclose(E @ z, problem.e, atol=1e-7 * (1 + np.abs(problem.e).max()))
    # P z + c + Eᵀν + G_upᵀ μ_up − G_downᵀ μ_down = 0 with μ ≥ 0
    K = np.hstack([E.T, G[up].T, -G[down].T])
    mult, *_ = np.linalg.lstsq(K, -(P @ z + c), rcond=None)
    stationarity = P @ z + c + K @ mult
    assert np.linalg.norm(stationarity) <= tol * (1 + np.linalg.norm(P @ z + c))
    mu = mult[E.shape[0]:]
    assert np.all(mu >= -tol * (1 + np.abs(mult).max()))
    return int(up.sum() + down.sum())


@pytest.mark.parametrize("name", BACKENDS + ["auto"])
def test_binding_bounds_feasible_task_met_and_optimal(panda, name):
    """Joint 4 limited to 35 N·m where the unbounded answer needs ~40: the QP uses the redundancy."""
    limits = np.array([87.0, 87, 87, 35, 12, 12, 12])
    ctrl = figure_eight_controller(panda, name, [TorqueBounds(u_max=limits)])
    q, v = random_state(panda, np.random.default_rng(0), spread=0.2)
    free = figure_eight_controller(panda, "closed-form", []).compute(q, v, 0.3)
    assert free.u[3] > 35.0  # the bound does bind
    cmd = ctrl.compute(q, v, 0.3)
    assert cmd.path != "closed-form"
    assert np.all(np.abs(cmd.u) <= limits * (1 + 1e-6))
    assert cmd.residuals["hand"] < 1e-11  # measured ≤ 1.4e-13 (ProxQP), 2.7e-15 (DAQP)
    # KKT of the same condensed problem, checked without the solver (stationarity measured ≤ 6.5e-14)
    state = panda.update(q, v)
    eq = cmd.equations[0]
    problem = qp.build(state.M_solver, state.F, [eq], [], ctrl.metric.factor(state),
                       ctrl.joint_law.torque(state),
                       None, [r for r in (c.rows(state) for c in ctrl.constraints)])
    L = state.M_solver.lower()
    z = np.linalg.solve(L, cmd.u - ctrl.joint_law.torque(state))
    assert kkt_check(problem, z, tol=1e-10) >= 1


def test_closed_form_refuses_inequalities(panda):
    with pytest.raises(gaussqp.DefinitionError, match="cannot honour inequalities"):
        figure_eight_controller(panda, "closed-form", [TorqueBounds()])


def test_unknown_backend(panda):
    with pytest.raises(gaussqp.DefinitionError, match="not installed.*auto.*closed-form.*daqp-native"):
        figure_eight_controller(panda, "gurobi", [TorqueBounds()])


def test_infeasible_names_task_joint_and_limit(panda):
    ctrl = figure_eight_controller(panda, "auto", [TorqueBounds(u_max=np.array([87.0, 87, 87, 5, 12, 12, 12]))])
    q, v = random_state(panda, np.random.default_rng(0), spread=0.2)
    with pytest.raises(gaussqp.InfeasibleProblemError) as err:
        ctrl.compute(q, v, 0.3)
    text = str(err.value)
    assert "'panda_joint4'" in text and "limit 5" in text and "'hand'" in text and "needs 39.8" in text
    assert err.value.violations[0][0] == "actuator 'panda_joint4' [N·m]"


def test_relax_returns_bounded_answer_with_residuals(panda):
    limits = np.array([87.0, 87, 87, 5, 12, 12, 12])
    ctrl = figure_eight_controller(panda, "auto", [TorqueBounds(u_max=limits)], on_infeasible="relax")
    q, v = random_state(panda, np.random.default_rng(0), spread=0.2)
    cmd = ctrl.compute(q, v, 0.3)
    assert cmd.relaxed and np.all(np.isfinite(cmd.u))
    assert np.all(np.abs(cmd.u) <= limits * (1 + 1e-6))
    assert cmd.residuals["hand"] > 1.0


def test_solver_failure_is_reported(panda, monkeypatch):
    monkeypatch.setitem(solvers.SETTINGS, "proxqp", {"eps_abs": 1e-12, "eps_rel": 0.0, "max_iter": 1})
    ctrl = figure_eight_controller(panda, "proxqp", [TorqueBounds(u_max=np.array([87.0, 87, 87, 30, 12, 12, 12]))])
    q, v = random_state(panda, np.random.default_rng(0), spread=0.2)
    with pytest.raises(gaussqp.InfeasibleProblemError, match="MAX_ITER"):
        ctrl.compute(q, v, 0.3)


def test_soft_task_closed_form_equals_qp(panda):
    """A hard hand task plus a soft posture task: the closed-form optimum (no inequality) equals
    every backend's, and equals a direct least-squares derivation."""
    hand = gaussqp.FramePositionTask("panda_hand", [0.35, 0.05, 0.5], kp=100, name="hand")
    posture = gaussqp.JointTrajectoryTask(panda.q_rest, kp=10, name="posture", weight=0.3)
    q, v = random_state(panda, np.random.default_rng(1), spread=0.2)
    cf = gaussqp.Controller(panda, [hand, posture], metric="I", solver="closed-form").compute(q, v, 0.0)
    # direct: min ‖u‖² + w‖q̈ − b_p‖² s.t. J q̈ = b_h, q̈ = M⁻¹(u − h)
    state = panda.update(q, v)
    eh, ep = cf.equations
    Minv = np.linalg.inv(state.M)
    H = np.eye(7) + 0.3 * Minv.T @ Minv
    g = 0.3 * Minv.T @ (ep.b + Minv @ state.h)
    E, e = eh.A @ Minv, eh.b + eh.A @ Minv @ state.h
    K = np.block([[H, E.T], [E, np.zeros((3, 3))]])
    u_direct = np.linalg.solve(K, np.concatenate([g, e]))[:7]
    assert rel(cf.u, u_direct) < 1e-9
    for name in BACKENDS:
        cmd = gaussqp.Controller(panda, [hand, posture], metric="I", solver=name).compute(q, v, 0.0)
        assert rel(cmd.u, cf.u) <= solvers.ACCURACY[name]


def test_joint_limit_rows(panda):
    lim = JointLimits(horizon=0.1)
    lim.bind(panda)
    q = panda.q_rest.copy()
    q[0] = panda.model.upperPositionLimit[0] - 0.01
    v = np.zeros(7)
    v[0] = 0.5
    rows = lim.rows(panda.update(q, v))
    assert rows.hi[0] < 0  # must brake: 2(0.01 − 0.05)/0.01 = −8 rad/s²
    assert rows.hi[0] == pytest.approx(-8.0)


def test_user_inequality_binds(panda):
    """u1 + u2 ≤ 5 on the torques, as a user row on x = (q̈, u)."""
    G = np.zeros((1, 14))
    G[0, 7], G[0, 8] = 1.0, 1.0
    ctrl = figure_eight_controller(panda, "auto", [LinearInequality(G, [5.0], name="sum of u1, u2")])
    q, v = random_state(panda, np.random.default_rng(2), spread=0.2)
    free = figure_eight_controller(panda, "closed-form", []).compute(q, v, 0.0)
    cmd = ctrl.compute(q, v, 0.0)
    assert free.u[0] + free.u[1] > 7.0  # the row binds at this state (measured 7.74 N·m unbounded)
    assert cmd.path != "closed-form" and cmd.u[0] + cmd.u[1] == pytest.approx(5.0, abs=1e-9)  # on the row
    assert cmd.residuals["hand"] < 1e-12  # the task is still met (measured 1.7e-16)
    # where it does not bind (seed 4: −4.6 N·m unbounded), the closed form is the answer
    q, v = random_state(panda, np.random.default_rng(4), spread=0.2)
    free = figure_eight_controller(panda, "closed-form", []).compute(q, v, 0.0)
    cmd = figure_eight_controller(panda, "auto", [LinearInequality(G, [5.0], name="sum of u1, u2")]).compute(q, v, 0.0)
    assert free.u[0] + free.u[1] < 5.0 and cmd.path == "closed-form" and np.array_equal(cmd.u, free.u)


def test_muscle_arm_closed_form_pushes_qp_pulls():
    """The closed form asks for negative muscle forces; the QP with 0 ≤ u does not; both meet the task."""
    arm = gaussqp.load_robot("muscle_arm")
    np.testing.assert_allclose(arm.D, [[-0.04, 0.04, 0, 0], [0, 0, -0.03, 0.03]])
    hand = gaussqp.FramePositionTask("hand", [0.35, 0.25], kp=50, axes="xz", name="hand")
    q, v = np.array([0.3, 1.2]), np.zeros(2)
    cf = gaussqp.Controller(arm, [hand], metric="I", joint_law=gaussqp.GravityCompensation(),
                            solver="closed-form").compute(q, v, 0.0)
    assert cf.u.min() < 0  # some muscle would have to push
    bounded = gaussqp.Controller(arm, [hand], metric="I", joint_law=gaussqp.GravityCompensation(),
                                 constraints=[TorqueBounds()])
    cmd = bounded.compute(q, v, 0.0)
    assert cmd.path != "closed-form"
    assert cmd.u.min() >= -1e-7 and cmd.u.max() <= 800 + 1e-6
    assert cf.residuals["hand"] < 1e-8 and cmd.residuals["hand"] < 1e-6
    np.testing.assert_allclose(arm.D @ cmd.u, arm.D @ cf.u, rtol=1e-6, atol=1e-6)  # same joint torques


def test_muscle_arm_closed_loop_pulls_only():
    """Closed loop with the QP: the hand tracks its circle and no muscle ever pushes."""
    from gaussqp.apps.bench import MUSCLE_START, muscle_arm_circle

    arm = gaussqp.load_robot("muscle_arm")
    circle, v0 = muscle_arm_circle(arm)
    task = gaussqp.FramePositionTask("hand", circle, kp=100, axes="xz", name="hand")
    ctrl = gaussqp.Controller(arm, [task], metric="I", joint_law=gaussqp.GravityCompensation(),
                              constraints=[TorqueBounds()])
    res = gaussqp.simulate(ctrl, 2.0, q0=MUSCLE_START, v0=v0)
    assert res.u.min() >= -1e-9 and res.u.max() <= 800.0
    assert res.rms_task_error < 1e-3


def test_bench_solvers_cli_small(tmp_path, capsys):
    import json

    from gaussqp.apps.cli import main

    out, png = tmp_path / "solvers.json", tmp_path / "solvers.png"
    assert main(["bench", "solvers", "--states", "8", "--repeats", "1", "--json", str(out), "--plot", str(png)]) == 0
    rows = json.loads(out.read_text())
    assert {r["solver"] for r in rows} >= {"closed-form", "auto", "daqp-native", "proxsuite"}
    assert len({r["problem"] for r in rows}) == 3
    assert all(r["failures"] == 0 for r in rows)
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_muscle_arm_joint_tracking_eq22_and_bounded():
    """Joint-space tracking through D on the shipped muscle arm: the controller with N = I and
    u1 = 0 is eq. (22); with 0 ≤ u the QP meets the same joint accelerations with pulling muscles."""
    import pinocchio as pin

    arm = gaussqp.load_robot("muscle_arm")
    target = gaussqp.Sinusoid([0.3, 1.2], 0.2, period=2.0)
    task = gaussqp.JointTrajectoryTask(target, kp=100, kd=20, name="joints")
    q, v, t = np.array([0.25, 1.1]), np.array([0.1, -0.2]), 0.4
    cf = gaussqp.Controller(arm, [task], metric="I", solver="closed-form").compute(q, v, t)
    data = arm.model.createData()
    M = pin.crba(arm.model, data, q)
    h = pin.nonLinearEffects(arm.model, data, q, v)
    s = target(t)
    printed = np.linalg.pinv(arm.D) @ (M @ (s.acc + 20 * (s.vel - v) + 100 * (s.pos - q)) + h)  # eq. (22)
    assert rel(cf.u, printed) < 1e-9
    assert cf.u.min() < 0
    bounded = gaussqp.Controller(arm, [task], metric="I", constraints=[TorqueBounds()]).compute(q, v, t)
    assert bounded.u.min() >= -1e-9
    np.testing.assert_allclose(bounded.qdd, cf.qdd, rtol=1e-7, atol=1e-7)

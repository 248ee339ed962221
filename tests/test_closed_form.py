"""Theorem 1 and 3 (with an actuation matrix) against an independent KKT solve."""

import numpy as np
import pytest
from conftest import examples
from hypothesis import given, settings
from hypothesis import strategies as st

import gaussqp
from gaussqp import closed_form


def spd(rng, n, cond=1e3):
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ np.diag(np.geomspace(1.0, cond, n) * rng.uniform(0.5, 2.0)) @ Q.T


def kkt_reference(M, F, A, b, N, u1, D):
    """Independent answer by the null-space method on the optimality (KKT) conditions.

    The constraint is C u = d with C = A M⁻¹ D, d = b − A M⁻¹ F. With the SVD C = U S Vᵀ
    (numpy's, not the library's), reachable d' = C C⁺ d, a particular solution u_p = C⁺ d and
    a basis Z of null(C); stationarity of (u − u1)ᵀ N (u − u1) on u_p + Z w gives
    ZᵀN Z w = ZᵀN (u1 − u_p).
    """
    C = A @ np.linalg.solve(M, D)
    d = b - A @ np.linalg.solve(M, F)
    U, s, Vt = np.linalg.svd(C)
    r = int(np.sum(s > 1e-10 * s[0]))
    u_p = Vt[:r].T @ ((U[:, :r].T @ d) / s[:r])
    Z = Vt[r:].T
    if Z.shape[1] == 0:
        return u_p
    w = np.linalg.solve(Z.T @ N @ Z, Z.T @ N @ (u1 - u_p))
    return u_p + Z @ w


def assert_close(u, ref, rtol):
    """Vector agreement relative to the size of the answer."""
    assert np.linalg.norm(u - ref) <= rtol * max(1.0, np.linalg.norm(ref)), (u, ref)


@st.composite
def problems(draw, rank_deficient=False, actuated=False):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(2, 7))
    k = draw(st.integers(1, n))
    m = n + draw(st.integers(1, 3)) if actuated else n
    M = spd(rng, n)
    F = rng.normal(size=n)
    A = rng.normal(size=(k, n))
    if rank_deficient and k >= 2:
        A[-1] = A[0] * rng.uniform(-2, 2)  # a repeated direction: rank k - 1
    b = rng.normal(size=k)
    N = spd(rng, m, cond=1e2)
    u1 = rng.normal(size=m)
    D = rng.normal(size=(n, m)) if actuated else np.eye(n)
    return M, F, A, b, N, u1, D


@settings(max_examples=examples(60), deadline=None)
@given(problems())
def test_full_rank_matches_kkt(p):
    M, F, A, b, N, u1, D = p
    u = closed_form(M, F, A, b, N=N, u1=u1)
    # measured: ≤ 1.8e-10 on 300 random problems, but 4.3e-9 where the wide search met an
    # ill-conditioned A M⁻¹ (an answer of size 3e6): the reference's own rounding, cond × ε
    assert_close(u, kkt_reference(*p), 1e-8)
    # the task holds: A M⁻¹ (u + F) = b
    np.testing.assert_allclose(A @ np.linalg.solve(M, u + F), b, rtol=1e-8, atol=1e-8)


@settings(max_examples=examples(60), deadline=None)
@given(problems(actuated=True))
def test_actuation_matrix_matches_kkt(p):
    M, F, A, b, N, u1, D = p
    u = closed_form(M, F, A, b, N=N, u1=u1, D=D)
    assert_close(u, kkt_reference(*p), 1e-8)
    np.testing.assert_allclose(A @ np.linalg.solve(M, D @ u + F), b, rtol=1e-8, atol=1e-8)


@settings(max_examples=examples(60), deadline=None)
@given(problems(rank_deficient=True))
def test_rank_deficient_matches_kkt_least_squares(p):
    M, F, A, b, N, u1, D = p
    with pytest.warns(gaussqp.TaskResidualWarning) if A.shape[0] >= 2 else _no_warning():
        u = closed_form(M, F, A, b, N=N, u1=u1)
    assert_close(u, kkt_reference(*p), 1e-8)


class _no_warning:
    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("error", gaussqp.TaskResidualWarning)

    def __exit__(self, *exc):
        self._ctx.__exit__(*exc)


def test_defaults_are_identity_metric_zero_u1(rng):
    M, F = spd(rng, 4), rng.normal(size=4)
    A, b = rng.normal(size=(2, 4)), rng.normal(size=2)
    u = closed_form(M, F, A, b)
    ref = kkt_reference(M, F, A, b, np.eye(4), np.zeros(4), np.eye(4))
    np.testing.assert_allclose(u, ref, rtol=1e-8, atol=1e-10)


def test_inconsistent_task_reports_residual_and_exact_raises(rng):
    M, F = spd(rng, 3), rng.normal(size=3)
    A = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    b = np.array([1.0, 2.0])  # x = 1 and x = 2: the best is x = 1.5, residual √0.5
    with pytest.warns(gaussqp.TaskResidualWarning, match="residual"):
        u = closed_form(M, F, A, b)
    qdd = np.linalg.solve(M, u + F)
    assert qdd[0] == pytest.approx(1.5)
    with pytest.raises(gaussqp.InfeasibleTaskError) as err:
        closed_form(M, F, A, b, exact=True)
    assert err.value.residual == pytest.approx(np.sqrt(0.5))


def test_theorem3_null_space_part_is_N_orthogonal_and_task_free(rng):
    """u = u_task + u_null (eq. 12): u_nullᵀ N u_task = 0 and A M⁻¹ u_null = 0."""
    n, k = 6, 3
    M, F, N = spd(rng, n), rng.normal(size=n), spd(rng, n)
    A, b, u1 = rng.normal(size=(k, n)), rng.normal(size=k), rng.normal(size=n)
    u = closed_form(M, F, A, b, N=N, u1=u1)
    u_task = closed_form(M, F, A, b, N=N)  # Theorem 1: the task part
    u_null = u - u_task
    assert abs(u_null @ N @ u_task) < 1e-9 * np.linalg.norm(u_null) * np.linalg.norm(N @ u_task)
    np.testing.assert_allclose(A @ np.linalg.solve(M, u_null), 0.0, atol=1e-10)
    # and u_null is exactly the projected u1 of eq. (12): (I − L B⁺ A M⁻¹) u1 with L = N^{-1/2}
    w, V = np.linalg.eigh(N)
    L = V @ np.diag(w**-0.5) @ V.T
    B = A @ np.linalg.solve(M, L)
    np.testing.assert_allclose(u_null, u1 - L @ np.linalg.pinv(B) @ A @ np.linalg.solve(M, u1), rtol=1e-8, atol=1e-10)


def test_symmetric_root_and_cholesky_factor_agree(rng):
    """Eq. (6) with N^{-1/2} equals the factor form L (A M⁻¹ L)⁺ r for L = chol(N⁻¹)."""
    n, k = 5, 2
    M, F, N = spd(rng, n), rng.normal(size=n), spd(rng, n)
    A, b = rng.normal(size=(k, n)), rng.normal(size=k)
    w, V = np.linalg.eigh(N)
    root = V @ np.diag(w**-0.5) @ V.T
    printed = root @ np.linalg.pinv(A @ np.linalg.solve(M, root)) @ (b - A @ np.linalg.solve(M, F))
    np.testing.assert_allclose(closed_form(M, F, A, b, N=N), printed, rtol=1e-8)


def test_plant_meets_task_through_aba(panda, rng):
    """A q̈ = b holds when the controller's torques drive Pinocchio's forward dynamics."""
    import pinocchio as pin
    from conftest import random_state

    hand = panda.frame_id("panda_hand")
    for metric in ("M^-2", "M^-1", "I"):
        task = gaussqp.FramePositionTask("panda_hand", gaussqp.figure_eight([0.3, 0.0, 0.5], 4.0), kp=100)
        ctrl = gaussqp.Controller(panda, [task], metric=metric, joint_law=gaussqp.paper_joint_law())
        for _ in range(5):
            q, v = random_state(panda, rng)
            cmd = ctrl.compute(q, v, 0.7)
            a = pin.aba(panda.model, panda.model.createData(), q, v, cmd.u)
            eq = cmd.equations[0]
            np.testing.assert_allclose(eq.A @ a, eq.b, rtol=1e-8, atol=1e-8)
            np.testing.assert_allclose(a, cmd.qdd, rtol=1e-8, atol=1e-8)
            assert cmd.residuals["panda_hand"] < 1e-8
            assert hand >= 0

"""The compiled kernels against independent references (LAPACK through numpy, finite differences)."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from gaussqp import Controller, GravityCompensation, NonFiniteError, kernels, load_robot
from gaussqp.joint_laws import JointLaw
from gaussqp.linalg import SPDSolver, pinv_solve
from gaussqp.tasks import FramePositionTask


def _lapack_pinv_solve(a, rhs, rcond):
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    keep = s > rcond * s[0]
    return (vt[keep].T / s[keep]) @ (u[:, keep].T @ rhs), int(keep.sum())


@settings(max_examples=examples(60), deadline=None)
@given(k=st.integers(1, 9), m=st.integers(1, 9), deficient=st.integers(0, 3), seed=st.integers(0, 2**31))
def test_jacobi_pseudo_inverse_matches_lapack_on_wide_tall_and_rank_deficient_matrices(k, m, deficient, seed):
    rng = np.random.default_rng(seed)
    r = max(1, min(k, m) - deficient)
    a = rng.standard_normal((k, r)) @ rng.standard_normal((r, m)) * 10.0 ** rng.uniform(-3, 3)
    rhs = rng.standard_normal((k, 2))
    z, rank = pinv_solve(a, rhs, 1e-10)
    ref, ref_rank = _lapack_pinv_solve(a, rhs, 1e-10)
    assert rank == ref_rank == r
    # the minimum-norm least-squares answer: the same to rounding relative to its size
    assert np.allclose(z, ref, rtol=0, atol=1e-9 * (1 + np.abs(ref).max()))


def test_jacobi_converges_on_badly_scaled_columns():
    """Found by the 100-seed sweep: a tolerance of ε alone let a well-conditioned 3 × 7 product
    rotate forever at rounding level (60 sweeps, no answer). That tick's arrays (M's factor, F, A,
    b, L = M, u1; tests/data/jacobi_cycling.npz, where the old tolerance returns NO_CONVERGENCE),
    then columns scaled over 16 decades."""
    z = np.load(Path(__file__).parent / "data" / "jacobi_cycling.npz")
    u, qdd, err, residual, rank, status = kernels.theorem3(z["r"], z["F"], z["A"], z["b"], z["L"], z["u1"],
                                                           np.zeros((0, 0)), 1e-10)
    assert status == kernels.OK and rank == 3 and residual < 1e-12 * (1 + np.abs(z["b"]).max())
    rng = np.random.default_rng(0)
    for _ in range(3000):
        k, m = rng.integers(1, 10, 2)
        a = rng.standard_normal((k, m)) * 10.0 ** rng.uniform(-8, 8, (1, m))
        z, rank, status = kernels.pinv_solve(a, rng.standard_normal((k, 1)), 1e-10, -1.0)
        assert status == kernels.OK


def test_pseudo_inverse_cut_off_is_relative_and_scale_makes_noise_rank_zero():
    a = np.diag([1.0, 1e-9, 1e-11])
    assert pinv_solve(a, np.ones(3), 1e-10)[1] == 2  # 1e-11 is below 1e-10 · σ_max, 1e-9 is not
    noise = np.full((2, 3), 1e-17)
    assert pinv_solve(noise, np.ones(2), 1e-10)[1] == 1  # full rank relative to its own size…
    z, rank = pinv_solve(noise, np.ones(2), 1e-10, scale=1.0)  # …but noise relative to the product's size
    assert rank == 0 and not z.any()
    assert pinv_solve(np.zeros((0, 3)), np.zeros(0), 1e-10)[1] == 0


def test_pseudo_inverse_of_a_non_finite_matrix_is_an_error_not_nan():
    with pytest.raises(NonFiniteError):
        pinv_solve(np.array([[1.0, np.inf]]), np.ones(1), 1e-10)


def test_cholesky_matches_lapack_and_refuses_indefinite():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((38, 38))
    a = x @ x.T + 1e-3 * np.eye(38)
    r, status = kernels.cholesky(a)
    assert status == kernels.OK
    assert np.allclose(r, np.linalg.cholesky(a), rtol=0, atol=1e-12 * np.abs(a).max())
    rhs = rng.standard_normal((38, 5))
    assert np.allclose(SPDSolver(a).solve(rhs), np.linalg.solve(a, rhs), rtol=1e-8, atol=1e-10)
    assert np.allclose(SPDSolver(a).solve(rhs[:, 0]), np.linalg.solve(a, rhs[:, 0]), rtol=1e-8, atol=1e-10)
    assert kernels.cholesky(np.diag([1.0, -1e-12]))[1] == kernels.NOT_PD
    assert kernels.cholesky(np.diag([1.0, np.nan]))[1] == kernels.NOT_PD


def test_rk4_sums_are_the_classical_weights():
    rng = np.random.default_rng(0)
    v = [rng.standard_normal(4) for _ in range(4)]
    a = [rng.standard_normal(4) for _ in range(4)]
    dq, vn = kernels.rk4_combine(0.01, *v, *a)
    assert np.allclose(dq, 0.01 / 6 * (v[0] + 2 * v[1] + 2 * v[2] + v[3]), rtol=1e-15, atol=1e-18)
    assert np.allclose(vn, v[0] + 0.01 / 6 * (a[0] + 2 * a[1] + 2 * a[2] + a[3]), rtol=1e-15, atol=1e-18)


@pytest.mark.parametrize("name", ["panda", "talos"])
def test_drift_after_update_is_the_zero_acceleration_pass(name):
    """``Robot.update``'s single ``computeAllTerms`` leaves ``J̇ q̇`` at ``q̈ = 0`` for every frame:
    the same numbers as an explicit ``forwardKinematics(q, v, 0)``, and the finite difference of
    ``J(q(t)) q̇``, linear and angular rows."""
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    q = robot.q_rest.copy()
    v = rng.standard_normal(robot.nv)
    robot.update(q, v)
    frames = [f for f in range(robot.model.nframes) if robot.model.frames[f].parentJoint > 1][::7]
    ours = [robot.frame_drift(f).copy() for f in frames]
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(robot.nv))
    for f, d in zip(frames, ours):
        assert np.array_equal(d, pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED).vector)
    eps = 1e-6
    for f, d in zip(frames, ours):
        def jv(s, f=f):
            qs = pin.integrate(model, q, s * v)
            pin.computeJointJacobians(model, data, qs)
            pin.updateFramePlacements(model, data)
            return pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED) @ v
        # classical acceleration of the origin: d/dt (J q̇) at q̈ = 0 (linear rows include ω × v terms
        # of the world-aligned frame exactly as the finite difference does)
        fd = (jv(eps) - jv(-eps)) / (2 * eps)
        assert np.allclose(d, fd, rtol=0, atol=1e-6 * (1 + np.abs(fd).max()))


class _BrokenLaw(JointLaw):
    def torque(self, state):
        return np.full(state.v.size, np.nan)


def test_nan_from_a_joint_law_is_named_on_the_closed_form_path():
    robot = load_robot("panda")
    ctrl = Controller(robot, [FramePositionTask("panda_hand", [0.4, 0.0, 0.5])], "M^-1", _BrokenLaw())
    with pytest.raises(NonFiniteError, match="joint law"):
        ctrl.compute(robot.q_rest, np.zeros(robot.nv), 0.0)
    ok = Controller(robot, [FramePositionTask("panda_hand", [0.4, 0.0, 0.5])], "M^-1", GravityCompensation())
    assert np.all(np.isfinite(ok.compute(robot.q_rest, np.zeros(robot.nv), 0.0).u))


def test_sizes_that_do_not_fit_are_errors_never_reads_past_an_array():
    """The kernels do not check bounds inside their loops: a size that does not fit must be
    refused before (a user trajectory's 2-vector velocity, a joint law of the wrong size)."""
    from gaussqp.errors import ShapeError
    from gaussqp.joint_laws import JointLaw
    from gaussqp.trajectories import Sample, Trajectory

    class Short(Trajectory):
        dim = 3

        def __call__(self, t):
            return Sample(np.zeros(3), np.zeros(2), np.zeros(3))

    class Wrong(JointLaw):
        def torque(self, state):
            return np.zeros(5)

    robot = load_robot("panda")
    with pytest.raises(ShapeError, match="target velocity"):
        Controller(robot, [FramePositionTask("panda_hand", Short())], "M^-1").compute(robot.q_rest, np.zeros(7), 0.0)
    with pytest.raises(ShapeError, match="joint law"):
        Controller(robot, [FramePositionTask("panda_hand", [0.4, 0.0, 0.5])], "M^-1", Wrong()).compute(
            robot.q_rest, np.zeros(7), 0.0)
    E = np.zeros((0, 0))
    status = kernels.theorem3(np.eye(3), np.zeros(3), np.ones((1, 3)), np.ones(2), E, np.zeros(3), E, 1e-10)[-1]
    assert status == kernels.BAD_SHAPE
    assert kernels.attractor(np.zeros(3), np.zeros(2), np.zeros(3), np.eye(3), np.eye(3), np.zeros(3),
                             np.zeros(3)).size == 0
    with pytest.raises(ShapeError):
        SPDSolver(np.eye(3)).solve(np.ones(4))


@settings(max_examples=examples(60), deadline=None)
@given(d=st.integers(1, 12), m=st.integers(1, 12), deficient=st.integers(0, 4), seed=st.integers(0, 2**31))
def test_pivoted_qr_reveals_the_rank_lapack_finds(d, m, deficient, seed):
    """The cascade's column-pivoted QR (kernels.qr_pivoted): x Π = Q R with Q orthogonal and R
    upper triangular with non-increasing |R_ii|; the count of |R_ii| above a relative cut is the
    rank LAPACK's SVD gives; its first columns span x's range (checked by projection)."""
    rng = np.random.default_rng(seed)
    r = max(1, min(d, m) - deficient)
    x = rng.standard_normal((d, r)) @ rng.standard_normal((r, m)) * 10.0 ** rng.uniform(-3, 3)
    q, R, perm = kernels.qr_pivoted(np.ascontiguousarray(x))
    scale = np.abs(x).max()
    np.testing.assert_allclose(q @ R, x[:, perm], atol=1e-12 * scale)
    np.testing.assert_allclose(q.T @ q, np.eye(d), atol=1e-12)
    assert np.all(np.abs(np.tril(R, -1)) == 0.0)
    diag = np.abs(np.diag(R))
    assert np.all(diag[1:] <= diag[:-1] * (1 + 1e-12) + 1e-14 * scale)
    sv = np.linalg.svd(x, compute_uv=False)
    rank = int(np.sum(diag > 1e-10 * sv[0]))
    assert rank == int(np.sum(sv > 1e-10 * sv[0])) == r
    basis = q[:, :rank]
    np.testing.assert_allclose(basis @ (basis.T @ x), x, atol=1e-10 * scale)


def test_the_least_squares_step_of_a_level_matches_lapack():
    """active_set._min_norm: the least-norm least-squares answer of a rank-deficient system and
    the null space left, against numpy's lstsq and SVD."""
    from gaussqp import active_set

    rng = np.random.default_rng(5)
    n = 8
    C = rng.standard_normal((5, 3)) @ rng.standard_normal((3, n))  # rank 3
    e = rng.standard_normal(5)
    w, rank, q = active_set._min_norm(C, e, 1e-10 * np.linalg.norm(C))
    assert rank == 3
    np.testing.assert_allclose(w, np.linalg.lstsq(C, e, rcond=None)[0], atol=1e-10)
    np.testing.assert_allclose(C @ q[:, rank:], 0.0, atol=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_the_active_set_least_squares_is_scipys_bounded_least_squares(seed):
    """active_set._lsi on ``min ‖A x − r‖²`` in a box that binds, from the box's centre, cold:
    the optimum of SciPy's bounded least squares (``lsq_linear``, a different method), its
    working set on the bounds the answer sits on, multipliers of the right sign."""
    from scipy.optimize import lsq_linear

    from gaussqp import active_set

    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 8)), int(rng.integers(1, 10))
    A, r = rng.standard_normal((m, n)), 3.0 * rng.standard_normal(m)
    lo, hi = -rng.uniform(0.1, 1.0, n), rng.uniform(0.1, 1.0, n)
    x, side, mult = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n)
    its, status, stat, *_ = active_set._lsi(A, r, np.eye(n), lo, hi, np.zeros(n, dtype=bool), side, 1e-12,
                                               1e-12, 100, x, mult, False, np.zeros((n, 0)), np.eye(0), 0)
    assert status == active_set.OPTIMAL and stat <= 1e-12 * (1 + np.linalg.norm(A) * np.linalg.norm(r))
    ref = lsq_linear(A, r, bounds=(lo, hi), method="bvls", tol=1e-14)
    cost = lambda y: np.sum((A @ y - r) ** 2)  # noqa: E731
    assert cost(x) <= cost(ref.x) + 1e-10 * (1 + cost(ref.x))
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    np.testing.assert_allclose(x[side == 1], hi[side == 1], atol=1e-12)
    np.testing.assert_allclose(x[side == -1], lo[side == -1], atol=1e-12)
    assert np.all(side * mult >= -1e-9)

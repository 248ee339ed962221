"""The compiled arithmetic of a control tick (numba, cached): Cholesky, its solves, a one-sided
Jacobi SVD for the rank-revealing pseudo-inverse, Theorem 3, the task attractor, the figure
eight, the inertia-shaped PD, the RK4 sums, the condensation of the QP (:func:`condense`), and the
column-pivoted QR and full-rank least squares that the strict-priority solver builds on
(:func:`qr_pivoted`; the solver itself: :mod:`gaussqp.active_set`).

These are *the* implementations — :class:`gaussqp.linalg.SPDSolver`, :func:`gaussqp.linalg.pinv_solve`,
:func:`gaussqp.closed_form.solve` and :meth:`gaussqp.tasks.Task.attractor` call them — not a fast
copy beside a reference one. Each kernel works on float64 arrays and checks their sizes against
each other first (bounds are not checked inside the loops: a size that does not fit returns the
status ``BAD_SHAPE`` or an empty answer instead of reading past an array); it reports failure
through a status code or an empty answer, never by raising inside compiled code; the callers turn
either into a :class:`~gaussqp.GaussQPError`.

Compilation is eager (explicit signatures) and cached on disk (``cache=True``): the first import
after an install compiles (``docs/performance.md``, "Costs of the choice") and says so on stderr
first; every later one loads the cache.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numba as nb
import numpy as np

_EPS = 2.220446049250313e-16
#: Sweeps of the one-sided Jacobi SVD before it gives up (it converges quadratically; 6–10 is usual).
MAX_SWEEPS = 60

#: Status codes returned by the kernels.
OK, NOT_PD, NOT_FINITE, NO_CONVERGENCE, BAD_SHAPE = 0, 1, 2, 3, 4


#: The compiled modules whose caches the first-compile announcement looks for (this one and the
#: hierarchical active-set solver, :mod:`gaussqp.active_set`, which imports it).
_COMPILED = ("kernels", "active_set")


def _announce_first_compile() -> None:
    """One line on stderr when numba's cache of the compiled modules is empty (the first import
    after an install): the compile that follows takes seconds, and silence would look like a hang."""
    from numba.core.caching import FunctionCache

    try:
        folder = Path(FunctionCache(_announce_first_compile)._cache_path)
    except Exception:  # numba's cache locator is internal API: no announcement rather than no import
        return
    if not all(any(folder.glob(f"{stem}.*.nbi")) for stem in _COMPILED):
        print(f"gaussqp: compiling the control kernels once (cache: {folder}); later imports load them",
              file=sys.stderr, flush=True)


_announce_first_compile()

_opts = dict(cache=True, nogil=True, error_model="numpy", boundscheck=False)
#: For the Householder kernels: their inner products may be reassociated (vectorised) and
#: multiply-adds fused — rounding-level differences only; no assumption about NaN or inf.
_fast = dict(_opts, fastmath={"reassoc", "contract"})


@nb.njit("Tuple((f8[:, ::1], i8))(f8[:, :])", **_opts)
def cholesky(a):  # pragma: no cover - compiled
    """Lower factor ``R`` of ``a = R Rᵀ`` (``a`` symmetric; only its lower triangle is read).

    Status ``NOT_PD`` at the first non-positive (or non-finite) pivot."""
    n = a.shape[0]
    r = np.zeros((n, n))
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s -= r[j, k] * r[j, k]
        if not s > 0.0 or not math.isfinite(s):
            return r, NOT_PD
        d = math.sqrt(s)
        r[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= r[i, k] * r[j, k]
            r[i, j] = s / d
    return r, OK


@nb.njit("f8[:, ::1](f8[:, ::1], f8[:, :])", **_opts)
def cho_solve(r, rhs):  # pragma: no cover - compiled
    """``(R Rᵀ)⁻¹ rhs`` by a forward then a backward substitution (``rhs``: ``n × p``), row by row
    so that the inner loop runs along a row of the answer."""
    n, p = rhs.shape
    x = np.empty((n, p))
    for i in range(n):
        for c in range(p):
            x[i, c] = rhs[i, c]
        for k in range(i):
            rik = r[i, k]
            for c in range(p):
                x[i, c] -= rik * x[k, c]
        d = 1.0 / r[i, i]
        for c in range(p):
            x[i, c] *= d
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            rki = r[k, i]
            for c in range(p):
                x[i, c] -= rki * x[k, c]
        d = 1.0 / r[i, i]
        for c in range(p):
            x[i, c] *= d
    return x


@nb.njit("f8[::1](f8[:, ::1], f8[:])", **_opts)
def cho_solve_vector(r, rhs):  # pragma: no cover - compiled
    """``(R Rᵀ)⁻¹ rhs`` for a vector."""
    n = rhs.shape[0]
    x = np.empty(n)
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= r[i, k] * x[k]
        x[i] = s / r[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= r[k, i] * x[k]
        x[i] = s / r[i, i]
    return x


@nb.njit(**_opts)
def _jacobi(x, v):  # pragma: no cover - compiled
    """One-sided (Hestenes) Jacobi: rotate the columns of ``x`` (``p × s``) until they are
    mutually orthogonal, accumulating the rotations in ``v`` (``s × s``, starts as ``I``).
    Afterwards ``x_in V = W`` with orthogonal columns, ``σ_i = ‖W[:, i]‖``. The most accurate
    SVD there is for small dense matrices (Demmel & Veselić 1992): relative accuracy in every σ_i.
    Returns whether it converged within :data:`MAX_SWEEPS`: no pair left with
    ``|w_iᵀ w_j| > p·ε ‖w_i‖ ‖w_j‖`` (a tolerance at rounding level ε alone can cycle forever,
    rotating pairs whose cosine is already rounding noise; LAPACK's ``dgesvj`` uses ``√p·ε``)."""
    p, s = x.shape
    tol = max(p, 1) * _EPS
    for _ in range(MAX_SWEEPS):
        rotated = False
        for i in range(s - 1):
            for j in range(i + 1, s):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for k in range(p):
                    alpha += x[k, i] * x[k, i]
                    beta += x[k, j] * x[k, j]
                    gamma += x[k, i] * x[k, j]
                if gamma == 0.0 or abs(gamma) <= tol * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                for k in range(p):
                    xi = x[k, i]
                    xj = x[k, j]
                    x[k, i] = c * xi - sn * xj
                    x[k, j] = sn * xi + c * xj
                for k in range(s):
                    vi = v[k, i]
                    vj = v[k, j]
                    v[k, i] = c * vi - sn * vj
                    v[k, j] = sn * vi + c * vj
        if not rotated:
            return True
    return False


@nb.njit("Tuple((f8[:, ::1], i8, i8))(f8[:, :], f8[:, :], f8, f8)", **_opts)
def pinv_solve(a, rhs, rcond, scale):  # pragma: no cover - compiled
    """``a⁺ rhs`` (minimum-norm least squares, ``rhs``: ``k × p``), the numerical rank, a status.

    Singular values ``σ_i <= max(rcond · σ_max, rcond · scale)`` count as zero (``scale < 0``:
    no scale, the cut-off is ``rcond · σ_max``); ``σ_max <= rcond · scale`` means rank 0.
    The SVD is a one-sided Jacobi on the smaller dimension's columns."""
    k, m = a.shape
    p = rhs.shape[1]
    out = np.zeros((m, p))
    if k == 0 or m == 0:
        return out, 0, OK
    wide = k <= m
    x = np.ascontiguousarray(a.T) if wide else a.copy()  # orthogonalise min(k, m) columns
    s = x.shape[1]
    v = np.eye(s)
    if not _jacobi(x, v):
        return out, 0, NO_CONVERGENCE
    sig2 = np.empty(s)
    top2 = 0.0
    for i in range(s):
        acc = 0.0
        for j in range(x.shape[0]):
            acc += x[j, i] * x[j, i]
        sig2[i] = acc
        if acc > top2:
            top2 = acc
    if not math.isfinite(top2):
        return out, 0, NOT_FINITE
    top = math.sqrt(top2)
    cut = rcond * top
    if scale >= 0.0:
        if top <= rcond * scale:
            return out, 0, OK
        cut = max(cut, rcond * scale)
    rank = 0
    for i in range(s):
        sig = math.sqrt(sig2[i])
        if not sig > cut:
            continue
        rank += 1
        inv = 1.0 / sig2[i]
        # wide: a = V Wᵀ, a⁺ = W Σ⁻² Vᵀ;  tall: a = W Vᵀ, a⁺ = V Σ⁻² Wᵀ
        for c in range(p):
            if wide:
                proj = 0.0
                for j in range(k):
                    proj += v[j, i] * rhs[j, c]
                proj *= inv
                for j in range(m):
                    out[j, c] += x[j, i] * proj
            else:
                proj = 0.0
                for j in range(k):
                    proj += x[j, i] * rhs[j, c]
                proj *= inv
                for j in range(m):
                    out[j, c] += v[j, i] * proj
    return out, rank, OK


@nb.njit(**_opts)
def _matmul(a, b):  # pragma: no cover - compiled
    """``a b`` by loops: for the tick's small matrices cheaper than a BLAS call."""
    n, k = a.shape
    p = b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for j in range(k):
            aij = a[i, j]
            if aij != 0.0:
                for c in range(p):
                    out[i, c] += aij * b[j, c]
    return out


@nb.njit(**_opts)
def _matvec(a, x):  # pragma: no cover - compiled
    n, k = a.shape
    out = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for j in range(k):
            acc += a[i, j] * x[j]
        out[i] = acc
    return out


@nb.njit(**_opts)
def _norm2(a):  # pragma: no cover - compiled
    acc = 0.0
    for x in a.flat:
        acc += x * x
    return acc


@nb.njit("Tuple((f8[::1], f8[::1], f8[::1], f8, i8, i8))"
         "(f8[:, ::1], f8[:], f8[:, :], f8[:], f8[:, :], f8[:], f8[:, :], f8)", **_opts)
def theorem3(r, F, A, b, L, u1, D, rcond):  # pragma: no cover - compiled
    """Theorem 3 (eq. 12, with eq. 19's ``D`` and a factor ``L Lᵀ = N⁻¹``)::

        u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))

    ``r``: the lower Cholesky factor of ``M``; an empty (0 × 0) ``L`` or ``D`` stands for the
    identity. Returns ``u``, ``q̈ = M⁻¹ (D u + F)``, the task error ``A q̈ − b``, its norm, the
    rank of ``A M⁻¹ D L`` and a status (``NOT_FINITE`` if any output is not finite).
    The pseudo-inverse's cut-off is relative to ``max(σ_max, ‖A M⁻¹‖_F ‖D L‖_F)`` — the size the
    product would have without cancellation (:func:`pinv_solve`)."""
    n = F.shape[0]
    k = A.shape[0]
    has_d = D.shape[0] > 0
    has_l = L.shape[0] > 0
    m = D.shape[1] if has_d else n
    if (r.shape[0] != n or r.shape[1] != n or A.shape[1] != n or b.shape[0] != k or u1.shape[0] != m
            or (has_d and D.shape[0] != n) or (has_l and (L.shape[0] != m or L.shape[1] != m))):
        empty = np.zeros(0)
        return empty, empty, empty, 0.0, 0, BAD_SHAPE
    amt = cho_solve(r, A.T)  # (A M⁻¹)ᵀ = M⁻¹ Aᵀ, n × k (M symmetric)
    f = F + (_matvec(D, u1) if has_d else u1)
    res = np.empty((k, 1))  # b − A M⁻¹ f
    for i in range(k):
        acc = b[i]
        for j in range(n):
            acc -= amt[j, i] * f[j]
        res[i, 0] = acc
    B = amt.T.copy()
    if has_d:
        B = _matmul(B, D)
    if has_l:
        B = _matmul(B, L)
    if has_d and has_l:
        dl2 = _norm2(_matmul(D, L))
    elif has_d:
        dl2 = _norm2(D)
    elif has_l:
        dl2 = _norm2(L)
    else:
        dl2 = float(n)
    z2, rank, status = pinv_solve(B, res, rcond, math.sqrt(_norm2(amt) * dl2))
    z = z2[:, 0].copy()
    u = u1 + (_matvec(L, z) if has_l else z)
    qdd = cho_solve_vector(r, (_matvec(D, u) if has_d else u) + F)
    err = _matvec(B, z) - res[:, 0]
    residual = math.sqrt(_norm2(err))
    if status == OK and not (math.isfinite(residual) and math.isfinite(np.sum(u)) and math.isfinite(np.sum(qdd))):
        status = NOT_FINITE
    return u, qdd, err, residual, rank, status


@nb.njit("f8[::1](f8[:], f8[:], f8[:], f8[:, :], f8[:, :], f8[:], f8[:])", **_opts)
def attractor(acc, vel, error, Kp, Kd, velocity, drift):  # pragma: no cover - compiled
    """Eq. (9) minus the drift: ``b = ẍ_d + K_D (ẋ_d − ẋ) + K_P e − J̇ q̇`` (empty if the sizes
    do not all match ``acc``'s)."""
    k = acc.shape[0]
    if (vel.shape[0] != k or error.shape[0] != k or velocity.shape[0] != k or drift.shape[0] != k
            or Kp.shape[0] != k or Kp.shape[1] != k or Kd.shape[0] != k or Kd.shape[1] != k):
        return np.zeros(0)
    b = np.empty(k)
    for i in range(k):
        acc_i = acc[i] - drift[i]
        for j in range(k):
            acc_i += Kd[i, j] * (vel[j] - velocity[j]) + Kp[i, j] * error[j]
        b[i] = acc_i
    return b


@nb.njit("f8[:, ::1](f8, f8, f8[:], f8[:, :])", **_opts)
def figure_eight(t, w, center, basis):  # pragma: no cover - compiled
    """Rows: position, velocity, acceleration of ``c + sin(2ωt) h + sin(ωt) v`` (``basis`` rows
    ``h`` and ``v``: the half-width and half-height axes)."""
    s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
    coef = ((s2, s1), (2 * w * c2, w * c1), (-4 * w * w * s2, -w * w * s1))
    out = np.empty((3, center.shape[0]))
    for r in range(3):
        a, b = coef[r]
        for i in range(center.shape[0]):
            out[r, i] = a * basis[0, i] + b * basis[1, i] + (center[i] if r == 0 else 0.0)
    return out


@nb.njit("f8[::1](f8[:, :], f8[:], f8[:], f8, f8)", **_opts)
def inertia_pd(M, error, v, kp, kd):  # pragma: no cover - compiled
    """``M (k_P e − k_D q̇)``: a joint-space PD shaped by the inertia (the evaluation's ``u0``);
    empty if the sizes do not match."""
    n = v.shape[0]
    if M.shape[0] != n or M.shape[1] != n or error.shape[0] != n:
        return np.zeros(0)
    out = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * (kp * error[j] - kd * v[j])
        out[i] = acc
    return out


@nb.njit("Tuple((f8[::1], f8[::1]))(f8, f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:])", **_opts)
def rk4_combine(h, v1, v2, v3, v4, a1, a2, a3, a4):  # pragma: no cover - compiled
    """The classical Runge–Kutta step's weighted sums: ``Δq = h/6 (v1 + 2v2 + 2v3 + v4)`` (a
    tangent vector, integrated on the configuration manifold by the caller) and
    ``v⁺ = v1 + h/6 (a1 + 2a2 + 2a3 + a4)``."""
    n = v1.shape[0]
    dq = np.empty(n)
    v_next = np.empty(n)
    w = h / 6.0
    for i in range(n):
        dq[i] = w * (v1[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
        v_next[i] = v1[i] + w * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])
    return dq, v_next


@nb.njit("b1(f8[:])", **_opts)
def finite(x):  # pragma: no cover - compiled
    """Whether every entry is finite (no overflow, no warning, stops at the first NaN or inf)."""
    for value in x:
        if not math.isfinite(value):
            return False
    return True


# -- Householder QR with column pivoting, least squares (gaussqp.active_set builds on them) -----
@nb.njit(**_fast)
def _reflector(x, j, v):  # pragma: no cover - compiled
    """The Householder vector ``v[j:]`` that maps ``x[j:]`` onto ``∓‖x[j:]‖ e_j`` (sign against
    ``x[j]``, no cancellation); returns ``vᵀv``, 0 when ``x[j:]`` is zero (nothing to reflect)."""
    s = 0.0
    for i in range(j, x.shape[0]):
        s += x[i] * x[i]
    if s == 0.0:
        return 0.0
    alpha = -math.sqrt(s) if x[j] >= 0.0 else math.sqrt(s)
    for i in range(j, x.shape[0]):
        v[i] = x[i]
    v[j] -= alpha
    return s - x[j] * x[j] + v[j] * v[j]


@nb.njit(**_fast)
def _reflect(v, vv, j, x):  # pragma: no cover - compiled
    """``x ← (I − 2 v vᵀ / vᵀv) x`` on entries ``j…`` (``v`` from :func:`_reflector`)."""
    s = 0.0
    for i in range(j, x.shape[0]):
        s += v[i] * x[i]
    f = 2.0 * s / vv
    for i in range(j, x.shape[0]):
        x[i] -= f * v[i]


@nb.njit(**_fast)
def pivot(rt, norms, perm, j):  # pragma: no cover - compiled
    """Column pivoting at step ``j``: the remaining column of largest (downdated) norm swapped
    into place ``j`` (columns held as rows of ``rt``, with their norms and the permutation);
    returns the column it came from."""
    p = j
    for c in range(j + 1, norms.shape[0]):
        if norms[c] > norms[p]:
            p = c
    if p != j:
        for i in range(rt.shape[1]):
            rt[j, i], rt[p, i] = rt[p, i], rt[j, i]
        perm[j], perm[p] = perm[p], perm[j]
        norms[j], norms[p] = norms[p], norms[j]
    return p


@nb.njit(**_fast)
def row_norms(a):  # pragma: no cover - compiled
    """The Euclidean norm of each row of ``a``."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += a[i, j] * a[i, j]
        out[i] = math.sqrt(s)
    return out


@nb.njit("Tuple((f8[:, ::1], f8[:, ::1], i8[::1]))(f8[:, ::1])", **_fast)
def qr_pivoted(x):  # pragma: no cover - compiled
    """Householder QR with column pivoting, ``x Π = Q R`` (``x``: ``d × m``): returns ``Q``
    (``d × d``, orthogonal), ``R`` (``d × m``, upper triangular, ``|R_ii|`` non-increasing) and
    the permutation (``Π = I[:, perm]``). Column norms are downdated and recomputed whenever
    cancellation makes the downdate unreliable (LAPACK's ``dgeqp3`` rule). Columns are held as
    rows of ``xᵀ`` and ``Qᵀ`` so that every inner loop runs along contiguous memory."""
    d, m = x.shape
    rt = np.ascontiguousarray(x.T).copy()  # rt[c] is column c of R
    qt = np.eye(d)  # qt[i] is column i of Q
    perm = np.arange(m)
    norms = np.empty(m)
    for c in range(m):
        s = 0.0
        for i in range(d):
            s += rt[c, i] * rt[c, i]
        norms[c] = s
    exact = norms.copy()
    v = np.empty(d)
    w = np.empty(d)
    for j in range(min(d, m)):
        p = pivot(rt, norms, perm, j)
        if p != j:
            exact[j], exact[p] = exact[p], exact[j]
        vv = _reflector(rt[j], j, v)
        if vv == 0.0:
            break
        for c in range(j, m):
            _reflect(v, vv, j, rt[c])
        for i in range(d):  # Q ← Q H_j (rows j.. of Qᵀ), along contiguous rows of Qᵀ
            w[i] = 0.0
        for k in range(j, d):
            vk = v[k]
            for i in range(d):
                w[i] += qt[k, i] * vk
        for k in range(j, d):
            fk = 2.0 * v[k] / vv
            for i in range(d):
                qt[k, i] -= fk * w[i]
        for i in range(j + 1, d):
            rt[j, i] = 0.0
        for c in range(j + 1, m):  # downdate the remaining columns' norms below row j
            norms[c] -= rt[c, j] * rt[c, j]
            if norms[c] <= 1e-8 * exact[c]:
                s = 0.0
                for i in range(j + 1, d):
                    s += rt[c, i] * rt[c, i]
                norms[c] = s
                exact[c] = s
    return np.ascontiguousarray(qt.T), np.ascontiguousarray(rt.T), perm


@nb.njit(**_fast)
def _full_rank_lstsq(a, b):  # pragma: no cover - compiled
    """``argmin ‖a w − b‖`` for ``a`` (``m × k``, ``m ≥ k``) of full column rank: Householder
    reflections applied to ``a`` and ``b`` as they are made (no ``Q`` formed), then ``R w = Qᵀb``."""
    m, k = a.shape
    r = a.copy()
    c = b.copy()
    v = np.empty(m)
    for j in range(k):
        vv = _reflector(r[:, j], j, v)
        if vv == 0.0:
            continue
        for col in range(j, k):
            _reflect(v, vv, j, r[:, col])
        _reflect(v, vv, j, c)
    return back_substitute(r, c, k)


@nb.njit(**_fast)
def back_substitute(r, b, k):  # pragma: no cover - compiled
    """``w`` with ``R w = b`` for the leading ``k × k`` upper triangle of ``r``."""
    w = np.zeros(k)
    for i in range(k - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, k):
            s -= r[i, j] * w[j]
        w[i] = s / r[i, i]
    return w


# -- the condensation of one tick (gaussqp.qp.build) ---------------------------------------------
@nb.njit("Tuple((f8[:, ::1], f8[::1], f8[::1], f8[:, ::1], f8[:, ::1], f8[::1], f8[::1], i8))(f8[:, ::1], f8[:],"
         " f8[:, :], f8[:, :], f8[:], f8[:, :], f8[:, :], f8[:], f8)", **_opts)
def condense(r, rhs0, DL, Jc, gamma, Aq, Af, b, pivot_rcond):  # pragma: no cover - compiled
    """The condensed maps of one tick and every task's rows on ``z`` (:mod:`gaussqp.qp`).

    With ``M = R Rᵀ`` (``r``), ``q̈ = q̈0 + Y z``: ``Y = M⁻¹ D L`` (``DL``), ``q̈0 = M⁻¹ (F + D u1)``
    (``rhs0``). Closures / contacts ``J_c q̈ = γ`` (independent rows) are projected:
    ``W = M⁻¹ J_cᵀ``, ``S = J_c W`` (Cholesky; status ``NOT_PD`` unless clearly definite — every
    squared pivot ≥ ``pivot_rcond · max diag S`` — the caller then reduces the rows first),
    ``λ0 = S⁻¹(γ − J_c q̈0)``, ``Λ = −S⁻¹ J_c Y``, and ``q̈0 += W λ0``, ``Y += W Λ``. Task rows
    ``A_q q̈ + A_f f = b`` (``f = λ0 + Λ z``) become ``C = A_q Y + A_f Λ``, ``e = b − A_q q̈0 − A_f λ0``.
    Returns ``(Y, q̈0, λ0, Λ, C, e, size, status)``; ``size[i]`` is the size row ``i`` of ``C``
    would have without cancellation, ``‖A_q[i]‖ ‖Y‖_F + ‖A_f[i]‖ ‖Λ‖_F`` (rank decisions' scale)."""
    n = r.shape[0]
    m = DL.shape[1]
    nc = Jc.shape[0]
    T = b.shape[0]
    if (r.shape[1] != n or rhs0.shape[0] != n or DL.shape[0] != n or Jc.shape[1] != n or gamma.shape[0] != nc
            or Aq.shape[0] != T or Aq.shape[1] != n or Af.shape[0] != T or Af.shape[1] != nc):
        return (np.zeros((0, 0)), np.zeros(0), np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0),
                np.zeros(0), BAD_SHAPE)
    Y = cho_solve(r, DL)
    qdd0 = cho_solve_vector(r, rhs0)
    lam0 = np.zeros(nc)
    Lam = np.zeros((nc, m))
    if nc:
        Jcc = np.ascontiguousarray(Jc)
        W = cho_solve(r, np.ascontiguousarray(Jcc.T))
        S = np.dot(Jcc, W)
        rs, status = cholesky(S)
        if status != OK:
            return Y, qdd0, lam0, Lam, np.zeros((0, 0)), np.zeros(0), np.zeros(0), NOT_PD
        top = 0.0
        low = np.inf
        for i in range(nc):
            top = max(top, S[i, i])
            low = min(low, rs[i, i] * rs[i, i])
        if low < pivot_rcond * top:
            return Y, qdd0, lam0, Lam, np.zeros((0, 0)), np.zeros(0), np.zeros(0), NOT_PD
        lam0 = cho_solve_vector(rs, gamma - np.dot(Jcc, qdd0))
        Lam = -cho_solve(rs, np.dot(Jcc, Y))
        qdd0 = qdd0 + np.dot(W, lam0)
        Y = Y + np.dot(W, Lam)
    Aqc = np.ascontiguousarray(Aq)
    C = np.dot(Aqc, Y)
    e = b - np.dot(Aqc, qdd0)
    if nc:
        Afc = np.ascontiguousarray(Af)
        C = C + np.dot(Afc, Lam)
        e = e - np.dot(Afc, lam0)
    y_size = math.sqrt(_norm2(Y))
    lam_size = math.sqrt(_norm2(Lam))
    size = np.empty(T)
    for i in range(T):
        sq = 0.0
        for j in range(n):
            sq += Aq[i, j] * Aq[i, j]
        sf = 0.0
        for j in range(nc):
            sf += Af[i, j] * Af[i, j]
        size[i] = math.sqrt(sq) * y_size + math.sqrt(sf) * lam_size
    if not (finite(Y.ravel()) and finite(qdd0) and finite(C.ravel()) and finite(e)):
        return Y, qdd0, lam0, Lam, C, e, size, NOT_FINITE
    return Y, qdd0, lam0, Lam, C, e, size, OK

"""The compiled hierarchical least-squares solver: strict priorities with inequalities at any level.

One call per tick (:func:`hlsq`) solves, on the condensed variable ``z`` (:mod:`gaussqp.qp`)::

    hard:     E z = e,   lo ≤ G z ≤ hi       (rows of G with ``level[i] = −1``)
    level k:  minimise ‖C_k z − e_k‖² + Σ_{i: level[i] = k} dist(G_i z, [lo_i, hi_i])² / ‖G_i‖²
              among the optima of the levels above
    last:     minimise ½ zᵀ P z  (the paper's effort, P = 2 I on the metric's coordinates)

Method (Kanoun, Lamiraux & Wieber 2011; Escande, Mansard & Wieber, IJRR 2014, §3–4, here as a
cascade of primal active-set solves, each on the null space of the levels above):

1. ``z₀ = E⁺ e`` (least norm) and ``Z`` an orthonormal basis of ``null(E)``, from a column-pivoted
   QR of ``Eᵀ``.
2. *Phase 1* — if ``z₀`` leaves a hard inequality, the rows it leaves get slack variables and
   their violation is minimised under the rows it meets (which stay met): the minimum is zero
   exactly when the hard rows have a common point (a point of the full set keeps the met rows
   and zeroes the slacks). A positive minimum is returned as ``INFEASIBLE`` with the rows
   involved flagged; the caller names them.
3. Each level, then the effort, is one least-squares problem with inequalities on ``y``
   (``z = z_k + Z_k y``) solved by :func:`_lsi`, a primal active-set method (Nocedal & Wright,
   *Numerical Optimization*, Alg. 16.3, with least-norm steps for a semi-definite objective,
   Björck 1996 §5.2): every iterate is feasible for every row kept, the working set is linearly
   independent, each step is the least-norm minimiser on the working set's null space (a
   column-pivoted QR of ``C N`` cut at ``rcond`` of the level's scale), and multipliers of the
   wrong sign leave it. A level's own inequality rows get one slack each (``g y − s ≤ hi``,
   ``g y + s ≥ lo``, ``s ≥ 0``) weighted by ``1/‖g‖``.
4. The level's optimal residual ``C_k z − e_k`` is unique (the cost is strictly convex in it), so
   its optimal set is ``{C_k z = C_k z*}`` inside the feasible set: ``Z_{k+1}`` is the null space
   of the rows with a positive multiplier (active on that whole set) and then of ``C_k Z``; the
   level's own inequality rows join the hard ones widened by their optimal violation.

Warm start: per level a guess of the working set (the last tick's, mapped by row names by the
caller). The guess is tried as equalities first; if that point meets every row it starts the
primal loop on the guessed set (most ticks: no change at all), else the loop starts from the
feasible point on the way to it. An iteration cap per level returns the last feasible iterate
with its status (``CAP``): a level always has an answer once phase 1 has found a point.

Complexity per active-set change on ``d`` free directions with ``w`` rows in the working set:
one QR of the working rows (``O(d² w)``) and one of ``C N`` (``O(m d (d − w))``); at ``d ≤ 38``
recomputing these small factors costs a few µs (updating them instead is Escande et al.'s
refinement for large ``d``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import (
    _fast,
    _full_rank_lstsq,
    _opts,
    _reflect,
    _reflector,
    back_substitute,
    cho_solve_vector,
    cholesky,
    pivot,
    qr_pivoted,
    row_norms,
)

#: Status codes: a level solved to optimality, stopped at its iteration cap (the last feasible
#: iterate), the hard rows without a common point (phase 1's minimum is positive), bad sizes,
#: non-finite data or an effort Hessian that is not positive definite.
OPTIMAL, CAP, INFEASIBLE, BAD_SHAPE, NOT_FINITE = 0, 1, 2, 3, 4
_INF = 1e300
#: A tall least-squares matrix whose Gram matrix's squared Cholesky pivots are all at least this
#: share of its largest diagonal entry is solved by the semi-normal equations (:func:`_min_norm`).
GRAM_PIVOT = 1e-6
#: Rounds of :func:`_meet` before the exact, slack-variable minimisation of a violation takes over.
MEET_ROUNDS = 6


@nb.njit(**_fast)
def _tall_lstsq(M, rhs, cut):  # pragma: no cover - compiled
    """``argmin ‖M w − rhs‖`` for a tall ``M`` (``m ≥ d``) by a Householder QR with column
    pivoting applied to ``rhs`` as it goes (no ``Q`` formed: ``O(m d²)``); returns ``(w, rank)``,
    ``w`` valid only when ``rank == d`` (every ``|R_ii| > cut``)."""
    m, d = M.shape
    rt = np.ascontiguousarray(M.T).copy()  # rt[c] is column c
    b = rhs.copy()
    perm = np.arange(d)
    norms = np.empty(d)
    for c in range(d):
        norms[c] = np.sum(rt[c] * rt[c])
    v = np.empty(m)
    for j in range(d):
        pivot(rt, norms, perm, j)
        vv = _reflector(rt[j], j, v)
        if vv == 0.0:
            return np.zeros(d), j
        for c in range(j, d):
            _reflect(v, vv, j, rt[c])
        _reflect(v, vv, j, b)
        if abs(rt[j, j]) <= cut:
            return np.zeros(d), j
        for c in range(j + 1, d):
            norms[c] -= rt[c, j] * rt[c, j]
            if norms[c] < 0.0:
                norms[c] = np.sum(rt[c, j + 1:] * rt[c, j + 1:])
    w = back_substitute(rt.T, b, d)  # (rt holds R's columns as rows)
    out = np.zeros(d)
    for i in range(d):
        out[perm[i]] = w[i]
    return out, d


@nb.njit(**_fast)
def _min_norm(M, rhs, cut):  # pragma: no cover - compiled
    """``w = M⁺ rhs`` (least squares, least norm) with ``M``'s rank decided by a column-pivoted QR
    at ``|R_ii| > cut``; returns ``(w, rank, Q)`` with ``Q[:, rank:]`` an orthonormal basis of
    ``null(M)``. A tall ``M`` of full column rank is solved by :func:`_tall_lstsq` (no null space,
    no ``Q`` to form: ``Q`` is then the identity); otherwise a pivoted QR of ``Mᵀ``."""
    m, d = M.shape
    if m == 0 or d == 0:
        return np.zeros(d), 0, np.eye(d)
    if m >= d:
        # a clearly well-conditioned tall M (every squared Cholesky pivot of MᵀM at least
        # GRAM_PIVOT of its largest diagonal entry, κ(M) ≤ 1e3): the corrected semi-normal
        # equations (Björck 1996, §2.4: one refinement step; as accurate as a QR there), O(m d²)
        # in BLAS; else the pivoted QR decides the rank
        gram = M.T @ M
        rl, status = cholesky(gram)
        top, low = 0.0, 0.0
        if status == 0:
            low = _INF
            for i in range(d):
                top = max(top, gram[i, i])
                low = min(low, rl[i, i] * rl[i, i])
            if low >= GRAM_PIVOT * top and low > cut * cut:
                w = cho_solve_vector(rl, M.T @ rhs)
                w += cho_solve_vector(rl, M.T @ (rhs - M @ w))
                return w, d, np.eye(d)
        if low >= 1e-14 * top > 0.0:  # ill-conditioned but not clearly deficient: the pivoted QR of M
            w, rank = _tall_lstsq(M, rhs, cut)
            if rank == d:
                return w, d, np.eye(d)
    q, R, perm = qr_pivoted(np.ascontiguousarray(M.T))
    rank = 0
    for i in range(min(d, m)):
        if abs(R[i, i]) > cut:
            rank += 1
        else:
            break
    w = np.zeros(d)
    if rank:
        a = np.empty((m, rank))
        b = np.empty(m)
        for i in range(m):
            b[i] = rhs[perm[i]]
            for j in range(rank):
                a[i, j] = R[j, i]
        u = _full_rank_lstsq(a, b)
        for i in range(d):
            s = 0.0
            for j in range(rank):
                s += q[i, j] * u[j]
            w[i] = s
    return w, rank, q


@nb.njit(**_fast)
def _working_qr(B, wl, nw):  # pragma: no cover - compiled
    """QR of the working rows' transpose, ``B[wl]ᵀ Π = Q R``: ``Q`` (``nx × nx``), ``R``, ``Π``."""
    nx = B.shape[1]
    X = np.empty((nx, nw))
    for j in range(nw):
        for i in range(nx):
            X[i, j] = B[wl[j], i]
    return qr_pivoted(X)


@nb.njit(**_fast)
def _lsi(A, r, B, lo, hi, fixed, side, cut, mtol, max_iter, x, mult, at_minimiser, N0, Q0, rank0):
    # pragma: no cover - compiled
    """``min ‖A x − r‖²`` subject to ``lo ≤ B x ≤ hi`` by a primal active-set method, from a
    feasible ``x`` (updated in place) and the working set ``side`` (in/out: 0 not in it, +1 at
    ``hi``, −1 at ``lo``; rows with ``fixed`` are equalities, always in it). ``cut``: the rank
    cut of ``A`` on the free directions; ``mtol``: a multiplier below ``−mtol`` (times its row's
    norm) leaves the set. Writes each working row's multiplier (``side · μ ≥ 0`` at the optimum,
    ``Aᵀ(A x − r) + Σ μ_i B_i = 0``) into ``mult``. ``at_minimiser``: ``x`` already minimises on
    the given set, whose null space ``N0`` and ``Q0``, ``rank0`` (the pivoted QR of ``(A N0)ᵀ``)
    come with it. Returns ``(iterations, status, stationarity, N, Q, rank, valid)``: the
    last step's factors, valid when they belong to the final working set (the null space of the
    level's optimal set is then ``N Q[:, rank:]`` when every working row is held below)."""
    nx = x.shape[0]
    m = B.shape[0]
    wl = np.empty(nx + 1, dtype=np.int64)
    nw = 0
    norms = row_norms(B)
    mult[:] = 0.0
    # the working set as given (fixed rows first), each row kept only if independent of those before
    for sweep in range(2):
        for i in range(m):
            if side[i] != 0 and (sweep == 0) == fixed[i] and nw < nx:
                wl[nw] = i
                nw += 1
            elif side[i] != 0 and (sweep == 0) == fixed[i]:
                side[i] = 0
    q, R, perm = _working_qr(B, wl, nw)
    if nw and abs(R[nw - 1, nw - 1]) <= 1e-10 * abs(R[0, 0]):  # a dependent row among them: one by one
        given = wl[:nw].copy()
        nw = 0
        for i in given:
            wl[nw] = i
            q, R, _ = _working_qr(B, wl, nw + 1)
            if abs(R[nw, nw]) <= 1e-10 * norms[i]:
                side[i] = 0
            else:
                nw += 1
        q, R, perm = _working_qr(B, wl, nw)
    fresh = True  # (q, R, perm) factor the working set as it is
    iterations, status = 0, OPTIMAL
    need_step = not at_minimiser
    Nl, Ql, rankl, valid = N0, Q0, rank0, at_minimiser
    while True:
        if iterations >= max_iter:
            status = CAP
            break
        iterations += 1
        if not fresh:
            q, R, perm = _working_qr(B, wl, nw)
            fresh = True
        free = nx - nw
        if need_step and free > 0:
            res = r - A @ x
            N = np.ascontiguousarray(q[:, nw:])
            w, rankl, Ql = _min_norm(np.ascontiguousarray(A @ N), res, cut)
            Nl, valid = N, True
            p = N @ w
            pn = math.sqrt(np.sum(p * p))
            if pn > 0.0:  # (any step: it ends at the minimiser on the working set or adds a row)
                alpha, block, bside = 1.0, -1, 0
                Bp = B @ p
                Bx = B @ x
                for i in range(m):
                    if side[i] != 0:
                        continue
                    bp, bx = Bp[i], Bx[i]
                    if bp > 1e-13 * norms[i] * pn and hi[i] < _INF:
                        a = max(hi[i] - bx, 0.0) / bp
                        if a < alpha:
                            alpha, block, bside = a, i, 1
                    elif bp < -1e-13 * norms[i] * pn and lo[i] > -_INF:
                        a = min(lo[i] - bx, 0.0) / bp
                        if a < alpha:
                            alpha, block, bside = a, i, -1
                x += alpha * p
                if block >= 0:
                    side[block] = bside
                    wl[nw] = block
                    nw += 1
                    valid = False
                    fresh = False
                    continue
        elif need_step:
            Nl, Ql, rankl, valid = np.zeros((nx, 0)), np.eye(0), 0, True
        # a minimiser on the working set: its multipliers, B_Wᵀ μ = −Aᵀ(A x − r)
        if nw == 0:
            break
        g = A.T @ (A @ x - r)
        c = -(np.ascontiguousarray(q[:, :nw]).T @ g)
        mu = np.zeros(nw)
        for j in range(nw - 1, -1, -1):
            s = c[j]
            for k in range(j + 1, nw):
                s -= R[j, k] * mu[k]
            mu[j] = s / R[j, j] if R[j, j] != 0.0 else 0.0
        worst, drop = -mtol, -1
        for j in range(nw):
            i = wl[perm[j]]
            mult[i] = mu[j]
            if not fixed[i]:
                signed = side[i] * mu[j] * norms[i]
                if signed < worst:
                    worst, drop = signed, j
        if drop < 0:
            break
        i = wl[perm[drop]]
        side[i] = 0
        mult[i] = 0.0
        k = 0
        for j in range(nw):
            if wl[j] != i:
                wl[k] = wl[j]
                k += 1
        nw = k
        need_step = True
        valid = False
        fresh = False
    # the KKT stationarity at the answer, ‖Aᵀ(A x − r) + Σ μ_i B_i‖ (relative: the caller's scale)
    kkt = A.T @ (A @ x - r) + B.T @ mult
    return iterations, status, math.sqrt(np.sum(kkt * kkt)), Nl, Ql, rankl, valid


@nb.njit(**_fast)
def _on_free(GZ, gz, gnorm, lo, hi, rows, tol, offsets):  # pragma: no cover - compiled
    """Rows ``rows`` of ``lo ≤ G z ≤ hi`` as rows on ``y`` (``z + Z y``), from ``GZ = G Z`` and
    ``gz = G z``: ``(G Z, lo − G z, hi − G z)``, each bound widened to take in ``y = 0`` where the
    answer so far misses it by at most the tolerance (``tol (1 + |value|)``: it stays feasible),
    and which rows are equalities (``lo = hi`` within it); rows left with no coefficient on ``Z``
    (``‖g Z‖ ≤ 1e-6 ‖g‖``: settled above) are dropped. Returns the kept rows' indices too."""
    d = GZ.shape[1]
    k = rows.shape[0]
    B = np.empty((k, d))
    blo = np.empty(k)
    bhi = np.empty(k)
    fixed = np.zeros(k, dtype=np.bool_)
    kept = np.empty(k, dtype=np.int64)
    nk = 0
    for t in range(k):
        i = rows[t]
        bb = 0.0
        for c in range(d):
            bb += GZ[i, c] * GZ[i, c]
        if bb <= 1e-12 * gnorm[i] * gnorm[i]:
            continue
        for c in range(d):
            B[nk, c] = GZ[i, c]
        slack = tol * (1.0 + abs(gz[i] + offsets[i]))
        lo_i = lo[i] - gz[i] if lo[i] > -_INF else -_INF
        hi_i = hi[i] - gz[i] if hi[i] < _INF else _INF
        if lo_i > 0.0 and lo_i <= slack:
            lo_i = 0.0
        if hi_i < 0.0 and hi_i >= -slack:
            hi_i = 0.0
        blo[nk], bhi[nk] = lo_i, hi_i
        fixed[nk] = hi_i - lo_i <= slack
        kept[nk] = i
        nk += 1
    return B[:nk].copy(), blo[:nk].copy(), bhi[:nk].copy(), fixed[:nk].copy(), kept[:nk].copy()


@nb.njit(**_fast)
def _level(A, r, cut, size, terms, B, blo, bhi, bfix, S, slo, shi, snorm, soft_all, warm_b, warm_s, mtol, max_iter):
    # pragma: no cover - compiled
    """One level on ``y``: ``min ‖A y − r‖² + Σ dist(S_j y, [slo_j, shi_j])² / ‖S_j‖²`` under
    ``blo ≤ B y ≤ bhi`` (feasible at ``y = 0``), ``snorm`` the soft rows' norms on ``z`` (their
    violations' unit), ``size`` the level's own scale (``A``'s size without cancellation:
    multipliers and the stationarity are relative to it times the residual, never to a rounding
    ``‖A‖`` when the levels above left the level nothing to move), ``terms`` the size of the
    level's targets (the residual's floor there: a level met where it starts has a residual of
    rounding). The soft rows get slacks; with ``soft_all`` False
    only those ``y = 0`` leaves (the others are kept as hard rows: exact when the level has no
    task row and its rows can all be met, the caller's first try). ``warm_b``/``warm_s``: the
    guessed working set (sides) of the hard and the soft rows. Returns ``(y, violation², side of
    B's rows, side of S's rows, multipliers of B's rows, iterations, changes, status, warm kept,
    relative stationarity, the factors of :func:`_lsi`, the gradient scale: 0 when the level's
    cost is zero where it starts)``."""
    d = A.shape[1]
    mb, ms = B.shape[0], S.shape[0]
    slack_of = np.full(ms, -1, dtype=np.int64)
    ns = 0
    for j in range(ms):
        if soft_all or slo[j] > 0.0 or shi[j] < 0.0:
            slack_of[j] = ns
            ns += 1
    nx = d + ns
    # rows: B | soft rows as hard (no slack) | soft rows with slack: upper, lower | slacks ≥ 0
    nrow = mb + ms + 2 * ns + ns
    Bx = np.zeros((nrow, nx))
    lx = np.full(nrow, -_INF)
    hx = np.full(nrow, _INF)
    fx = np.zeros(nrow, dtype=np.bool_)
    sx = np.zeros(nrow, dtype=np.int64)
    x = np.zeros(nx)
    for i in range(mb):
        Bx[i, :d] = B[i]
        lx[i], hx[i], fx[i] = blo[i], bhi[i], bfix[i]
        sx[i] = 1 if bfix[i] else warm_b[i]
    for j in range(ms):
        row = mb + j
        t = slack_of[j]
        if t < 0:  # met at y = 0: kept met
            Bx[row, :d] = S[j]
            lx[row], hx[row] = slo[j], shi[j]
            sx[row] = warm_s[j] if warm_s[j] != 2 else 0
            continue
        up, down, zero = mb + ms + t, mb + ms + ns + t, mb + ms + 2 * ns + t
        x[d + t] = max(0.0, slo[j], -shi[j]) / snorm[j]  # the slack at y = 0, in units of the row's norm
        if shi[j] < _INF:
            Bx[up, :d] = S[j]
            Bx[up, d + t] = -snorm[j]
            hx[up] = shi[j]
        if slo[j] > -_INF:
            Bx[down, :d] = S[j]
            Bx[down, d + t] = snorm[j]
            lx[down] = slo[j]
        Bx[zero, d + t] = 1.0
        lx[zero] = 0.0
        if warm_s[j] == 2:  # met last tick: its slack at zero
            sx[zero] = -1
        elif warm_s[j] == 1 and shi[j] < _INF:
            sx[up] = 1
        elif warm_s[j] == -1 and slo[j] > -_INF:
            sx[down] = -1
    Ax = np.zeros((A.shape[0] + ns, nx))
    rx = np.zeros(A.shape[0] + ns)
    for i in range(A.shape[0]):
        Ax[i, :d] = A[i]
        rx[i] = r[i]
    for t in range(ns):
        Ax[A.shape[0] + t, d + t] = 1.0
    mult = np.zeros(nrow)
    guess = sx.copy()
    n_guess = 0
    for i in range(nrow):
        if sx[i] != 0 and not fx[i]:
            n_guess += 1
    # the objective's gradient scale, ‖A‖ times the residual where the level starts: multipliers and
    # the stationarity are relative to it
    r0, af = 0.0, size * size
    for i in range(Ax.shape[0]):
        t = -rx[i]
        for c in range(nx):
            t += Ax[i, c] * x[c]
        r0 += t * t
    af += ns
    r0 = max(r0, np.sum(rx * rx), terms * terms)
    scale = math.sqrt(af) * math.sqrt(r0) + 1e-300
    iterations, changes = 0, 0
    at_min = False
    N0, Q0, rank0 = np.zeros((nx, 0)), np.eye(0), 0
    if n_guess:  # the guess as equalities: where it starts the loop if that point meets every row
        start, N0, Q0, rank0 = _guess_point(Ax, rx, Bx, lx, hx, sx, cut, x)
        if start.shape[0] == 0:
            for i in range(nrow):
                if not fx[i]:
                    sx[i] = 0
            iterations += 1
        else:
            x = start
            at_min = True
    its, status, stat, Nl, Ql, rankl, valid = _lsi(Ax, rx, Bx, lx, hx, fx, sx, cut, mtol * scale, max_iter, x,
                                                      mult, at_min, N0, Q0, rank0)
    iterations += its
    warm_kept = 0
    for i in range(nrow):
        if not fx[i] and guess[i] != 0 and sx[i] == guess[i]:
            warm_kept += 1
        if not fx[i] and guess[i] != sx[i]:
            changes += 1
    side_b = sx[:mb].copy()
    mult_b = mult[:mb].copy()
    side_s = np.zeros(ms, dtype=np.int64)
    viol = 0.0
    for j in range(ms):
        t = slack_of[j]
        if t < 0:
            side_s[j] = sx[mb + j] if sx[mb + j] != 0 else 2
            continue
        viol += x[d + t] * x[d + t]
        if sx[mb + ms + t] != 0:
            side_s[j] = 1
        elif sx[mb + ms + ns + t] != 0:
            side_s[j] = -1
        else:
            side_s[j] = 2
    if ns:  # the factors are of (y, s): not the level's null space on y
        valid = False
    return (x[:d].copy(), viol, side_b, side_s, mult_b, iterations, changes, status, warm_kept, stat / scale,
            Nl, Ql, rankl, valid, scale if r0 > 0.0 else 0.0)


@nb.njit(**_fast)
def _guess_point(A, r, B, lo, hi, side, cut, x0):  # pragma: no cover - compiled
    """The least-squares point on the guessed working set held at its bounds, if it meets every
    row (else an empty array): ``min ‖A x − r‖`` over ``B_W x = bound_W`` (least norm), from ``x0``;
    with the null space ``N`` of ``B_W`` and the pivoted QR (``Q``, rank) of ``(A N)ᵀ``."""
    nx = x0.shape[0]
    m = B.shape[0]
    idx = np.empty(m, dtype=np.int64)
    nw = 0
    for i in range(m):
        if side[i] != 0:
            idx[nw] = i
            nw += 1
    BW = np.empty((nw, nx))
    gap = np.empty(nw)
    for j in range(nw):
        i = idx[j]
        s = 0.0
        for c in range(nx):
            BW[j, c] = B[i, c]
            s += B[i, c] * x0[c]
        target = hi[i] if side[i] > 0 else lo[i]
        gap[j] = target - s
    step, rank, q = _min_norm(BW, gap, 1e-10)
    if rank < nw:
        return np.zeros(0), np.zeros((nx, 0)), np.eye(0), 0
    x = x0 + step
    free = nx - rank
    N = np.ascontiguousarray(q[:, rank:])
    Q = np.eye(0)
    rank_an = 0
    if free > 0:
        res = r - A @ x
        w, rank_an, Q = _min_norm(np.ascontiguousarray(A @ N), res, cut)
        x += N @ w
    for i in range(m):
        if side[i] != 0:
            continue
        s = 0.0
        sc = 0.0
        for c in range(nx):
            s += B[i, c] * x[c]
            sc += abs(B[i, c] * x[c])
        tol = 1e-12 * (1.0 + sc)
        if s > hi[i] + tol or s < lo[i] - tol:
            return np.zeros(0), N, Q, rank_an
    return x, N, Q, rank_an


@nb.njit(**_fast)
def _meet(B, blo, bhi, bfix, S, slo, shi, snorm, wb, mtol, max_iter):  # pragma: no cover - compiled
    """The quick way to a point that meets every row of ``S`` under ``blo ≤ B y ≤ bhi`` (met at
    ``y = 0``), in rounds: the rows of ``S`` the point leaves become least-squares targets at the
    bound they miss, the rows it meets are held met (hard), one least-squares problem with
    inequalities each, no slack variable; a round ends with more rows met. Returns ``(y, met, side
    of B's rows, their multipliers, iterations)``; ``met`` False when rows are still left (beyond
    rounding) after :data:`MEET_ROUNDS` rounds or a round met none more — the caller then
    minimises the violation exactly, with slacks (:func:`_level`)."""
    d = B.shape[1]
    mb, ms = B.shape[0], S.shape[0]
    y = np.zeros(d)
    sb = np.zeros(mb, dtype=np.int64)
    mb_ = np.zeros(mb)
    its = 0
    held = np.zeros(ms, dtype=np.bool_)  # rows of S met so far: held met from then on
    for j in range(ms):
        held[j] = not (slo[j] > 0.0 or shi[j] < 0.0)
    far = 0.0
    for j in range(ms):
        far = max(far, slo[j] / snorm[j], -shi[j] / snorm[j])
    for _ in range(MEET_ROUNDS):
        sv = S @ y
        bv = B @ y
        nv = 0
        for j in range(ms):
            if not held[j]:
                nv += 1
        if nv == 0:
            return y, True, sb, mb_, its
        nm = ms - nv
        A = np.empty((nv, d))
        r = np.empty(nv)
        H = np.empty((mb + nm, d))
        hlo = np.empty(mb + nm)
        hhi = np.empty(mb + nm)
        hfix = np.zeros(mb + nm, dtype=np.bool_)
        hw = np.zeros(mb + nm, dtype=np.int64)
        H[:mb] = B
        hfix[:mb], hw[:mb] = bfix, sb
        for i in range(mb):  # (bounds relative to where the round starts, which meets them)
            hlo[i] = min(blo[i] - bv[i], 0.0) if blo[i] > -_INF else -_INF
            hhi[i] = max(bhi[i] - bv[i], 0.0) if bhi[i] < _INF else _INF
        a, b = 0, mb
        for j in range(ms):
            if held[j]:
                H[b] = S[j]
                hlo[b] = min(slo[j] - sv[j], 0.0) if slo[j] > -_INF else -_INF
                hhi[b] = max(shi[j] - sv[j], 0.0) if shi[j] < _INF else _INF
                b += 1
            else:
                A[a] = S[j] / snorm[j]
                r[a] = ((slo[j] if sv[j] < slo[j] else shi[j]) - sv[j]) / snorm[j]
                a += 1
        size = math.sqrt(np.sum(A * A))
        step, _, side, _, mult, n_its, _, _, _, _, _, _, _, _, _ = _level(
            A, r, 1e-12 * size, size, 0.0, H, hlo, hhi, hfix, np.zeros((0, d)), np.zeros(0), np.zeros(0), np.zeros(0),
            False, hw, np.zeros(0, dtype=np.int64), mtol, max_iter)
        its += n_its
        y += step
        sb, mb_ = side[:mb].copy(), mult[:mb].copy()
        sv = S @ y
        more = 0
        for j in range(ms):  # (met to rounding: a compromise between targets that conflict is not met)
            if not held[j] and sv[j] >= slo[j] - 1e-12 * (1.0 + far) * snorm[j] and \
                    sv[j] <= shi[j] + 1e-12 * (1.0 + far) * snorm[j]:
                held[j] = True
                more += 1
        if more == 0:
            break
    for j in range(ms):
        if not held[j]:
            return y, False, sb, mb_, its
    return y, True, sb, mb_, its


@nb.njit(**_fast)
def _select(level, lo_level, hi_level):  # pragma: no cover - compiled
    """Indices of the rows with ``lo_level ≤ level[i] < hi_level``."""
    count = 0
    for i in range(level.shape[0]):
        if lo_level <= level[i] < hi_level:
            count += 1
    out = np.empty(count, dtype=np.int64)
    count = 0
    for i in range(level.shape[0]):
        if lo_level <= level[i] < hi_level:
            out[count] = i
            count += 1
    return out


@nb.njit("i8(f8[:, ::1], f8[::1], f8[:, ::1], f8[::1], i8[::1], f8[::1], f8[:, ::1], f8[:, ::1], f8[::1], f8[::1],"
         " f8[::1], i8[::1], i8[:, ::1], f8[::1], f8, f8, f8, f8, i8, f8[::1], f8[:, ::1], i8[:, ::1], f8[:, ::1])",
         **_opts)
def hlsq(E, e, C, ce, offsets, scales, P, G, lo, hi, go, level, warm, z_hint, rcond, tol, mtol, ptol, max_iter,
         z_out, rep, act, mult):  # pragma: no cover - compiled
    """The whole hierarchy in one call (module docstring). ``C``/``ce``: the levels' task rows
    stacked (level ``k``: rows ``offsets[k]:offsets[k+1]``), ``scales[k]`` their size without
    cancellation (rank cut ``rcond · scales[k]``); ``P``: the effort's Hessian; ``G, lo, hi``:
    every inequality row, ``go`` its offset (tolerances relative to ``1 + |G z + go|``),
    ``level[i]``: −1 hard, else the level whose cost holds its violation; ``warm[k, i]``: the
    guessed side of row ``i`` in level ``k``'s working set (0 none, ±1 at hi / lo, 2 met with its
    slack at zero); ``z_hint``: where to start (the last tick's answer; the answer does not depend
    on it), projected onto ``E z = e``. Level ``K`` (= len(scales)) is the effort. Writes
    ``z_out``; ``rep[k]`` = (residual, violation, rank, iterations, changes, status, warm kept,
    relative stationarity) for ``k ≤ K`` and ``rep[K + 1]`` = phase 1's (violation, iterations,
    status, the rank of ``E``); ``act[k, i]`` the final side of row ``i`` at level ``k`` (phase 1
    at ``K + 1``; the rows in conflict are flagged 3 when the hard rows have no common point) and
    ``mult[k, i]`` its multiplier. Returns a status."""
    n = E.shape[1]
    K = scales.shape[0]
    mg = G.shape[0]
    if (e.shape[0] != E.shape[0] or C.shape[1] != n or ce.shape[0] != C.shape[0] or offsets.shape[0] != K + 1
            or offsets[K] != C.shape[0] or P.shape[0] != n or P.shape[1] != n or G.shape[1] != n
            or lo.shape[0] != mg or hi.shape[0] != mg or go.shape[0] != mg or level.shape[0] != mg
            or warm.shape[0] != K + 2 or warm.shape[1] != mg or z_hint.shape[0] != n or z_out.shape[0] != n
            or rep.shape[0] != K + 2 or rep.shape[1] < 8 or act.shape[0] != K + 2 or act.shape[1] != mg
            or mult.shape[0] != K + 2 or mult.shape[1] != mg):
        return BAD_SHAPE
    act[:, :] = 0
    mult[:, :] = 0.0
    rep[:, :] = 0.0
    # 1. the hard equalities: z = z_hint + E⁺(e − E z_hint), Z = null(E)
    escale = 0.0
    for i in range(E.shape[0]):
        for j in range(n):
            escale += E[i, j] * E[i, j]
    gap = e - E @ z_hint if E.shape[0] else np.zeros(0)
    step, rank, q = _min_norm(E, gap, rcond * math.sqrt(escale))
    rep[K + 1, 3] = rank
    z = z_hint + step
    Z = np.ascontiguousarray(q[:, rank:])
    for j in range(n):
        if not math.isfinite(z[j]):
            return NOT_FINITE
    gnorm = row_norms(G)
    GZ = G @ Z  # the rows on the free directions, and their values, kept up to date below
    gz = G @ z
    # 2. phase 1: the hard inequalities' common point
    hard = _select(level, -1, 0)
    B, blo, bhi, bfix, kept = _on_free(GZ, gz, gnorm, lo, hi, hard, tol, go)
    nv = 0
    for t in range(B.shape[0]):
        if blo[t] > 0.0 or bhi[t] < 0.0:
            nv += 1
    if nv:
        keep_idx = np.empty(B.shape[0] - nv, dtype=np.int64)
        soft_idx = np.empty(nv, dtype=np.int64)
        a, b = 0, 0
        for t in range(B.shape[0]):
            if blo[t] > 0.0 or bhi[t] < 0.0:
                soft_idx[b] = t
                b += 1
            else:
                keep_idx[a] = t
                a += 1
        wb = np.zeros(keep_idx.shape[0], dtype=np.int64)
        for t in range(keep_idx.shape[0]):
            wb[t] = warm[K + 1, kept[keep_idx[t]]]
        vnorm = np.maximum(gnorm[kept[soft_idx]], 1e-300)
        y, met, sb, mb_, its = _meet(B[keep_idx], blo[keep_idx], bhi[keep_idx], bfix[keep_idx], B[soft_idx],
                                     blo[soft_idx], bhi[soft_idx], vnorm, wb, mtol, max_iter)
        viol, st = 0.0, 0
        if not met:  # the least violation exactly: it is zero if and only if the hard rows have a common point
            y, viol, sb, ss, mb_, its2, ch, st, wk, _, _, _, _, _, _ = _level(
                np.zeros((0, Z.shape[1])), np.zeros(0), 0.0, 0.0, 0.0, B[keep_idx], blo[keep_idx], bhi[keep_idx],
                bfix[keep_idx], B[soft_idx], blo[soft_idx], bhi[soft_idx], vnorm, False, wb,
                np.zeros(nv, dtype=np.int64), mtol, max_iter)
            its += its2
        z += Z @ y
        gz += GZ @ y
        rep[K + 1, 0] = math.sqrt(viol)
        rep[K + 1, 1] = its
        rep[K + 1, 2] = st
        for t in range(keep_idx.shape[0]):
            act[K + 1, kept[keep_idx[t]]] = sb[t]
            mult[K + 1, kept[keep_idx[t]]] = mb_[t]
        # no common point when a row is still missed beyond the tolerance: it and the rows that held it back
        _, blo2, bhi2, _, kept2 = _on_free(GZ, gz, gnorm, lo, hi, hard, tol, go)
        bad = False
        for t in range(kept2.shape[0]):
            if blo2[t] > 0.0 or bhi2[t] < 0.0:
                bad = True
                act[K + 1, kept2[t]] = 3
        if bad:
            for t in range(keep_idx.shape[0]):
                if sb[t] != 0 and mb_[t] != 0.0:
                    act[K + 1, kept[keep_idx[t]]] = 3
            z_out[:] = z
            return INFEASIBLE
    # 3. the levels, then the effort
    widen_lo = lo.copy()
    widen_hi = hi.copy()
    for k in range(K + 1):
        d = Z.shape[1]
        if k < K:
            Ck = np.ascontiguousarray(C[offsets[k]:offsets[k + 1]])
            ek = np.ascontiguousarray(ce[offsets[k]:offsets[k + 1]])
            cut = rcond * scales[k]
        else:  # the effort ½ zᵀPz = ‖Rᵀ z‖² with P/2 = R Rᵀ
            Rl, status = cholesky(0.5 * P)
            if status != 0:
                return NOT_FINITE
            Ck = np.ascontiguousarray(Rl.T)
            ek = np.zeros(n)
            cut = 0.0
        m_k = Ck.shape[0]
        Ak = Ck @ Z
        rk = ek - Ck @ z
        rank = 0
        if d > 0:
            above = _select(level, -1, k)
            own = _select(level, k, k + 1)
            B, blo, bhi, bfix, kept = _on_free(GZ, gz, gnorm, widen_lo, widen_hi, above, tol, go)
            S, slo, shi, _, kept_s = _on_free(GZ, gz, gnorm, lo, hi, own, tol, go)
            wb = np.zeros(B.shape[0], dtype=np.int64)
            for t in range(B.shape[0]):
                wb[t] = warm[k, kept[t]]
            ws = np.zeros(S.shape[0], dtype=np.int64)
            for t in range(S.shape[0]):
                ws[t] = warm[k, kept_s[t]]
            # a level of inequality rows only: first with the rows it meets kept met (exact when it
            # can meet them all), else every one of its rows with a slack
            tasks_free = m_k == 0
            snorm = np.maximum(gnorm[kept_s], 1e-300)
            size = scales[k] if k < K else math.sqrt(np.sum(Ak * Ak))
            cz = np.abs(Ck) @ np.abs(z)  # (the residual's terms without cancellation: its rounding's scale)
            terms = math.sqrt(np.sum(ek * ek)) + math.sqrt(np.sum(cz * cz))
            met, its = False, 0
            Nl, Ql, rankl = np.zeros((d, 0)), np.eye(0), 0
            if tasks_free:  # its rows met where they can all be: its cost is then zero (no guess needed)
                y, met, sb, mb_, its = _meet(B, blo, bhi, bfix, S, slo, shi, snorm, np.zeros(B.shape[0], dtype=np.int64),
                                             mtol, max_iter)
                viol, ch, st, wk, stat, valid, gscale = 0.0, 0, 0, 0, 0.0, False, 0.0
                ss = np.full(S.shape[0], 2, dtype=np.int64)
            if not met:
                y, viol, sb, ss, mb_, its2, ch, st, wk, stat, Nl, Ql, rankl, valid, gscale = _level(
                    Ak, rk, cut, size, terms, B, blo, bhi, bfix, S, slo, shi, snorm, True, wb, ws, mtol, max_iter)
                its += its2
            for t in range(B.shape[0]):
                act[k, kept[t]] = sb[t]
                mult[k, kept[t]] = mb_[t]
            for t in range(S.shape[0]):
                act[k, kept_s[t]] = ss[t]
            z += Z @ y
            gz += GZ @ y
            rep[k, 1] = math.sqrt(viol)
            rep[k, 3] = its
            rep[k, 4] = ch
            rep[k, 5] = st
            rep[k, 6] = wk
            rep[k, 7] = stat
            # the level's own rows join the hard ones, widened by their (unique) optimal violation
            for t in range(S.shape[0]):
                i = kept_s[t]
                extra = 1e-9 * (1.0 + abs(gz[i]))
                widen_lo[i] = min(lo[i], gz[i]) - extra if lo[i] > -_INF else lo[i]
                widen_hi[i] = max(hi[i], gz[i]) + extra if hi[i] < _INF else hi[i]
            if k == K:
                break
            # the level's optimal set for the levels below: the rows with a clearly positive
            # multiplier pinned (active on all of it; none where the level's cost is zero from the
            # start: its multipliers are rounding), then the null space of C_k Z
            bn = np.empty(B.shape[0])
            pin = np.zeros(B.shape[0], dtype=np.bool_)
            npin = 0
            for t in range(B.shape[0]):
                bn[t] = math.sqrt(np.sum(B[t] * B[t]))
                pin[t] = bfix[t] or (gscale > 0.0 and sb[t] != 0 and sb[t] * mb_[t] * bn[t] > ptol * gscale)
                if pin[t]:
                    npin += 1
            same = valid
            for t in range(B.shape[0]):
                if pin[t] != (sb[t] != 0):
                    same = False
            if same:  # every working row held: the last step's factors give the null space at once
                T = np.ascontiguousarray(Nl @ np.ascontiguousarray(Ql[:, rankl:])) if Nl.shape[1] else Nl
                rank = rankl
                Z = np.ascontiguousarray(Z @ T)
                GZ = np.ascontiguousarray(GZ @ T)
                res = Ck @ z - ek
                rep[k, 0] = math.sqrt(np.sum(res * res))
                rep[k, 2] = rank
                continue
            T = np.eye(d)
            if npin:
                F = np.empty((npin, d))
                a = 0
                for t in range(B.shape[0]):
                    if pin[t]:
                        F[a] = B[t] / bn[t]
                        a += 1
                _, prank, pq = _min_norm(F, np.zeros(npin), 1e-9)
                T = np.ascontiguousarray(pq[:, prank:])
                Ak = np.ascontiguousarray(Ak @ T)
            _, rank, q2 = _min_norm(Ak, np.zeros(m_k), cut)
            T = np.ascontiguousarray(T @ np.ascontiguousarray(q2[:, rank:]))
            Z = np.ascontiguousarray(Z @ T)
            GZ = np.ascontiguousarray(GZ @ T)
        if k < K:
            res = Ck @ z - ek
            rep[k, 0] = math.sqrt(np.sum(res * res))
            rep[k, 2] = rank
    for j in range(n):
        if not math.isfinite(z[j]):
            return NOT_FINITE
    z_out[:] = z
    return OPTIMAL

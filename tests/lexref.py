"""Independent reference solver for strict-priority (lexicographic) least squares with inequalities.

This module deliberately uses nothing from ``gaussqp``: it is the yardstick the library is checked against.
It only needs numpy, scipy.sparse (to hand matrices to clarabel), the interior-point conic solver ``clarabel`` and,
for ``check_levels``, the active-set QP solver ``quadprog``.

Problem
-------
Variable ``z`` in R^n, hard rows ``E z = e`` and ``lo <= G z <= hi`` (``lo``/``hi`` may hold +-inf: that side
is open), and an ordered list of levels ``k = 0, 1, ...``, each with equality-task rows ``C_k z ~ e_k`` and
optionally its own inequality rows ``lo_k <= G_k z <= hi_k`` whose violation is minimised at that level.
Level ``k``'s cost is

    f_k(z) = ||C_k z - e_k||^2 + sum_i (v_i / ||G_k[i]||)^2,
    v_i    = max(0, G_k[i] z - hi_k[i], lo_k[i] - G_k[i] z),

i.e. each inequality violation is measured in units of its row's Euclidean norm.  Lexicographic order:
minimise f_0 over the hard-feasible set, then f_1 over the minimisers of f_0, and so on; finally, among the
minimisers of the last level, minimise ||z||^2 (which makes the answer unique).

Method
------
A cascade of convex QPs solved by clarabel.  Level k is solved over ``x = (z, w, p, m)`` with the equality
residual ``w = C_k z - e_k`` and nonnegative violation slacks ``G_k z - hi_k <= p``, ``lo_k - G_k z <= m``
(infinite sides skipped), cost ``||w||^2 + sum (p_i^2 + m_i^2) / ||G_k[i]||^2``, subject to the hard rows and
to every level above kept at its optimum.  The optimal residual vector ``w_k*`` and the optimal violation
vector of a level are unique (the cost is strictly convex in them), so the optimal set of level k is exactly
``{feasible z : C_k z - e_k = w_k*, G_k rows violated by at most v_k*}``.  Those are kept for the levels below
as narrow two-sided slabs ``|C_k z - e_k - w_k*| <= KEEP_TOL (1 + |e_k + w_k*|)``, and the inequality rows of
level k relaxed by their optimal violation plus ``KEEP_TOL (1 + |bound| + violation)``, so that rounding can
never make a lower level infeasible (rank-deficient levels would otherwise give inconsistent redundant
equalities, and a kept equality could clash with an active bound by a rounding error).  The last QP minimises
``||z||^2`` with every level kept.

Numerics (none of this changes the QPs above)
---------------------------------------------
* Coordinates.  Slabs 1e-9 wide stall an interior-point method posed in ``z`` (both sides of a slab end with
  tiny slacks).  Each QP is handed to clarabel in the variable ``y`` with ``z = z_prev + T y``: ``z_prev`` is
  the previous level's answer (inside every slab) and ``T = [V_r D, N]`` comes from the SVD of the rows pinned
  so far (the kept equality rows and any kept two-sided row narrower than ``NARROW``).  Along the pinned
  directions ``V_r`` the coordinate is scaled by ``D = KEEP_TOL / sigma``, so every slab is O(1) wide in ``y``;
  the free directions ``N`` are left as they are.  ``T`` is invertible: a change of variables, not an
  approximation.
* Fully pinned.  Once the kept rows pin every direction (rank n) and the box they leave is below ``PIN_TOL``
  (relative), the levels below cannot move ``z`` by more than that: their solves are skipped (``z`` carried
  over, their costs evaluated there), which avoids QPs whose whole feasible set is a 1e-9 box.
* Attempts.  A QP is first solved with ``max_step_fraction`` 0.95 (a slightly shorter step copes better with
  the unbounded optimal faces of the upper levels); if clarabel does not report ``Solved``, the same QP is
  retried with the settings in ``_ATTEMPTS`` (default step, z coordinates, ..., and as last resorts the gap and
  feasibility tolerances loosened to 3e-10 then 1e-9); ``last_attempts`` records which attempt solved each QP.
  Only when every attempt fails is a RuntimeError raised, naming the level and the statuses.
* Infeasibility certificates are held to 1e-14: with 1e-9 wide slabs clarabel's default 1e-8 accepts false
  ones (a genuinely infeasible problem then ends in another non-Solved status, still a RuntimeError).

Checking a candidate (``check_levels``)
---------------------------------------
The slabs and clarabel's ~1e-9 relative infeasibility let ``lexicographic`` trade ~1e-9 at one level for more at
the next on sensitive problems, so its per-level costs are not a sharp yardstick there.  ``check_levels`` takes a
candidate z (another solver's answer) and, for each level k, returns f_k at an *exactly feasible* point of the set
the candidate claims to be optimal on (the levels above held exactly at the candidate's values, their inequality
rows relaxed only by the candidate's own violations): an upper bound on that level's optimum, which a
lexicographically optimal candidate must match.  Each level is a QP in the null space of the held equalities,
solved by quadprog (an active-set method), its active constraints polished to machine precision, and the answer
scaled back towards the candidate if any row is still off by more than CHECK_FEAS_RTOL.  No slabs, no interior
point.  ``last_check`` / ``last_check_info`` say how each level went.
"""

from __future__ import annotations

import clarabel
import numpy as np
import quadprog
import scipy.sparse as sp

KEEP_TOL = 1e-9
"""Relative half-width tau of the slabs that keep each solved level at its optimum for the levels below."""

SOLVER_TOL = 1e-10
"""clarabel's tol_gap_abs, tol_gap_rel and tol_feas."""

MAX_ITER = 500
"""clarabel's iteration limit."""

NARROW = 1e-6
"""A kept two-sided row with hi - lo <= NARROW (1 + |lo| + |hi|) counts as pinned when choosing coordinates."""

RANK_RTOL = 1e-10
"""Singular values of the pinned rows below RANK_RTOL * largest are treated as free directions."""

PIN_TOL = 1e-7
"""Levels are skipped once the kept rows leave z a box of relative half-width below PIN_TOL (see module doc)."""

_ATTEMPTS = (
    {"transform": True, "max_step_fraction": 0.95},
    {"transform": True, "max_step_fraction": 0.99},
    {"transform": False, "max_step_fraction": 0.95},
    {"transform": True, "max_step_fraction": 0.8},
    {"transform": True, "max_step_fraction": 0.95, "equilibrate_enable": False},
    # last resorts, a little looser (about 1 QP in 1000 of the stress set of heavily pinned hierarchies needs them)
    {"transform": True, "max_step_fraction": 0.95, "tol_gap_abs": 3e-10, "tol_gap_rel": 3e-10, "tol_feas": 3e-10},
    {"transform": True, "max_step_fraction": 0.95, "tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
    {"transform": False, "max_step_fraction": 0.95, "tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
)
"""Equivalent ways of handing one QP to clarabel, tried in turn until one reports Solved."""

last_attempts: list[tuple[str, int]] = []
"""Diagnostics of the last ``lexicographic`` call: (QP, index in _ATTEMPTS of the attempt that solved it)."""


def _rows(M, n):
    """A (r, n) float array (r may be 0) from None or anything array-like."""
    if M is None:
        return np.zeros((0, n))
    M = np.asarray(M, dtype=float)
    if M.ndim == 1:
        M = M.reshape(1, -1) if M.size else np.zeros((0, n))
    if M.shape[1] != n:
        raise ValueError(f"expected {n} columns, got shape {M.shape}")
    return M


def _vec(v, r, fill):
    """A (r,) float vector; None becomes ``fill`` everywhere."""
    if v is None:
        return np.full(r, fill)
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.shape != (r,):
        raise ValueError(f"expected a vector of length {r}, got shape {v.shape}")
    return v


def _level(lev, n):
    """Normalise one level dict to (C, e, G, lo, hi, row norms of G)."""
    C = _rows(lev.get("C"), n)
    e = _vec(lev.get("e"), C.shape[0], 0.0)
    G = _rows(lev.get("G"), n)
    lo = _vec(lev.get("lo"), G.shape[0], -np.inf)
    hi = _vec(lev.get("hi"), G.shape[0], np.inf)
    if np.any(lo > hi):
        raise ValueError("a level inequality row has lo > hi")
    nrm = np.linalg.norm(G, axis=1)
    if np.any(nrm == 0.0):
        raise ValueError("a level inequality row is zero: its normalised violation is undefined")
    return C, e, G, lo, hi, nrm


def _violation(G, lo, hi, z):
    """Per-row violations (above hi, below lo) of lo <= G z <= hi, zero on infinite sides."""
    g = G @ z
    up = np.zeros(g.shape)
    dn = np.zeros(g.shape)
    fh, fl = np.isfinite(hi), np.isfinite(lo)
    up[fh] = np.maximum(0.0, g[fh] - hi[fh])
    dn[fl] = np.maximum(0.0, lo[fl] - g[fl])
    return up, dn


def level_costs(z, levels):
    """f_k(z) for each level, same definition as the solver's (to evaluate another solver's answer)."""
    z = np.asarray(z, dtype=float).reshape(-1)
    n = z.size
    out = []
    for lev in levels:
        C, e, G, lo, hi, nrm = _level(lev, n)
        w = C @ z - e
        up, dn = _violation(G, lo, hi, z)
        v = np.maximum(up, dn) / nrm
        out.append(float(w @ w + v @ v))
    return out


def _inequalities(kept, n, nx):
    """The kept two-sided rows ``lo <= M z <= hi`` as ``A x <= b`` over nx columns (finite sides only)."""
    A, b = [np.zeros((0, nx))], [np.zeros(0)]
    for M, lo, hi in kept:
        Mx = np.hstack([M, np.zeros((M.shape[0], nx - n))])
        fh, fl = np.isfinite(hi), np.isfinite(lo)
        A += [Mx[fh], -Mx[fl]]
        b += [hi[fh], -lo[fl]]
    return np.vstack(A), np.concatenate(b)


def _coordinates(kept, n, z0):
    """(T, fully_pinned): T = [V_r D, N] (see module doc); fully_pinned when the kept rows leave a box < PIN_TOL."""
    pinned, width = [np.zeros((0, n))], [np.zeros(0)]
    for M, lo, hi in kept:
        with np.errstate(invalid="ignore"):
            narrow = np.isfinite(lo) & np.isfinite(hi) & (hi - lo <= NARROW * (1.0 + np.abs(lo) + np.abs(hi)))
        pinned.append(M[narrow])
        width.append(hi[narrow] - lo[narrow])
    M = np.vstack(pinned)
    if M.shape[0] == 0:
        return np.eye(n), False
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    r = int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    T = np.hstack([Vt[:r].T * (KEEP_TOL / s[:r]), Vt[r:].T])
    # the pinned rows leave z within ||half-widths|| / smallest singular value of any point inside them
    full = r == n and 0.5 * np.linalg.norm(np.concatenate(width)) / s[n - 1] <= PIN_TOL * (1.0 + np.linalg.norm(z0))
    return T, bool(full)


def _settings(**extra):
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.max_iter = MAX_ITER
    s.tol_gap_abs = SOLVER_TOL
    s.tol_gap_rel = SOLVER_TOL
    s.tol_feas = SOLVER_TOL
    s.tol_infeas_abs = 1e-14  # clarabel's 1e-8 accepts false infeasibility certificates with 1e-9 slabs
    s.tol_infeas_rel = 1e-14
    s.equilibrate_max_scaling = 1e8  # rows along pinned directions have entries ~KEEP_TOL in y
    s.equilibrate_min_scaling = 1e-8
    for key, value in extra.items():
        setattr(s, key, value)
    return s


def _clarabel(P, q, Aeq, beq, Ain, bin_, z0, T, settings):
    """One attempt: clarabel on x = x0 + Tf y, x0 = (z0, 0), Tf = blockdiag(T, I); returns (status, x)."""
    nx = P.shape[0]
    n = T.shape[0]
    Tf = np.eye(nx)
    Tf[:n, :n] = T
    x0 = np.zeros(nx)
    x0[:n] = z0
    Py = Tf.T @ P @ Tf
    Py = 0.5 * (Py + Py.T)
    qy = Tf.T @ (q + P @ x0)
    A = np.vstack([Aeq, Ain]) @ Tf
    b = np.concatenate([beq - Aeq @ x0, bin_ - Ain @ x0])
    cones = []
    if Aeq.shape[0]:
        cones.append(clarabel.ZeroConeT(Aeq.shape[0]))
    if Ain.shape[0]:
        cones.append(clarabel.NonnegativeConeT(Ain.shape[0]))
    if not cones:  # unconstrained: give clarabel one trivial row 0 <= 0
        A, b = np.zeros((1, nx)), np.zeros(1)
        cones = [clarabel.NonnegativeConeT(1)]
    solver = clarabel.DefaultSolver(sp.triu(sp.csc_matrix(Py)).tocsc(), qy, sp.csc_matrix(A), b, cones, settings)
    sol = solver.solve()
    return sol.status, x0 + Tf @ np.asarray(sol.x, dtype=float)


def _solve(P, q, Aeq, beq, Ain, bin_, z0, T, what):
    """Minimise 1/2 x'Px + q'x s.t. Aeq x = beq, Ain x <= bin_ (x = (z, extra)); return x or raise RuntimeError."""
    statuses = []
    for attempt in _ATTEMPTS:
        opts = dict(attempt)
        Ta = T if opts.pop("transform") else np.eye(T.shape[0])
        status, x = _clarabel(P, q, Aeq, beq, Ain, bin_, z0, Ta, _settings(**opts))
        if status == clarabel.SolverStatus.Solved:
            last_attempts.append((what, len(statuses)))
            return x
        statuses.append(str(status))
    raise RuntimeError(f"lexref: clarabel did not report Solved at {what}: statuses {statuses} (one per attempt)")


def lexicographic(n, E, e, G, lo, hi, levels):
    """Strict-priority least squares with inequalities, solved as a cascade of clarabel QPs.

    levels: list of dicts {"C": (r, n) array, "e": (r,) array, optional "G", "lo", "hi"}.
    Returns (z, costs) where costs[k] = f_k at the optimum (the optimal value of level k, i.e. ||w_k*||^2 +
    normalised violation^2).  Raises RuntimeError if clarabel does not report Solved at some level.
    """
    E = _rows(E, n)
    e = _vec(e, E.shape[0], 0.0)
    G = _rows(G, n)
    lo = _vec(lo, G.shape[0], -np.inf)
    hi = _vec(hi, G.shape[0], np.inf)
    parsed = [_level(lev, n) for lev in levels]
    last_attempts.clear()

    kept = [(G, lo, hi)]  # two-sided rows on z alone: the hard ones, then each solved level's
    costs = []
    z = np.zeros(n)
    for k, (C, ek, Gk, lok, hik, nrm) in enumerate(parsed):
        T, full = _coordinates(kept, n, z)
        if not full:
            r = C.shape[0]
            iu = np.flatnonzero(np.isfinite(hik))
            il = np.flatnonzero(np.isfinite(lok))
            nu, nl = iu.size, il.size
            nv = nu + nl
            nx = n + r + nv
            # cost ||w||^2 + sum p^2 / nrm^2 + sum m^2 / nrm^2 (clarabel minimises 1/2 x'Px)
            P = np.diag(2.0 * np.concatenate([np.zeros(n), np.ones(r), 1.0 / nrm[iu] ** 2, 1.0 / nrm[il] ** 2]))
            # equalities: E z = e ; C z - w = e_k
            Aeq = np.vstack([np.hstack([E, np.zeros((E.shape[0], nx - n))]),
                             np.hstack([C, -np.eye(r), np.zeros((r, nv))])])
            beq = np.concatenate([e, ek])
            # inequalities: kept rows ; G_k z - p <= hi_k ; lo_k - G_k z <= m ; p, m >= 0
            A0, b0 = _inequalities(kept, n, nx)
            S = np.eye(nv)
            Ain = np.vstack([A0,
                             np.hstack([Gk[iu], np.zeros((nu, r)), -S[:nu]]),
                             np.hstack([-Gk[il], np.zeros((nl, r)), -S[nu:]]),
                             np.hstack([np.zeros((nv, n + r)), -S])])
            bin_ = np.concatenate([b0, hik[iu], -lok[il], np.zeros(nv)])
            z = _solve(P, np.zeros(nx), Aeq, beq, Ain, bin_, z, T, f"level {k}")[:n]
        costs.append(level_costs(z, [levels[k]])[0])
        # keep level k at its optimum: residual slabs, inequality rows relaxed by their optimal violation
        if C.shape[0]:
            target = C @ z  # = e_k + w_k*
            tol = KEEP_TOL * (1.0 + np.abs(target))
            kept.append((C, target - tol, target + tol))
        if Gk.shape[0]:
            up, dn = _violation(Gk, lok, hik, z)
            h2, l2 = hik.copy(), lok.copy()
            fh, fl = np.isfinite(hik), np.isfinite(lok)
            h2[fh] += up[fh] + KEEP_TOL * (1.0 + np.abs(hik[fh]) + up[fh])
            l2[fl] -= dn[fl] + KEEP_TOL * (1.0 + np.abs(lok[fl]) + dn[fl])
            kept.append((Gk, l2, h2))

    # tie-break: min ||z||^2 with every level kept
    T, full = _coordinates(kept, n, z)
    if not full:
        Ain, bin_ = _inequalities(kept, n, n)
        z = _solve(2.0 * np.eye(n), np.zeros(n), E, e, Ain, bin_, z, T, "the final min-norm level")
    return z, costs


# ---------------------------------------------------------------------------------------------------------------
# Checking a candidate with exactly feasible points
# ---------------------------------------------------------------------------------------------------------------

CHECK_RANK_RTOL = 1e-10
"""Singular values of the stacked equalities (E, C_j for j < k) below this times the largest count as free."""

CHECK_DROP_RTOL = 1e-12
"""A row with ||row N|| <= CHECK_DROP_RTOL ||row|| does not depend on y: it is a constant, dropped from the QP."""

CHECK_FEAS_RTOL = 1e-13
"""A row counts as violated when off by more than this times (1 + |bound| + |row| . |z'|) (floating-point scale)."""

CHECK_TIKHONOV = 1e-10
"""delta = CHECK_TIKHONOV * max diagonal of the level QP's Hessian (at least 1e-300)."""

CHECK_PROX_PASSES = 3
"""Proximal refinement passes (the same QP with delta ||x - x_prev||^2) after the Tikhonov solve."""

CHECK_RETRY_RELAX = 1e-14
"""On a quadprog failure, rows active at y = 0 are relaxed by this times (1 + |bound|) for one retry."""

last_check: list[str] = []
"""Diagnostics of the last ``check_levels`` call, one entry per level: "solved" (quadprog answered), "retried"
(answered once the rows active at the candidate were relaxed by CHECK_RETRY_RELAX), "fallback" (quadprog failed
twice: best[k] is f_k at the candidate itself, a vacuous bound) or "trivial" (no free direction, or f_k constant
along them: the candidate is optimal there without a QP, best[k] = f_k(z) exactly)."""

last_check_info: list[dict] = []
"""Per level of the last ``check_levels`` call: the reported point ``z`` (exactly feasible), ``dim`` (free
directions), ``t`` (the scale-back factor: 1.0 when the QP answer was feasible as it was, 0.0 when the point is the
candidate), ``drift`` (largest change of E z and C_j z, j < k, from the candidate to the point, over
1 + |C_j| |z|: rounding in N) and ``widened`` (largest amount, over 1 + |bound|, by which a hard row had to be widened
to contain the candidate: 0 for a candidate that is exactly feasible)."""


def _null_space(M, n):
    """Orthonormal basis (n, d) of the null space of M by SVD of its unit-normalised rows, rank cut at CHECK_RANK_RTOL *
    the largest singular value."""
    if M.shape[0] == 0:
        return np.eye(n)
    nrm = np.linalg.norm(M, axis=1)
    M = M[nrm > 0] / nrm[nrm > 0, None]  # unit rows: the rank decision does not depend on the rows' weights
    if M.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    r = int(np.sum(s > CHECK_RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    return Vt[r:].T.copy()


def _feas_tol(M, bound, zp):
    """CHECK_FEAS_RTOL in the floating-point scale of evaluating M z' against ``bound``."""
    return CHECK_FEAS_RTOL * (1.0 + np.abs(bound) + np.abs(M) @ np.abs(zp))


def _max_excess(rows, zp):
    """Largest violation of the two-sided rows at zp, each divided by its tolerance (> 1: violated)."""
    worst = 0.0
    for M, lo, hi in rows:
        g = M @ zp
        fh, fl = np.isfinite(hi), np.isfinite(lo)
        if np.any(fh):
            worst = max(worst, float(np.max((g[fh] - hi[fh]) / _feas_tol(M[fh], hi[fh], zp))))
        if np.any(fl):
            worst = max(worst, float(np.max((lo[fl] - g[fl]) / _feas_tol(M[fl], lo[fl], zp))))
    return worst


def _scale_back(rows, z, step):
    """Largest t in [0, 1] with z + t step feasible for every two-sided row (z is feasible)."""
    t = 1.0
    for M, lo, hi in rows:
        g0, d = M @ z, M @ step
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.isfinite(hi) & (d > 0)
            if np.any(up):
                t = min(t, float(np.min((hi[up] - g0[up]) / d[up])))
            dn = np.isfinite(lo) & (d < 0)
            if np.any(dn):
                t = min(t, float(np.min((lo[dn] - g0[dn]) / d[dn])))
    return max(0.0, t)


def _quadprog(H, a, Cq, bq):
    """quadprog with Tikhonov delta I, then CHECK_PROX_PASSES proximal passes, then a polish; returns x.

    Raises ValueError when the first solve fails.  The polish: with delta ~1e-10 the Hessian's condition number is
    ~1e10 and quadprog's own answer misses its active constraints by up to ~1e-11 (absolute, unit normals); the
    answer is projected (minimum-norm correction) onto its active set (quadprog's ``iact``, plus any constraint it
    left violated) so that those hold to machine precision, as an active-set answer should.  The projection is
    kept only if it lowers the worst violation.
    """
    # quadprog tests some quantities against absolute thresholds: on a Hessian ~1e7 (costs ~1e6) it stops at points
    # far from stationary, without an error.  Dividing the cost by its largest diagonal entry changes nothing else.
    dmax = float(np.max(np.diag(H))) if H.size else 0.0
    scale = dmax if dmax > 0.0 else 1.0
    delta = max(CHECK_TIKHONOV * dmax, 1e-300) / scale
    H, a = H / scale, a / scale
    Hd = H + 2.0 * delta * np.eye(H.shape[0])  # + delta ||x - x_prev||^2
    kwargs = {} if Cq.shape[1] == 0 else {"C": Cq, "b": bq}
    x = np.zeros(H.shape[0])
    active = np.zeros(0, dtype=int)
    for p in range(1 + CHECK_PROX_PASSES):
        try:
            sol = quadprog.solve_qp(Hd, a + 2.0 * delta * x, **kwargs)
        except ValueError:
            if p == 0:
                raise
            break  # keep the previous pass
        xn = np.asarray(sol[0], dtype=float)
        if not np.all(np.isfinite(xn)):
            if p == 0:
                raise ValueError("quadprog returned a non-finite point")
            break
        x = xn
        iact = np.asarray(sol[5], dtype=int)
        active = iact[iact > 0] - 1
    if Cq.shape[1] == 0:
        return x
    res = Cq.T @ x - bq
    W = np.union1d(active, np.flatnonzero(res < 0.0))
    if W.size:
        CW = Cq[:, W]
        xp = x + np.linalg.lstsq(CW.T, bq[W] - CW.T @ x, rcond=None)[0]
        if np.all(np.isfinite(xp)) and np.min(Cq.T @ xp - bq) > np.min(res):
            x = xp
    return x


def check_levels(z, n, E, e, G, lo, hi, levels) -> list[float]:
    """For a candidate z (feasible for the hard rows), return best[k] for each level k: an upper bound,
    attained by an exactly feasible point, on  min f_k(z')  over z' with
        E z' = e,  lo <= G z' <= hi,
        C_j z' = C_j z           for every level j < k   (held EXACTLY at the candidate's values),
        lo_j - v_j <= G_j z' <= hi_j + v_j  for every level j < k that has inequality rows,
                                   where v_j is the candidate's own violation of those rows.
    If the candidate is lexicographically optimal then f_k(z) <= best[k] + tiny for every k.

    Method: z' = z + N y with N an orthonormal null-space basis of [E; C_0; ...; C_{k-1}] (so the equalities hold
    for every y up to rounding in N); the level QP in (y, normalised violation slacks of level k's own rows) is
    solved by quadprog (Goldfarb-Idnani, an active-set method: the constraints active at its answer hold to
    machine precision) with a Tikhonov term and proximal refinement; the answer is then pulled back towards the
    candidate (y = 0, feasible) along the segment until every row holds to CHECK_FEAS_RTOL, and best[k] is f_k
    there.  If a hard row of E z = e / lo <= G z <= hi is not met by the candidate itself, the inequality is
    widened just enough to contain it (``last_check_info[k]["widened"]`` says by how much) and E z' = E z is held
    instead of E z' = e: the checker can only be as feasible as its starting point.  Never raises on a solver
    failure: ``last_check`` records, per level, how best[k] was obtained (see there).
    """
    z = np.asarray(z, dtype=float).reshape(-1)
    if z.size != n:
        raise ValueError(f"expected a candidate of length {n}, got {z.size}")
    E = _rows(E, n)
    e = _vec(e, E.shape[0], 0.0)
    G = _rows(G, n)
    lo = _vec(lo, G.shape[0], -np.inf)
    hi = _vec(hi, G.shape[0], np.inf)
    parsed = [_level(lev, n) for lev in levels]
    f_cand = level_costs(z, levels)
    last_check.clear()
    last_check_info.clear()

    # hard rows, widened (only) where the candidate itself is outside them
    g0 = G @ z
    hi_w, lo_w = np.maximum(hi, g0), np.minimum(lo, g0)
    with np.errstate(invalid="ignore"):
        wid = np.concatenate([np.where(np.isfinite(hi), g0 - hi, 0.0), np.where(np.isfinite(lo), lo - g0, 0.0)])
        scl = np.concatenate([1.0 + np.abs(np.where(np.isfinite(hi), hi, 0.0)),
                              1.0 + np.abs(np.where(np.isfinite(lo), lo, 0.0))])
    widened = float(np.max(np.maximum(wid, 0.0) / scl)) if wid.size else 0.0
    rows = [(G, lo_w, hi_w)]  # two-sided rows the reported points must satisfy: hard, then each level's relaxed
    eqs = [E]  # rows held at their candidate values

    best = []
    for k, (C, ek, Gk, lok, hik, nrm) in enumerate(parsed):
        stack = np.vstack(eqs)
        N = _null_space(stack, n)
        d = N.shape[1]
        y = np.zeros(d)
        status = "trivial"
        if d > 0:
            # cost ||A y - r||^2 + sum s_i^2 over x = (y, s): s_i >= normalised violation of level k's own row i
            A, r = C @ N, ek - C @ z
            Gn, gk0 = (Gk @ N) / nrm[:, None], (Gk @ z) / nrm
            finite = np.isfinite(lok) | np.isfinite(hik)
            live = finite & (np.linalg.norm(Gn, axis=1) > CHECK_DROP_RTOL)
            isl = np.flatnonzero(live)
            ns = isl.size
            nx = d + ns
            H = np.zeros((nx, nx))
            H[:d, :d] = 2.0 * A.T @ A
            H[d:, d:] = 2.0 * np.eye(ns)
            H = 0.5 * (H + H.T)
            aq = np.zeros(nx)
            aq[:d] = 2.0 * A.T @ r
            if np.max(np.diag(H), initial=0.0) > 0.0:
                # constraints Cq' x >= bq, one row per finite side, each with its value at the candidate (y = 0)
                cols, rhs, act0, bnd = [], [], [], []
                for M, rlo, rhi in rows:
                    MN = M @ N
                    keep = np.linalg.norm(MN, axis=1) > CHECK_DROP_RTOL * np.linalg.norm(M, axis=1)
                    gz = M @ z
                    for sgn, b in ((-1.0, rhi), (1.0, rlo)):
                        sel = keep & np.isfinite(b)
                        for i in np.flatnonzero(sel):
                            c = np.zeros(nx)
                            c[:d] = sgn * MN[i]
                            cols.append(c)
                            rhs.append(sgn * (b[i] - gz[i]))  # sgn MN y >= sgn (b - M z)
                            bnd.append(b[i])
                            act0.append(abs(b[i] - gz[i]) <= _feas_tol(M[i], b[i], z))
                for j, i in enumerate(isl):
                    for sgn, b in ((-1.0, hik[i] / nrm[i]), (1.0, lok[i] / nrm[i])):
                        if np.isfinite(b):  # s + sgn Gn y >= sgn (b - gk0)
                            c = np.zeros(nx)
                            c[:d] = sgn * Gn[i]
                            c[d + j] = 1.0
                            cols.append(c)
                            rhs.append(sgn * (b - gk0[i]))
                            bnd.append(b)
                            act0.append(False)
                    c = np.zeros(nx)
                    c[d + j] = 1.0
                    cols.append(c)
                    rhs.append(0.0)
                    bnd.append(0.0)
                    act0.append(False)
                Cq = np.array(cols).T if cols else np.zeros((nx, 0))
                bq = np.array(rhs)
                bnd = np.abs(np.array(bnd))
                act0 = np.array(act0, dtype=bool)
                cn = np.linalg.norm(Cq, axis=0)
                Cq, bqn = Cq / cn, bq / cn  # unit constraint normals
                x = None
                try:
                    x = _quadprog(H, aq, Cq, bqn)
                    status = "solved"
                except ValueError:
                    try:
                        relaxed = bq - CHECK_RETRY_RELAX * (1.0 + bnd) * act0
                        x = _quadprog(H, aq, Cq, relaxed / cn)
                        status = "retried"
                    except ValueError:
                        status = "fallback"
                if x is not None:
                    y = x[:d]
        # step 4: exactly feasible (rows of the hard set and of the relaxed levels above), scaling back if needed
        t = 1.0
        step = N @ y
        zp = z + step
        if _max_excess(rows, zp) > 1.0:
            t = _scale_back(rows, z, step)
            zp = z + N @ (t * y)
            if _max_excess(rows, zp) > 1.0:  # rounding in the ratio test: shrink a little, else the candidate
                t *= 1.0 - 1e-9
                zp = z + N @ (t * y)
                if _max_excess(rows, zp) > 1.0:
                    t, zp = 0.0, z.copy()
        bk = f_cand[k] if np.array_equal(zp, z) else level_costs(zp, [levels[k]])[0]
        best.append(float(bk))
        drift = max((float(np.max(np.abs(Mq @ (zp - z)) / (1.0 + np.abs(Mq) @ np.abs(z)))) for Mq in eqs if Mq.shape[0]),
                    default=0.0)
        last_check.append(status)
        last_check_info.append({"z": zp, "dim": d, "t": t, "drift": drift, "widened": widened})

        # hold level k for the levels below: C_k exactly at the candidate, G_k relaxed by its own violation
        if C.shape[0]:
            eqs.append(C)
        if Gk.shape[0]:
            up, dn = _violation(Gk, lok, hik, z)
            v = np.maximum(up, dn)
            gk = Gk @ z
            rows.append((Gk, np.minimum(lok - v, gk), np.maximum(hik + v, gk)))  # min/max: y = 0 exactly inside
    return best

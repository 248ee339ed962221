"""Strict priorities: a lexicographic sequence of least-squares levels on the condensed variable.

After condensation (:mod:`gaussqp.qp`) every task is rows ``C z ≈ e`` on ``z`` (``u = u1 + L z``,
``L Lᵀ = N⁻¹``). A stack of levels ``0, 1, …`` is solved lexicographically::

    hard:     E z = e  (consistent rows),  lo ≤ G z ≤ hi
    level k:  minimise f_k(z) = ‖C_k z − e_k‖² + Σ_i (v_i / ‖g_i‖)²  among the optima of the levels above
    last:     minimise ½ zᵀ P z = (u − u1)ᵀ N (u − u1)  — the paper's principle as the tie-break

(``v_i`` the violation of an inequality row ``g_i`` placed at level ``k``, in units of that row's
norm; none for a level of tasks only.)

One solver, :func:`solve`: a null-space cascade (Kanoun et al. 2011, Escande et al. 2014, here on
the metric's coordinates). ``z = z_k + Z_k y`` with ``Z_k`` an orthonormal basis of the directions
no level above constrains. Level ``k``:

1. ``C_k Z_k`` is factored by a column-pivoted QR of its transpose, ``(C_k Z_k)ᵀ Π = Q R``; its
   rank is the number of ``|R_ii| > rcond · s_k`` with ``s_k`` the level's own scale (the size
   ``C_k`` would have without cancellation), not what is left of it.
2. The least-squares, least-norm step ``y = Q₁ (R₁ᵀ)⁺ Πᵀ(e_k − C_k z_k)`` is taken when it keeps
   every inequality (then it is the level's optimum: the same minimum as without inequalities).
   A step is blocked only by a bound it newly leaves; where it starts — the answer of the levels
   above, accepted within :data:`ACTIVE_TOL` — counts as inside.
   Otherwise — or when the level has inequality rows of its own — the level is the convex QP
   ``min_y ‖C_k Z_k y − r_k‖² (+ violation)`` under the inequalities. First, directions that two
   active bounds facing each other hold fixed are taken out (:func:`_implicit_equalities`); a
   level with nothing left to move then stays, and one already optimal where it stands is
   taken as it is. Else the backend solves it: on DAQP, its proximal-point loop (the Hessian
   ``2 (CZ)ᵀ CZ`` is only semi-definite), then proximal passes ``‖·‖² + ε‖y − y_prev‖²`` of
   strictly convex solves, then Clarabel; any other backend by proximal passes.
   Every such answer must pass :func:`kkt_certificate` — its KKT conditions, with multipliers
   found by non-negative least squares on the rows active at the answer, independent of what the
   backend claims — or the next attempt is made, and the level fails when none passes (never
   returned as success).
3. The optimal residual ``w_k* = C_k z − e_k`` (and violation) of a level is unique (its cost is
   strictly convex in them), so the optimal set of level ``k`` is exactly ``{C_k z = e_k + w_k*}``
   within the feasible set: ``Z_{k+1} = Z_k Q₂`` (the null space of ``C_k Z_k``); bounds with a
   clearly positive multiplier are active on that whole set and leave ``Z_{k+1}`` too; and a
   level's own inequality rows join the hard ones, widened by their optimal violation.

Without inequalities this is the nested pseudo-inverse ``z_k = z_{k−1} + Z (C_k Z)⁺(e_k − C_k
z_{k−1})`` (Siciliano & Slotine 1991) — :func:`closed_form` is this same function with no
inequality rows. The last level, ``½ zᵀPz`` on ``Z_K``, is strictly convex (a plain QP when its
minimiser ``y = −(ZᵀPZ)⁻¹ZᵀP z_K`` leaves a bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import nnls

from . import kernels
from .errors import DefinitionError
from .linalg import RCOND
from .solvers import DAQP_NATIVE, SETTINGS, Backend, BackendResult, run
from .solvers import backend as make_backend

#: Slack (relative to ``1 + |value|``) within which an inequality counts as met by a level's
#: least-squares step (else the level is a QP), and within which a level below may start from a
#: point that misses it — the controller's own test of an answer (:data:`gaussqp.qp.FEASIBILITY_TOL`).
ACTIVE_TOL = 1e-7
#: A level's QP answer is accepted when its KKT stationarity residual is at most this, relative
#: to the size of the gradient's terms (:func:`kkt_certificate`); rows within
#: ``CERTIFICATE_ACTIVE_TOL (1 + |a·x|)`` of a bound may carry a multiplier there (the size of
#: the controller's feasibility tolerance, :data:`gaussqp.qp.FEASIBILITY_TOL`). (The tests'
#: certificates are checked against it: tests/test_priorities_whole_body.py.)
KKT_TOL, CERTIFICATE_ACTIVE_TOL = 1e-6, 1e-7
#: Proximal weight of a level's semi-definite QP, relative to its Hessian's largest diagonal
#: entry; at most this many passes (backends other than DAQP, whose own loop iterates); and the
#: stationarity at which DAQP's loop stops (its ``eta_prox``, on the same scale).
PROX_EPS, PROX_PASSES, PROX_ETA = 1e-6, 60, 1e-11
#: A level's optimal violation keeps its rows below it widened by this much more (relative).
KEEP_TOL = 1e-9
#: A bound whose multiplier exceeds this share of the level's gradient scale is pinned (kept as an
#: equality below: it is active on the level's whole optimal set); rank cut of the pinned rows.
PIN_TOL, PIN_RCOND = 1e-6, 1e-9
#: A kept row whose coefficient on the free directions is below this share of its own norm is a
#: constant settled above (over the free directions it moves by less than its rounding once
#: normalised: kept, it made DAQP and quadprog call feasible levels infeasible); the answer is
#: still checked against it (:func:`gaussqp.qp.rejection`).
SETTLED_RCOND = 1e-6
#: Two active rows whose unit normals are this close to opposite (``cos ≤ −1 + FACING_TOL``, ~1.4
#: mrad) hold their direction fixed (:func:`_implicit_equalities`).
FACING_TOL = 1e-6


@dataclass
class Level:
    """One priority level: rows ``C z ≈ e`` (weights already applied as ``√w``), and the tasks in it."""

    priority: int
    C: np.ndarray
    e: np.ndarray
    tasks: list[str]
    #: the size ``C`` would have without cancellation (ranks are decided relative to it; None: ‖C‖_F)
    scale: float | None = None
    #: inequality rows ``lo ≤ G z ≤ hi`` whose violation this level minimises (None: none)
    G: np.ndarray | None = None
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None


@dataclass
class LevelReport:
    """What one level of the cascade achieved — the evidence that it is the lexicographic optimum."""

    priority: int
    tasks: list[str]
    residual: float  #: ‖C z − e‖ at the answer (in the condensed, weighted units)
    violation: float  #: ‖v / ‖g‖‖ of the level's own inequality rows (0 without)
    rank: int  #: directions the level fixed (column-pivoted QR)
    qp: bool  #: an inequality blocked its least-squares step: solved as a QP and certified
    stationarity: float  #: relative KKT stationarity residual of that QP (0 for a least-squares step)
    iterations: int  #: the backend's iterations on this level


@dataclass
class Solution(BackendResult):
    """A prioritised answer: :class:`~gaussqp.solvers.BackendResult` plus one report per level."""

    levels: list[LevelReport] = field(default_factory=list)
    hard_rank: int = 0  #: rank of the hard equality rows ``E``


#: where DAQP gives up on a pass or a level (interior point: a time and iteration cap, and no
#: trouble with degenerate vertices)
_CLARABEL = make_backend("clarabel")


class LevelFailure(Exception):
    """A level's QP had no certified answer (internal: becomes a failed :class:`Solution`)."""


def closed_form(levels: list[Level], E: np.ndarray | None, e: np.ndarray | None, n: int,
                rcond: float = RCOND) -> tuple[np.ndarray, list[int]]:
    """The lexicographic least-squares, least-norm ``z`` for equality levels (no inequality).

    Returns ``z`` and the rank each level (hard rows first, if any) added.
    """
    if any(lv.G is not None for lv in levels):
        raise DefinitionError("the lexicographic closed form has no inequality below the top level; "
                              "the controller solves such a stack as a QP (hierarchy.solve)")
    sol = _cascade(None, 2.0 * np.eye(n), E, e, None, None, None, levels, rcond, None)
    assert sol.z is not None  # no inequality: every level is a least-squares step
    hard = [] if E is None or not E.shape[0] else [sol.hard_rank]
    return sol.z, hard + [lv.rank for lv in sol.levels]


def solve(backend: Backend | None, P: np.ndarray, E, e, G, lo, hi, levels: list[Level],
          rcond: float = RCOND, G_offset: np.ndarray | None = None) -> Solution:
    """The prioritised problem by the null-space cascade (module docstring); level QPs on
    ``backend`` (DAQP natively when ``None``). ``G_offset``: the rows' values at ``z = 0`` (their
    tolerances are relative to their values in their own units, as the controller's answer
    check). A level without a certified answer, or a backend's exception, is a failed
    :class:`Solution` naming the level — never an answer."""
    try:
        with np.errstate(all="ignore"):
            return _cascade(backend, P, E, e, G, lo, hi, levels, rcond, G_offset)
    except LevelFailure as failure:
        return Solution(None, False, str(failure), None)
    except Exception as exc:  # noqa: BLE001 - a backend's own exception types
        return Solution(None, False, f"{type(exc).__name__}: {exc}", None)


def _cascade(backend, P, E, e, G, lo, hi, levels: list[Level], rcond: float, G_offset) -> Solution:
    n = P.shape[0]
    hard = E is not None and E.shape[0] > 0
    blocks = ([E] if hard else []) + [lv.C for lv in levels]
    targets = ([e] if hard else []) + [lv.e for lv in levels]
    C_all = np.vstack(blocks) if blocks else np.zeros((0, n))
    e_all = np.concatenate(targets) if targets else np.zeros(0)
    offsets = np.cumsum([0] + [b.shape[0] for b in blocks]).astype(np.int64)
    scales = np.array(([_frobenius(E)] if hard else []) + [max(lv.scale or 0.0, _frobenius(lv.C)) for lv in levels])
    #: 0: a least-squares step unless a bound blocks it; 1: always a QP (own inequalities); 2: the
    #: hard rows, always taken (the first level a bound blocks restores feasibility)
    mode = np.array(([2] if hard else []) + [1 if lv.G is not None else 0 for lv in levels], dtype=np.int64)
    A = np.zeros((0, n)) if G is None else np.ascontiguousarray(G)
    A_lo = np.zeros(0) if G is None else lo
    A_hi = np.zeros(0) if G is None else hi
    A_o = np.zeros(A.shape[0]) if G_offset is None else G_offset
    ranks = np.zeros(len(blocks), dtype=np.int64)
    residuals = np.zeros(len(blocks))
    z, Z = np.zeros(n), np.eye(n)
    qp_reports: dict[int, LevelReport] = {}
    iterations, k = 0, 0
    while True:
        z, Z, Z_next, k, status = kernels.lex_levels(C_all, e_all, offsets, scales, mode, P, z, Z, A, A_lo, A_hi, A_o,
                                                     k, rcond, ACTIVE_TOL, ranks, residuals)
        if status != kernels.OK:
            raise LevelFailure(f"the cascade's arithmetic failed (status {status}: non-finite rows, or an effort "
                               "Hessian that is not positive definite)")
        if k < 0:
            break
        kept = _on_null_space(A, A_lo, A_hi, A_o, z, Z)  # the kept rows on the free directions
        implied = _implicit_equalities(*kept)
        if implied.shape[0]:  # rows the bounds themselves hold fixed: out of the free directions, here and below
            Z_next = Z_next @ _null_space_of_unit_rows(implied @ (Z.T @ Z_next)) if Z_next.shape[1] else Z_next
            Z = Z @ _null_space_of_unit_rows(implied)
            kept = _on_null_space(A, A_lo, A_hi, A_o, z, Z)
        if k == len(blocks):  # the effort, ½ zᵀPz over what is left, blocked by a bound: strictly convex QP
            if Z.shape[1]:
                H, f = Z.T @ P @ Z, Z.T @ (P @ z)
                y, its = _strict_qp(backend, H, f, *kept)
                z = z + Z @ y
                iterations += its
            break
        lv = levels[k - hard]
        CZ = lv.C @ Z
        if lv.G is None and _frobenius(CZ) <= rcond * scales[k]:
            # once the bounds' own fixes are out, nothing is left for this level to move: it stays
            y, its, stat, pinned = np.zeros(Z.shape[1]), 0, 0.0, np.zeros((0, Z.shape[1]))
        else:
            y, its, stat, pinned = _level_qp(backend, lv, CZ, lv.e - lv.C @ z, Z, z, kept)
        z = z + Z @ y
        iterations += its
        qp_reports[k] = LevelReport(lv.priority, lv.tasks, _norm(lv.C @ z - lv.e), _violation(lv, z), int(ranks[k]),
                                    True, stat, its)
        if pinned.shape[0] and Z_next.shape[1]:  # bounds active on the whole optimal set: kept as equalities
            Z_next = Z_next @ _null_space_of_unit_rows(pinned @ (Z.T @ Z_next))
        if lv.G is not None:  # its rows join the hard ones, widened by their (unique) optimal violation
            assert lv.lo is not None and lv.hi is not None  # set together with G
            g = lv.G @ z
            widen = np.maximum(np.maximum(g - lv.hi, lv.lo - g), 0.0) + KEEP_TOL * (1.0 + np.abs(g))
            A = np.vstack([A, lv.G])
            A_lo, A_hi = np.concatenate([A_lo, lv.lo - widen]), np.concatenate([A_hi, lv.hi + widen])
            A_o = np.concatenate([A_o, np.zeros(lv.G.shape[0])])
        Z, k = Z_next, k + 1
    reports = [qp_reports.get(i + hard) or LevelReport(lv.priority, lv.tasks, float(residuals[i + hard]), 0.0,
                                                       int(ranks[i + hard]), False, 0.0, 0)
               for i, lv in enumerate(levels)]
    return Solution(z, True, "optimal (every level certified)", iterations, levels=reports,
                    hard_rank=int(ranks[0]) if hard else 0)


def _on_null_space(A, lo, hi, o, z, Z):
    """Rows ``lo ≤ A(z + Z y) ≤ hi`` as rows on ``y``: ``(A Z, lo − A z, hi − A z)``, without the
    rows left with next to no coefficient (``‖a Z‖ ≤ SETTLED_RCOND ‖a‖``: constants the levels above settled —
    a backend that normalises rows would blow their rounding up), and with a bound that
    ``y = 0`` misses within the tolerance an accepted level may leave (:data:`ACTIVE_TOL`) relaxed
    onto it, and one within rounding of it moved onto it —
    a backend must not call the answer of the levels above infeasible, or a degenerate vertex
    inconsistent, for a last-digit difference."""
    Az = A @ z
    AZ = A @ Z
    keep = np.sum(AZ * AZ, axis=1) > SETTLED_RCOND**2 * np.sum(A * A, axis=1)
    scale = 1.0 + np.abs(Az + o)  # (the rows' values in their own units)
    low, up = lo - Az, hi - Az
    out = ACTIVE_TOL * scale  # relaxed onto y = 0 (never tightened) ...
    low = np.where((low > 0.0) & (low <= out), 0.0, low)
    up = np.where((up < 0.0) & (up >= -out), 0.0, up)
    last = 1e-12 * scale  # ... and a last-digit gap closed either way (a degenerate vertex stays consistent)
    low = np.where(np.abs(low) <= last, 0.0, low)
    up = np.where(np.abs(up) <= last, 0.0, up)
    return AZ[keep], low[keep], up[keep]


def _implicit_equalities(AZ, low, up) -> np.ndarray:
    """Directions (rows, in ``Z``'s coordinates) that the bounds hold fixed on the whole feasible
    set, from the kept rows on ``y`` (:func:`_on_null_space`): two rows active where the level
    stands whose half-spaces face each other (``a·y ≤ 0`` and ``a·y ≥ 0``,
    unit normals with ``cos ≤ −1 + FACING_TOL``). Left free, they make a degenerate vertex (or a
    wedge a few mrad wide) on which DAQP and quadprog were seen to fail; kept as equalities they
    are exact (or give up that wedge: the answer stays feasible, and the level certified on the rest)."""
    if not AZ.shape[0] or not AZ.shape[1]:
        return np.zeros((0, AZ.shape[1]))
    norms = np.sqrt(np.sum(AZ * AZ, axis=1))
    normals = np.vstack([AZ[up == 0.0] / norms[up == 0.0, None], -AZ[low == 0.0] / norms[low == 0.0, None]])
    if normals.shape[0] < 2:
        return np.zeros((0, AZ.shape[1]))
    facing = np.triu(normals @ normals.T < -1.0 + FACING_TOL, 1)
    return normals[np.unique(np.nonzero(facing)[0])]


def _null_space_of_unit_rows(F: np.ndarray) -> np.ndarray:
    """An orthonormal basis (columns) of the null space of ``F``, its rows normalised first (bound
    rows of any units; rank at :data:`PIN_RCOND`)."""
    norms = np.sqrt(np.sum(F * F, axis=1))
    F = F[norms > PIN_RCOND] / norms[norms > PIN_RCOND, None]
    if not F.shape[0]:
        return np.eye(F.shape[1])
    Q, R, _ = kernels.qr_pivoted(np.ascontiguousarray(F.T))
    rank = int(np.sum(np.abs(np.diag(R)) > PIN_RCOND))
    return Q[:, rank:]


def _level_qp(backend, lv: Level, CZ, r, Z, z, kept):
    """Level ``k`` as a QP in ``x = (y, s)``: ``min ‖CZ y − r‖² + Σ (s_i/‖g_i‖)²`` under the kept
    inequalities and, for the level's own rows, ``lo − s ≤ G(z + Z y) ≤ hi + s``, ``s ≥ 0``.

    Returns ``y``, iterations, the certificate's stationarity and the kept rows (on ``y``) whose
    multiplier is clearly positive: a convex QP's multipliers serve every optimal point, so these
    rows are active on the level's whole optimal set and the levels below keep them as equalities
    (Escande et al. 2014) — which also spares them degenerate vertices. Raises :class:`LevelFailure`."""
    dim = Z.shape[1]
    m = 0 if lv.G is None else lv.G.shape[0]
    H = np.zeros((dim + m, dim + m))
    H[:dim, :dim] = 2.0 * (CZ.T @ CZ)
    f = np.zeros(dim + m)
    f[:dim] = -2.0 * (CZ.T @ r)
    rows, low, up = [], [], []
    AZ, A_low, A_up = kept
    if AZ.shape[0]:
        rows.append(np.hstack([AZ, np.zeros((AZ.shape[0], m))]))
        low.append(A_low)
        up.append(A_up)
    if m:
        assert lv.G is not None and lv.lo is not None and lv.hi is not None  # m > 0
        GZ, Gz = lv.G @ Z, lv.G @ z
        H[dim:, dim:] = np.diag(2.0 / np.maximum(np.sum(lv.G * lv.G, axis=1), 1e-300))
        rows += [np.hstack([GZ, -np.eye(m)]), np.hstack([GZ, np.eye(m)]), np.hstack([np.zeros((m, dim)), np.eye(m)])]
        low += [np.full(m, -np.inf), lv.lo - Gz, np.zeros(m)]
        up += [lv.hi - Gz, np.full(m, np.inf), np.full(m, np.inf)]
    Aq = np.vstack(rows) if rows else np.zeros((0, dim + m))
    lq = np.concatenate(low) if low else np.zeros(0)
    uq = np.concatenate(up) if up else np.zeros(0)
    # scaling x = S x': the task block to a unit largest diagonal, each slack to a unit diagonal —
    # the proximal term then weighs the slacks against their own curvature (they and the task
    # rows differ by orders of magnitude: unscaled, DAQP's proximal loop crept for 1000+ iterations)
    diag = np.diag(H)
    top = float(np.max(diag[:dim], initial=0.0))  # (0: a level of inequality rows only)
    S = np.concatenate([np.full(dim, 1.0 / np.sqrt(top) if top > 0.0 else 1.0), 1.0 / np.sqrt(diag[dim:])])
    Hs, fs, As = S[:, None] * H * S[None, :], S * f, Aq * S[None, :]
    x0 = np.zeros(dim + m)
    if m:  # the slacks at what the level's rows miss by where it stands
        assert lv.G is not None and lv.lo is not None and lv.hi is not None  # m > 0
        g0 = lv.G @ z
        x0[dim:] = np.maximum(np.maximum(g0 - lv.hi, lv.lo - g0), 0.0) / S[dim:]
    stat, strong = kkt_certificate(Hs, fs, As, lq, uq, x0)
    if stat <= KKT_TOL:  # where it stands is already the level's optimum (a degenerate vertex, often)
        xs, stat, strong = polish(Hs, fs, As, lq, uq, x0, stat, strong)
        return (S * xs)[:dim], 0, stat, AZ[strong[:AZ.shape[0]]]
    notes = []
    for attempt in _attempts(backend):
        xs, its = attempt(Hs, fs, As, lq, uq)
        if xs is None:
            notes.append(f"no answer ({its})")
            continue
        stat, strong = kkt_certificate(Hs, fs, As, lq, uq, xs)
        if stat <= KKT_TOL:
            xs, stat, strong = polish(Hs, fs, As, lq, uq, xs, stat, strong)
            return (S * xs)[:dim], int(its), stat, AZ[strong[:AZ.shape[0]]]
        notes.append(f"an answer that is not the level's optimum (KKT stationarity {stat:.2e} > {KKT_TOL:g})")
    raise LevelFailure(f"level {lv.priority} ({', '.join(lv.tasks)}): " + "; then ".join(notes))


def _attempts(backend):
    """The solves a level's QP is given in turn, each answer certified before it counts: on DAQP
    its own proximal loop, then proximal passes of strictly convex solves (DAQP, Clarabel for a
    pass DAQP gives up on), then Clarabel on the level itself; on another backend, proximal passes
    on it. (Not quadprog: it has no iteration cap, and a degenerate pass was seen to keep it for
    minutes.)"""
    if backend is None or backend.name in (DAQP_NATIVE, "daqp"):
        return (lambda H, f, A, lo, hi: _daqp(H, f, A, lo, hi, PROX_EPS),
                lambda H, f, A, lo, hi: _proximal_passes(None, H, f, A, lo, hi),
                lambda H, f, A, lo, hi: _interior_point(H, f, A, lo, hi))
    return (lambda H, f, A, lo, hi: _proximal_passes(backend, H, f, A, lo, hi),)


def _interior_point(H, f, A, lo, hi):
    """The last attempt on a level DAQP could not settle: Clarabel's interior-point method, which
    takes the semi-definite ``H`` as it is and does not mind degenerate vertices (its answer is
    certified like any other — also one Clarabel calls only "AlmostSolved": measured on a Talos
    state where DAQP called level 0 infeasible, certified to 4e-16)."""
    res = run(_CLARABEL, H, f, None, None, A, lo, hi)
    x = res.z if res.found else res.candidate  # (an "AlmostSolved" point is certified like any other)
    return (x, res.iterations or 0) if x is not None else (None, f"clarabel: {res.status}")


def _proximal_passes(backend, H, f, A, lo, hi):
    """A convex QP with a semi-definite ``H`` (scaled to a unit diagonal) by proximal-point passes
    ``min ½xᵀHx + fᵀx + ½ε‖x − x_prev‖²`` until the step stalls (at most :data:`PROX_PASSES`):
    on ``backend``, or (``None``) on DAQP with Clarabel for a pass DAQP gives up on. Returns
    ``(x, iterations)`` or ``(None, status)``."""
    x = np.zeros(H.shape[0])
    eye = PROX_EPS * np.eye(H.shape[0])
    total = 0
    for _ in range(PROX_PASSES):
        z, its = _daqp(H + eye, f - PROX_EPS * x, A, lo, hi, 0.0) if backend is None else (None, "")
        if z is None:
            res = run(backend or _CLARABEL, H + eye, f - PROX_EPS * x, None, None, A, lo, hi)
            if not res.found or res.z is None:
                return None, f"{its}{', then ' if its else ''}{(backend or _CLARABEL).name}: {res.status}"
            z, its = res.z, res.iterations or 0
        total += int(its)
        step = _norm(z - x)
        x = z
        if step <= 1e-12 * (1.0 + _norm(x)):
            break
    return x, total


def _strict_qp(backend, H, f, A, lo, hi):
    """The effort level's strictly convex QP, each answer certified (:func:`kkt_certificate`): where
    it stands if that is already optimal; else on DAQP, then Clarabel (DAQP 0.11 called a feasible
    one with two nearly parallel active rows infeasible at its tightened primal tolerance); on
    another backend, that backend. Raises
    :class:`LevelFailure`."""
    x0 = np.zeros(H.shape[0])
    stat, strong = kkt_certificate(H, f, A, lo, hi, x0)
    if stat <= KKT_TOL:  # where it stands is already the least effort (a degenerate vertex, often)
        return polish(H, f, A, lo, hi, x0, stat, strong)[0], 0
    daqp = backend is None or backend.name in (DAQP_NATIVE, "daqp")
    notes = []
    for solver in ((None, _CLARABEL) if daqp else (backend,)):
        if solver is None:
            x, its = _daqp(H, f, A, lo, hi, 0.0)
        else:
            res = run(solver, H, f, None, None, A, lo, hi)
            x = res.z if res.found else res.candidate  # (certified below, whatever the backend said)
            its = (res.iterations or 0) if x is not None else f"{solver.name}: {res.status}"
        if x is None:
            notes.append(f"no answer ({its})")
            continue
        stat, strong = kkt_certificate(H, f, A, lo, hi, x)
        if stat <= KKT_TOL:
            return polish(H, f, A, lo, hi, x, stat, strong)[0], int(its)
        notes.append(f"an answer that is not its optimum (KKT stationarity {stat:.2e} > {KKT_TOL:g})")
    raise LevelFailure("effort level: " + "; then ".join(notes))


def _daqp(H, f, A, lo, hi, eps_prox: float):
    import daqp

    sense = np.zeros(A.shape[0], dtype=np.intc)
    # unit rows: DAQP 0.11 called a feasible, strictly convex problem infeasible when some rows were
    # ~1e-7 of the others (rows nearly settled by the levels above), and solved it once they were unit
    norms = np.maximum(np.sqrt(np.sum(A * A, axis=1)), 1e-300)
    x, _, flag, info = daqp.solve(H, f, A / norms[:, None], np.minimum(hi / norms, 1e30), np.maximum(lo / norms, -1e30),
                                  sense, eps_prox=eps_prox, eta_prox=PROX_ETA, **SETTINGS["daqp"])
    if flag != 1 or not np.all(np.isfinite(x)):  # 1: optimal (2 "soft optimal" has no meaning here)
        return None, f"DAQP exit flag {flag}"
    return np.asarray(x), int(info.get("iterations", 0)) if isinstance(info, dict) else 0


def kkt_certificate(H, f, A, lo, hi, x) -> tuple[float, np.ndarray]:
    """Relative KKT stationarity of ``x`` for ``min ½xᵀHx + fᵀx, lo ≤ A x ≤ hi``, and which rows
    carry a clearly positive multiplier.

    The rows active at ``x`` (within :data:`CERTIFICATE_ACTIVE_TOL`) get multipliers of the right sign by
    non-negative least squares, ``μ = argmin_{μ ≥ 0} ‖H x + f + B μ‖`` (``B``: ``+a_i`` at an upper
    bound, ``−a_i`` at a lower one); the stationarity is ``‖H x + f + B μ‖ / (‖H x‖ + ‖f‖ + ‖B μ‖ +
    tiny)``, ``inf`` if ``x`` leaves a bound. Zero means ``x`` is a KKT point, hence optimal (convex
    QP). A row is *pinned* when ``μ_i ‖a_i‖`` exceeds :data:`PIN_TOL` of that scale.
    """
    g = H @ x + f
    ax = A @ x
    tol = CERTIFICATE_ACTIVE_TOL * (1.0 + np.abs(ax))
    pinned = np.zeros(A.shape[0], dtype=bool)
    if np.any(ax > hi + tol) or np.any(ax < lo - tol):
        return math.inf, pinned
    at_hi, at_lo = ax >= hi - tol, ax <= lo + tol
    B = np.hstack([A[at_hi].T, -A[at_lo].T])
    push = np.zeros_like(g)
    mu = np.zeros(0)
    if B.shape[1]:
        mu, _ = nnls(B, -g, maxiter=50 * B.shape[1])
        push = B @ mu
    size = _norm(H @ x) + _norm(f) + _norm(push) + 1e-300
    if mu.size:
        strong = mu * np.sqrt(np.sum(B * B, axis=0)) > PIN_TOL * size
        pinned[np.flatnonzero(at_hi)] = strong[:int(at_hi.sum())]
        pinned[np.flatnonzero(at_lo)] |= strong[int(at_hi.sum()):]
    return _norm(g + push) / size, pinned


def polish(H, f, A, lo, hi, x, stat: float, pinned: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """A certified ``x`` moved exactly onto the bounds its certificate counts active — the optimum
    of the QP with that active set as equalities, by the least change ``d``:
    ``[H Bᵀ; B 0] [d; ν] = [−(H x + f); b − B x]`` (least squares: ``H`` may be semi-definite) —
    kept if it meets every row, costs no more and is certified no worse (``(x, stat, pinned)``
    otherwise). Rows within :data:`CERTIFICATE_ACTIVE_TOL` of a bound count as active, so a
    certified point may sit that far inside one and lose ``gradient × gap`` of its cost to the
    point on it (1.3e-7 relative, seen on random boxes); the polish takes that back (as OSQP's
    polishing does, Stellato et al. 2020, §5.2)."""
    ax = A @ x
    tol = CERTIFICATE_ACTIVE_TOL * (1.0 + np.abs(ax))
    at_hi, at_lo = ax >= hi - tol, ax <= lo + tol
    active = at_hi | at_lo
    gap = np.where(at_hi, hi - ax, np.where(at_lo, lo - ax, 0.0))[active]
    if not active.any() or not np.any(gap):
        return x, stat, pinned
    B, n = A[active], x.size
    K = np.block([[H, B.T], [B, np.zeros((B.shape[0], B.shape[0]))]])
    d = np.linalg.lstsq(K, np.concatenate([-(H @ x + f), gap]), rcond=None)[0][:n]
    xp = x + d
    cost = lambda y: 0.5 * float(y @ H @ y) + float(f @ y)  # noqa: E731
    axp = A @ xp
    inside = np.all(axp <= hi + tol) and np.all(axp >= lo - tol)
    if not (np.all(np.isfinite(xp)) and inside and cost(xp) <= cost(x) + 1e-15 * (1.0 + abs(cost(x)))):
        return x, stat, pinned
    stat_p, pinned_p = kkt_certificate(H, f, A, lo, hi, xp)
    return (xp, stat_p, pinned_p) if stat_p <= max(stat, KKT_TOL) else (x, stat, pinned)


def _violation(lv: Level, z) -> float:
    if lv.G is None:
        return 0.0
    assert lv.lo is not None and lv.hi is not None  # set together with G
    g = lv.G @ z
    excess = np.maximum(np.maximum(g - lv.hi, lv.lo - g), 0.0)
    return _norm(excess / np.maximum(np.sqrt(np.sum(lv.G * lv.G, axis=1)), 1e-300))


def _norm(x) -> float:
    return math.sqrt(float(x @ x))


def _frobenius(a: np.ndarray) -> float:
    return math.sqrt(float(np.sum(a * a)))

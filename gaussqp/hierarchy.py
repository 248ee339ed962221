"""Strict priorities: a lexicographic sequence of least-squares levels on the condensed variable.

After condensation (:mod:`gaussqp.qp`) every task is rows ``C z ≈ e`` on ``z`` (``u = u1 + L z``,
``L Lᵀ = N⁻¹``). A stack of levels ``0, 1, …`` is solved lexicographically::

    level −1 (hard):  E z = e  (consistent rows),  lo ≤ G z ≤ hi
    level k:          minimise Σ_{i ∈ k} w_i ‖C_i z − e_i‖²  among the optima of the levels above
    last:             minimise ‖z‖² = (u − u1)ᵀ N (u − u1)  — the paper's principle as the tie-break

Three solvers, which must agree whenever the problem has a unique answer (tests):

* :func:`closed_form` — equalities only: nested pseudo-inverses in successive null spaces,
  ``z_k = z_{k−1} + Z_{k−1} (C_k Z_{k−1})⁺ (e_k − C_k z_{k−1})`` with ``Z_k`` an orthonormal basis of
  the null space left by levels ``≤ k`` (Siciliano & Slotine 1991, here in the metric's
  coordinates, so the final ``z`` is the least-effort lexicographic optimum). The rank of each
  level is decided relative to that level's own scale ``σ_max(C_k)``, not to what is left of it.
* :func:`daqp_hierarchical` — DAQP's hierarchical solve (``break_points``): inequalities handled
  exactly, every level in one active-set run.
* :func:`cascade` — one ordinary QP per level on any backend, each level keeping the previous
  levels' optimal task values ``C_j z = C_j z_j*`` (to :data:`CASCADE_KEEP`); a level's Hessian ``2 CᵀC`` is
  only semi-definite, so :data:`CASCADE_EPS` ``· (1 + ‖C‖²) ‖z − z_prev‖²`` is added to make it
  definite and the level is re-solved centred on its last answer (proximal-point passes: the
  ε-bias shrinks by ``ε/(σ² + ε)`` per pass); the last level, ``‖z‖²``, is definite as it is.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from .errors import DefinitionError
from .linalg import RCOND
from .solvers import ACCURACY, SETTINGS, Backend, BackendResult, run

#: DAQP regularises each soft level by ``rho_soft``: its default 1e-6 gave a 30 % error on a level
#: of condition 3e3; 1e-9 is exact there to ~3e-9 but, on a Talos stack, let a hard bound slip by
#: 0.04 %; 1e-12 solved that one and lost a level elsewhere. So :func:`solve` tries these in turn
#: and takes the first answer that meets the hard rows.
DAQP_RHO_SOFT = (1e-9, 1e-12, 1e-6)
#: Proximal weight that makes each cascade level's QP strictly convex (relative to ``1 + ‖C‖²``),
#: and how many proximal-point passes (centred on the last answer) each level gets at most.
CASCADE_EPS, CASCADE_PASSES = 1e-8, 4
#: Relative width within which the cascade keeps a level's optimal task value below it: the
#: backend's stated accuracy (:data:`gaussqp.solvers.ACCURACY`), at least this.
CASCADE_KEEP = 1e-7


@dataclass
class Level:
    """One priority level: rows ``C z ≈ e`` (weights already applied as ``√w``), and the tasks in it."""

    priority: int
    C: np.ndarray
    e: np.ndarray
    tasks: list[str]
    #: the size ``C`` would have without cancellation (ranks are decided relative to it; None: ‖C‖)
    scale: float | None = None
    #: inequality rows ``lo ≤ G z ≤ hi`` whose violation this level minimises (None: none)
    G: np.ndarray | None = None
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None


def closed_form(levels: list[Level], E: np.ndarray | None, e: np.ndarray | None, n: int,
                rcond: float = RCOND) -> tuple[np.ndarray, list[int]]:
    """The lexicographic least-squares, least-norm ``z`` for equality levels (no inequality).

    Returns ``z`` and the rank each level (hard rows first, if any) added.
    """
    if any(lv.G is not None for lv in levels):
        raise DefinitionError("the lexicographic closed form has no inequality below the top level; "
                              "the controller solves such a stack with DAQP's hierarchy")
    z = np.zeros(n)
    Z = np.eye(n)
    ranks = []
    blocks: list[tuple[np.ndarray, np.ndarray, float | None]] = [(lv.C, lv.e, lv.scale) for lv in levels]
    if E is not None and E.shape[0]:
        assert e is not None  # E and e come together
        blocks.insert(0, (E, e, None))
    for C, r, own in blocks:
        if Z.shape[1] == 0 or C.shape[0] == 0:
            ranks.append(0)
            continue
        scale = max(float(np.linalg.norm(C, 2)), 0.0 if own is None else own)
        CZ = C @ Z
        U, sv, Vt = np.linalg.svd(CZ, full_matrices=True)
        k = int(np.sum(sv > rcond * scale)) if scale > 0 else 0
        if k:
            z = z + Z @ (Vt[:k].T @ ((U[:, :k].T @ (r - C @ z)) / sv[:k]))
        Z = Z @ Vt[k:].T
        ranks.append(k)
    return z, ranks


def daqp_hierarchical(P: np.ndarray, E, e, G, lo, hi, levels: list[Level], rcond: float = RCOND,
                      rho_soft: float | None = None) -> BackendResult:
    """DAQP's hierarchical QP, with each level's residual as explicit variables.

    DAQP normalises every row before measuring its slack, so a level handed to it as rows
    ``C z ≈ e`` would be solved in row-normalised units (a different least-squares problem, and
    the within-level weights would vanish). Instead each level ``k`` gets residual variables
    ``s_k = C_k z − e_k`` (equalities at the top, with the hard rows and the inequalities), and
    level ``k`` is the unit rows ``s_k = 0`` — whose normalised slack *is* ``‖C_k z − e_k‖``. The
    objective ``½ zᵀPz (+ ½ ‖s‖²)`` is the final tie-break (``s`` is fixed by then).
    """
    import daqp

    from .qp import consistent_equalities

    n = P.shape[0]
    levels = [lv for lv in levels if lv.C.shape[0] or lv.G is not None]
    reduced = [consistent_equalities(lv.C, lv.e, rcond) if lv.C.shape[0] else (lv.C, lv.e) for lv in levels]
    sizes = [C.shape[0] for C, _ in reduced]
    ns = int(sum(sizes))
    width = n + ns

    def padded(A):
        return np.hstack([A, np.zeros((A.shape[0], ns))])

    blocks_A, up, low, sense = [], [], [], []
    if G is not None:
        blocks_A.append(padded(G))
        up.append(np.minimum(hi, 1e30))
        low.append(np.maximum(lo, -1e30))
        sense.append(np.zeros(G.shape[0], dtype=ctypes.c_int))
    if E is not None and E.shape[0]:
        blocks_A.append(padded(E))
        up.append(e)
        low.append(e)
        sense.append(np.full(E.shape[0], 5, dtype=ctypes.c_int))
    offset = n
    for (C, r), k in zip(reduced, sizes):  # s_k = C_k z − e_k
        row = np.zeros((k, width))
        row[:, :n] = C
        row[:, offset:offset + k] = -np.eye(k)
        blocks_A.append(row)
        up.append(r)
        low.append(r)
        sense.append(np.full(k, 5, dtype=ctypes.c_int))
        offset += k
    breaks = [sum(a.shape[0] for a in blocks_A)]
    offset = n
    for lv, k in zip(levels, sizes):  # level k: s_k = 0, and its inequalities (their slack minimised)
        row = np.zeros((k, width))
        row[:, offset:offset + k] = np.eye(k)
        blocks_A.append(row)
        up.append(np.zeros(k))
        low.append(np.zeros(k))
        sense.append(np.full(k, 5, dtype=ctypes.c_int))
        offset += k
        extra = 0
        if lv.G is not None:
            assert lv.lo is not None and lv.hi is not None  # set together with G
            blocks_A.append(np.hstack([lv.G, np.zeros((lv.G.shape[0], ns))]))
            up.append(np.minimum(lv.hi, 1e30))
            low.append(np.maximum(lv.lo, -1e30))
            sense.append(np.zeros(lv.G.shape[0], dtype=ctypes.c_int))
            extra = lv.G.shape[0]
        breaks.append(breaks[-1] + k + extra)
    H = np.zeros((width, width))
    H[:n, :n] = P
    H[n:, n:] = np.eye(ns)
    x, _, flag, info = daqp.solve(H, np.zeros(width), np.vstack(blocks_A), np.concatenate(up), np.concatenate(low),
                                  np.concatenate(sense), break_points=np.array(breaks, dtype=ctypes.c_int),
                                  rho_soft=DAQP_RHO_SOFT[0] if rho_soft is None else rho_soft,
                                  **SETTINGS["daqp"])
    found = flag > 0 and bool(np.all(np.isfinite(x)))  # DAQP: positive exit flags are solutions
    status = {1: "optimal", 2: "optimal (a lower level not met exactly)", -1: "infeasible",
              -4: "iteration limit"}.get(flag, f"exit flag {flag}")
    return BackendResult(np.asarray(x)[:n] if found else None, found, status,
                         int(info.get("iterations", 0)) if isinstance(info, dict) else None)


def cascade(backend: Backend, P: np.ndarray, E, e, G, lo, hi, levels: list[Level],
            rcond: float = RCOND) -> BackendResult:
    """One QP per level on ``backend``; each level's optimal ``C_k z`` is kept below it.

    The kept values are two-sided rows ``|C_k z − t_k| ≤ κ (1 + |t_k|)`` next to the inequalities,
    ``κ = max(CASCADE_KEEP, ACCURACY[backend])`` (an exact equality on a value reached at a
    bound is, to a backend's tolerance, often infeasible — even quadprog's, at a degenerate vertex).
    """
    n = P.shape[0]
    if any(lv.G is not None for lv in levels):
        return BackendResult(None, False, "the cascade has no inequality below the top level (DAQP's hierarchy has)",
                             None)
    keep = max(CASCADE_KEEP, ACCURACY.get(backend.name, 1e-6))
    n_bounds = 0 if G is None else G.shape[0]
    kept_G = [] if G is None else [G]
    kept_lo = [] if G is None else [lo]
    kept_hi = [] if G is None else [hi]
    z = np.zeros(n)
    iterations = 0

    for lv in levels:
        if lv.C.shape[0] == 0:
            continue
        eps = CASCADE_EPS * (1.0 + np.linalg.norm(lv.C, 2) ** 2)
        H = 2.0 * (lv.C.T @ lv.C + eps * np.eye(n))
        for _ in range(CASCADE_PASSES):  # proximal-point passes: each shrinks the ε-bias by ε/(σ² + ε)
            res = _widening(backend, H, -2.0 * (lv.C.T @ lv.e + eps * z), E, e, kept_G, kept_lo, kept_hi, n_bounds)
            if not res.found:
                return BackendResult(None, False, f"level {lv.priority} ({', '.join(lv.tasks)}): {res.status}",
                                     res.iterations)
            assert res.z is not None  # found
            step = float(np.linalg.norm(lv.C @ (res.z - z)))
            z = res.z
            iterations += res.iterations or 0
            if step <= 1e-12 * (1.0 + float(np.linalg.norm(lv.e))):
                break
        t = lv.C @ z
        slack = keep * (1.0 + np.abs(t))
        kept_G.append(lv.C)
        kept_lo.append(t - slack)
        kept_hi.append(t + slack)
    res = _widening(backend, P, np.zeros(n), E, e, kept_G, kept_lo, kept_hi, n_bounds)
    if not res.found:
        return BackendResult(None, False, f"effort level: {res.status}", res.iterations)
    return BackendResult(res.z, True, "optimal", iterations + (res.iterations or 0))


def _widening(backend, H, c, E, e, Gs, los, his, n_bounds: int) -> BackendResult:
    """Solve with the kept rows; should the backend find them infeasible (a value kept at a
    degenerate vertex, to its precision), widen the kept slabs ×10, at most twice."""
    G = np.vstack(Gs) if Gs else None
    lo = np.concatenate(los) if Gs else None
    hi = np.concatenate(his) if Gs else None
    res = run(backend, H, c, E, e, G, lo, hi)
    for _ in range(2):
        if res.found or G is None or lo is None or hi is None:
            break
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        widened = np.arange(lo.size) >= n_bounds  # only the kept rows, never the inequalities
        half = np.where(widened & np.isfinite(half), 10.0 * half, half)
        lo, hi = np.where(widened, mid - half, lo), np.where(widened, mid + half, hi)
        res = run(backend, H, c, E, e, G, lo, hi)
    return res


def _meets_hard_rows(z, E, e, G, lo, hi, tol: float = 1e-7) -> bool:
    """The top level holds at ``z``: ``E z = e`` and ``lo ≤ G z ≤ hi`` within ``tol (1 + |·|)``."""
    if E is not None and E.shape[0] and np.any(np.abs(E @ z - e) > tol * (1 + np.abs(e))):
        return False
    if G is None:
        return True
    g = G @ z
    with np.errstate(invalid="ignore"):
        return not bool(np.any(np.maximum(g - hi, lo - g) > tol * (1 + np.abs(g))))


def solve(backend: Backend, P, E, e, G, lo, hi, levels: list[Level], rcond: float = RCOND) -> BackendResult:
    """A prioritised problem on ``backend``: DAQP's hierarchical solve for DAQP, the cascade otherwise.
    Exceptions become failed results (as :func:`gaussqp.solvers.run`)."""
    try:
        with np.errstate(all="ignore"):
            if backend.name in ("daqp-native", "daqp"):
                tried = []
                for rho in DAQP_RHO_SOFT:
                    res = daqp_hierarchical(P, E, e, G, lo, hi, levels, rcond, rho)
                    if res.found and _meets_hard_rows(res.z, E, e, G, lo, hi):
                        return res
                    tried.append(f"rho_soft {rho:g}: {res.status if not res.found else 'hard rows not met'}")
                return BackendResult(None, False, "DAQP hierarchical: " + "; ".join(tried), None)
            return cascade(backend, P, E, e, G, lo, hi, levels, rcond)
    except Exception as exc:  # noqa: BLE001 - a backend's own exception types
        return BackendResult(None, False, f"{type(exc).__name__}: {exc}", None)



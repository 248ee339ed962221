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
  levels' optimal task values ``C_j z = C_j z_j*`` as equalities; a level's Hessian ``2 CᵀC`` is
  only semi-definite, so :data:`CASCADE_EPS` ``· (1 + ‖C‖²) ‖z − z_prev‖²`` is added to make it
  definite (the level's optimum moves by ``O(ε)``; the last level, ``‖z‖²``, is definite as it is).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from .linalg import RCOND
from .solvers import SETTINGS, Backend, BackendResult, run

#: Proximal weight that makes each cascade level's QP strictly convex (relative to ``1 + ‖C‖²``).
CASCADE_EPS = 1e-10


@dataclass
class Level:
    """One priority level: rows ``C z ≈ e`` (weights already applied as ``√w``), and the tasks in it."""

    priority: int
    C: np.ndarray
    e: np.ndarray
    tasks: list[str]


def closed_form(levels: list[Level], E: np.ndarray | None, e: np.ndarray | None, n: int,
                rcond: float = RCOND) -> tuple[np.ndarray, list[int]]:
    """The lexicographic least-squares, least-norm ``z`` for equality levels (no inequality).

    Returns ``z`` and the rank each level (hard rows first, if any) added.
    """
    z = np.zeros(n)
    Z = np.eye(n)
    ranks = []
    blocks = ([(E, e)] if E is not None and E.shape[0] else []) + [(lv.C, lv.e) for lv in levels]
    for C, r in blocks:
        if Z.shape[1] == 0 or C.shape[0] == 0:
            ranks.append(0)
            continue
        scale = np.linalg.norm(C, 2)
        CZ = C @ Z
        U, sv, Vt = np.linalg.svd(CZ, full_matrices=True)
        k = int(np.sum(sv > rcond * scale)) if scale > 0 else 0
        if k:
            z = z + Z @ (Vt[:k].T @ ((U[:, :k].T @ (r - C @ z)) / sv[:k]))
        Z = Z @ Vt[k:].T
        ranks.append(k)
    return z, ranks


def daqp_hierarchical(P: np.ndarray, E, e, G, lo, hi, levels: list[Level]) -> BackendResult:
    """DAQP's hierarchical QP: level 0 the hard rows (equalities and inequalities), then each
    task level as equality rows, the objective ``½ zᵀPz`` the final tie-break."""
    import daqp

    n = P.shape[0]
    blocks_A, up, low, sense, breaks = [], [], [], [], []
    if G is not None:
        blocks_A.append(G)
        up.append(np.minimum(hi, 1e30))
        low.append(np.maximum(lo, -1e30))
        sense.append(np.zeros(G.shape[0], dtype=ctypes.c_int))
    if E is not None and E.shape[0]:
        blocks_A.append(E)
        up.append(e)
        low.append(e)
        sense.append(np.full(E.shape[0], 5, dtype=ctypes.c_int))
    count = sum(a.shape[0] for a in blocks_A)
    if count:
        breaks.append(count)
    for lv in levels:
        if lv.C.shape[0] == 0:
            continue
        blocks_A.append(lv.C)
        up.append(lv.e)
        low.append(lv.e)
        sense.append(np.full(lv.C.shape[0], 5, dtype=ctypes.c_int))
        count += lv.C.shape[0]
        breaks.append(count)
    A = np.vstack(blocks_A) if blocks_A else np.zeros((0, n))
    x, _, flag, info = daqp.solve(P, np.zeros(n), A, np.concatenate(up) if up else np.zeros(0),
                                  np.concatenate(low) if low else np.zeros(0),
                                  np.concatenate(sense) if sense else np.zeros(0, dtype=ctypes.c_int),
                                  break_points=np.array(breaks, dtype=ctypes.c_int), **SETTINGS["daqp"])
    found = flag in (1, 2) and bool(np.all(np.isfinite(x)))
    status = {1: "optimal", 2: "optimal (a lower level not met exactly)", -1: "infeasible",
              -4: "iteration limit"}.get(flag, f"exit flag {flag}")
    return BackendResult(np.asarray(x) if found else None, found, status,
                         int(info.get("iterations", 0)) if isinstance(info, dict) else None)


def cascade(backend: Backend, P: np.ndarray, E, e, G, lo, hi, levels: list[Level],
            rcond: float = RCOND) -> BackendResult:
    """One QP per level on ``backend``; each level's optimal ``C_k z`` becomes an equality below."""
    from .qp import consistent_equalities

    n = P.shape[0]
    fixed_C = [E] if E is not None and E.shape[0] else []
    fixed_t = [e] if E is not None and E.shape[0] else []
    z = np.zeros(n)
    iterations = 0
    for lv in levels:
        if lv.C.shape[0] == 0:
            continue
        eps = CASCADE_EPS * (1.0 + np.linalg.norm(lv.C, 2) ** 2)
        H = 2.0 * (lv.C.T @ lv.C + eps * np.eye(n))
        c = -2.0 * (lv.C.T @ lv.e + eps * z)
        Eq, eq = _stacked(fixed_C, fixed_t, rcond, consistent_equalities)
        res = run(backend, H, c, Eq, eq, G, lo, hi)
        if not res.found:
            return BackendResult(None, False, f"level {lv.priority} ({', '.join(lv.tasks)}): {res.status}",
                                 res.iterations)
        z = res.z
        iterations += res.iterations or 0
        fixed_C.append(lv.C)
        fixed_t.append(lv.C @ z)
    Eq, eq = _stacked(fixed_C, fixed_t, rcond, consistent_equalities)
    res = run(backend, P, np.zeros(n), Eq, eq, G, lo, hi)
    if not res.found:
        return BackendResult(None, False, f"effort level: {res.status}", res.iterations)
    return BackendResult(res.z, True, "optimal", iterations + (res.iterations or 0))


def _stacked(Cs, ts, rcond, reduce):
    if not Cs:
        return None, None
    return reduce(np.vstack(Cs), np.concatenate(ts), rcond)


def solve(backend: Backend, P, E, e, G, lo, hi, levels: list[Level], rcond: float = RCOND) -> BackendResult:
    """A prioritised problem on ``backend``: DAQP's hierarchical solve for DAQP, the cascade otherwise.
    Exceptions become failed results (as :func:`gaussqp.solvers.run`)."""
    try:
        with np.errstate(all="ignore"):
            if backend.name in ("daqp-native", "daqp"):
                return daqp_hierarchical(P, E, e, G, lo, hi, levels)
            return cascade(backend, P, E, e, G, lo, hi, levels, rcond)
    except Exception as exc:  # noqa: BLE001 - a backend's own exception types
        return BackendResult(None, False, f"{type(exc).__name__}: {exc}", None)



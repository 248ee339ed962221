"""The problem every controller solves, as a QP, and what to say when it has no answer.

At each tick, with ``x = (q̈, u)`` (docs/design.md, "The QP is condensed")::

    minimise    (u − u1)ᵀ N (u − u1) + Σ_soft w_i ‖A_i q̈ − b_i‖²
    subject to  M q̈ = D u + F,   A_hard q̈ = b_hard,   lo ≤ G_q q̈ + G_u u ≤ hi

Condensation. With the metric's factor (``L Lᵀ = N⁻¹``) put ``u = u1 + L z``; the dynamics give
``q̈ = q̈0 + Y z`` with ``q̈0 = M⁻¹(F + D u1)`` and ``Y = M⁻¹ D L`` (Cholesky solves). The solver
then sees only ``z``::

    minimise ‖z‖² + Σ w_i ‖C_i z − e_i‖²,   C_i = A_i Y,  e_i = b_i − A_i q̈0
    subject to  B z = r  (B = A_hard Y, r = b_hard − A_hard q̈0),   lo − G x0 ≤ (G_q Y + G_u L) z ≤ hi − G x0

Closed chains and rigid contacts (``J_c q̈ = −J̇_c q̇`` with forces ``J_cᵀλ`` in the dynamics)
are eliminated before that — the constrained dynamics projected (:func:`build`) — so
``q̈0`` and ``Y`` already obey them and the forces are an affine function of ``z``.

Its Hessian ``2(I + Σ w CᵀC)`` is positive definite for every SPD ``N`` — no regularisation is
needed or added. Without inequalities the optimum is closed form (:func:`equality_optimum`);
with hard tasks only it is exactly Theorem 3 (``z = B⁺ r``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import kernels
from .constraints import ClosureEquation, Rows
from .errors import DefinitionError, ModelError, NonFiniteError, SolverError
from .linalg import RCOND, SPDSolver, all_finite, clearly_definite, pinv_solve
from .tasks import TaskEquation

#: Slack (in the row's units, scaled by 1 + |value|) within which a row counts as satisfied.
FEASIBILITY_TOL = 1e-7
#: On top of it, the rounding of a row's value: ``ROUNDING_TOL`` times the size of its terms
#: (``|G| |z| + |offset|``: a cone row sums forces of hundreds of newtons to a value near zero;
#: a prioritised stack's level answers leave a cone by ~1e-6 N at 1e3 N of terms), but never more
#: than ``ROUNDING_CAP`` in the row's own units — at extreme states the terms reach 1e10 and a
#: slack relative to them would accept a normal force of −100 N; such an answer is refused
#: instead (the fallback, then ``on_infeasible``).
ROUNDING_TOL, ROUNDING_CAP = 1e-7, 1e-3
#: Relative singular-value cut-off below which a closure row is dropped as redundant.
CLOSURE_RCOND = 1e-9
#: ``J_c M⁻¹ J_cᵀ`` counts as clearly definite (no reduction of the closure rows) when every
#: squared pivot of its Cholesky factor is at least this share of its largest diagonal entry.
CLOSURE_PIVOT = 1e-6
#: Weight given to hard tasks by ``on_infeasible="relax"`` (relative to the ‖z‖² effort term).
RELAX_WEIGHT = 1e6


@dataclass
class CondensedQP:
    """The QP in ``z``, with the maps back to ``u = u1 + L z`` and ``q̈ = q̈0 + Y z``."""

    P: np.ndarray
    c: np.ndarray
    E: np.ndarray | None
    e: np.ndarray | None
    G: np.ndarray | None
    lo: np.ndarray | None
    hi: np.ndarray | None
    L: np.ndarray | None
    u1: np.ndarray
    qdd0: np.ndarray
    Y: np.ndarray
    rows: list[Rows] = field(repr=False)
    #: Closures: reduced forces ``λ' = lam0 + Lam z``; physical ``f = basis λ'`` (None without closures).
    lam0: np.ndarray | None = None
    Lam: np.ndarray | None = None
    basis: np.ndarray | None = None
    #: Row values are ``G z + G_offset`` in the rows' own units, bounded by ``row_lo``/``row_hi``.
    G_offset: np.ndarray | None = None
    row_lo: np.ndarray | None = None
    row_hi: np.ndarray | None = None
    #: Strict priority levels (:class:`gaussqp.hierarchy.Level`), or None for the weighted problem.
    levels: list | None = None
    #: the slack an answer's rows may have (:func:`rejection`; the controller's
    #: :attr:`gaussqp.SolverOptions.feasibility_tol`)
    feasibility_tol: float = FEASIBILITY_TOL

    def answer(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(u, q̈)`` for a solution ``z``."""
        return self.u1 + (z if self.L is None else self.L @ z), self.qdd0 + self.Y @ z

    def forces(self, z: np.ndarray) -> np.ndarray:
        """Closure / contact forces ``f`` (stacked, in the closures' world-aligned rows) at ``z``."""
        if self.basis is None:
            return np.zeros(0)
        return self.basis @ (self.lam0 + self.Lam @ z)


def independent_closure_rows(Jc: np.ndarray, gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closure rows reduced to an orthonormal basis of their span, ``(basis, basisᵀ J_c, basisᵀ γ)``
    (an SVD cut at :data:`CLOSURE_RCOND`: a planar loop's zero row goes) — for the rare stack
    whose ``J_c M⁻¹ J_cᵀ`` is not clearly definite; physical forces are then ``f = basis λ'``."""
    U, sv, _ = np.linalg.svd(Jc, full_matrices=False)
    basis = U[:, : int(np.sum(sv > CLOSURE_RCOND * sv[0]))] if sv.size and sv[0] > 0 else U[:, :0]
    return basis, basis.T @ Jc, basis.T @ gamma


def build(M_solver: SPDSolver, F: np.ndarray, hard: list[TaskEquation], soft: list[tuple[float, TaskEquation]],
          L: np.ndarray | None, u1: np.ndarray | None, D: np.ndarray | None, rows: list[Rows],
          closures: list[ClosureEquation] | None = None, rcond: float = RCOND,
          levels: list[tuple[int, list[tuple[str, float, TaskEquation]]]] | None = None,
          level_rows: list[tuple[int, Rows]] | None = None) -> CondensedQP:
    """Assemble the condensed QP for one tick (see the module docstring).

    ``M_solver`` factors ``M``; ``F = −(C + G)``; ``L``, ``u1``, ``D`` as in
    :func:`gaussqp.closed_form.solve` (``None`` = identity / zero / identity); ``closures``
    (loop closures, contacts) are eliminated — the constrained dynamics projected,
    ``λ = S⁻¹(γ − J_c q̈)`` with ``S = J_c M⁻¹ J_cᵀ``, so that ``q̈ = q̈0 + Y z`` meets them for
    every ``z`` and the forces are affine in ``z`` (rows first reduced to an orthonormal basis of
    their span, :func:`independent_closure_rows`, when ``S`` is not clearly definite). A task
    equation acts on ``q̈`` or, with ``on_forces``, on the stacked closure forces ``f`` (a desired
    normal force, a wrench regularisation): either way it becomes rows ``C z ≈ e``. The arithmetic
    — dynamics, projection, every task's rows — is one compiled pass,
    :func:`gaussqp.kernels.condense`. ``hard`` rows reach the backends as
    :func:`consistent_equalities` (full row rank, the least-squares-consistent right-hand side);
    ``soft`` ``(w, eq)`` pairs add ``w ‖C z − e‖²`` to the objective; ``levels`` (``(priority,
    [(task name, weight, eq), …])``, in order) make the problem a strict hierarchy
    (:mod:`gaussqp.hierarchy`) whose last level is the effort ``‖z‖²``; ``level_rows``
    (``(priority, rows)``) are inequalities placed at those levels.
    """
    n = F.size
    m = n if D is None else D.shape[1]
    u1 = np.zeros(m) if u1 is None else u1
    DL = (np.eye(n) if D is None else D) if L is None else (L if D is None else D @ L)
    rhs0 = F + (u1 if D is None else D @ u1)
    members = hard + [eq for _, eq in soft] + [eq for _, group in (levels or []) for _, _, eq in group]
    if closures:
        Jc = closures[0].J if len(closures) == 1 else np.vstack([c.J for c in closures])
        gamma = closures[0].gamma if len(closures) == 1 else np.concatenate([c.gamma for c in closures])
    else:
        Jc, gamma = np.zeros((0, n)), np.zeros(0)
    nc = Jc.shape[0]
    if any(eq.on_forces for eq in members) and not nc:
        raise DefinitionError("a contact-force task needs a contact (or closure) on the controller")
    Aq = np.zeros((0, n)) if not members else np.vstack([np.zeros((eq.b.size, n)) if eq.on_forces else eq.A
                                                         for eq in members])
    Af = np.zeros((Aq.shape[0], nc)) if not any(eq.on_forces for eq in members) else np.vstack(
        [eq.A if eq.on_forces else np.zeros((eq.b.size, nc)) for eq in members])
    b = np.concatenate([eq.b for eq in members]) if members else np.zeros(0)
    r = M_solver.lower()
    basis, reduced = np.eye(nc), False
    Y, qdd0, lam0, Lam, C_all, e_all, size, status = kernels.condense(r, rhs0, DL, Jc, gamma, Aq, Af, b,
                                                                      CLOSURE_PIVOT)
    if status == kernels.NOT_PD:  # dependent closure rows (a planar loop): reduce them, once more
        basis, Jr, gr = independent_closure_rows(Jc, gamma)
        reduced = True
        Y, qdd0, lam0, Lam, C_all, e_all, size, status = kernels.condense(r, rhs0, DL, Jr, gr, Aq, Af @ basis, b, 0.0)
        if status == kernels.NOT_PD:
            raise ModelError(f"the Delassus matrix J M⁻¹ Jᵀ of {[c.name for c in closures or []]} is not positive "
                             "definite (an inertia matrix M that is not, or closure rows that vanish)")
    if status != kernels.OK:
        bad = [c.name for c in closures or [] if not (all_finite(c.J) and all_finite(c.gamma))]
        raise NonFiniteError("the condensed problem has non-finite entries: " + (
            f"the Jacobian or drift of {bad} (an extreme velocity?)" if bad else
            "a task's rows or the dynamics (F, u1) at this state"))
    parts, row = [], 0
    for eq in members:  # (C, e, the size C would have without cancellation: its rank decisions' scale)
        k = eq.b.size
        own = size[row:row + k]
        parts.append((C_all[row:row + k], e_all[row:row + k], math.sqrt(float(own @ own))))
        row += k
    hard_parts, soft_parts = parts[:len(hard)], parts[len(hard):len(hard) + len(soft)]
    level_parts = iter(parts[len(hard) + len(soft):])
    H = np.eye(Y.shape[1])
    c = np.zeros(Y.shape[1])
    for (w, _), (C, e_k, _) in zip(soft, soft_parts):
        H += w * (C.T @ C)
        c -= w * (C.T @ e_k)
    E: np.ndarray | None = None
    e: np.ndarray | None = None
    if hard:
        E_scale = float(np.sqrt(sum(p[2] ** 2 for p in hard_parts)))
        E, e = consistent_equalities(np.vstack([p[0] for p in hard_parts]), np.concatenate([p[1] for p in hard_parts]),
                                     rcond, E_scale)
    lam0_b, Lam_b = (lam0, Lam) if nc else (None, None)
    basis_b = basis if nc else None
    forces = None if not nc else ((basis @ Lam, basis @ lam0) if reduced else (Lam, lam0))  # f = f0 + F z
    hierarchy = None
    if levels is not None:
        from .hierarchy import Level, row_labels

        hierarchy = []
        n_z = Y.shape[1]
        for priority, group in levels:
            weighted = [(np.sqrt(w), next(level_parts)) for _, w, _ in group]
            level = Level(priority,
                          np.vstack([s * C for s, (C, _, _) in weighted]) if weighted else np.zeros((0, n_z)),
                          np.concatenate([s * r_k for s, (_, r_k, _) in weighted]) if weighted else np.zeros(0),
                          [name for name, _, _ in group],
                          float(np.sqrt(sum((s * k) ** 2 for s, (_, _, k) in weighted))) if weighted else None)
            mine = [r_ for k, r_ in (level_rows or []) if k == priority]
            if mine:
                level.G, level.lo, level.hi, _ = rows_in_z(mine, Y, qdd0, L, m, u1, forces)
                level.tasks = level.tasks + [r_.labels[0] for r_ in mine]
                level.labels = row_labels(mine)
            hierarchy.append(level)
    if rows:
        G, lo, hi, offset = rows_in_z(rows, Y, qdd0, L, m, u1, forces)
        return CondensedQP(2.0 * H, 2.0 * c, E, e, G, lo, hi, L, u1, qdd0, Y, rows, lam0_b, Lam_b, basis_b,
                           offset, np.concatenate([r_.lo for r_ in rows]), np.concatenate([r_.hi for r_ in rows]),
                           hierarchy)
    return CondensedQP(2.0 * H, 2.0 * c, E, e, None, None, None, L, u1, qdd0, Y, rows, lam0_b, Lam_b, basis_b,
                       levels=hierarchy)


def rows_in_z(rows: list[Rows], Y, qdd0, L, m: int, u1, forces: tuple[np.ndarray, np.ndarray] | None):
    """Rows ``lo ≤ G_q q̈ + G_u u + G_f f ≤ hi`` on ``z``: ``(G, lo − o, hi − o, o)`` with the offset
    ``o`` their value at ``z = 0``; ``forces = (F, f0)`` maps ``z`` to the stacked forces,
    ``f = f0 + F z`` (``None`` without contacts)."""
    blocks, offsets = [], []
    for r in rows:
        Gz = np.zeros((r.lo.size, Y.shape[1]))
        offset = np.zeros(r.lo.size)
        if r.G_q is not None:
            Gz += Y if isinstance(r.G_q, str) else r.G_q @ Y
            offset += qdd0 if isinstance(r.G_q, str) else r.G_q @ qdd0
        if r.G_u is not None:
            Lm = np.eye(m) if L is None else L
            Gz += Lm if isinstance(r.G_u, str) else r.G_u @ Lm
            offset += u1 if isinstance(r.G_u, str) else r.G_u @ u1
        if r.G_f is not None:
            if forces is None:
                raise DefinitionError(f"rows {r.labels[0]!r} act on contact forces, but there is no contact")
            Gz += r.G_f @ forces[0]
            offset += r.G_f @ forces[1]
        blocks.append(Gz)
        offsets.append(offset)
    offset = offsets[0] if len(offsets) == 1 else np.concatenate(offsets)
    return (blocks[0] if len(blocks) == 1 else np.vstack(blocks), np.concatenate([r.lo for r in rows]) - offset,
            np.concatenate([r.hi for r in rows]) - offset, offset)


def consistent_equalities(E: np.ndarray, e: np.ndarray, rcond: float = RCOND,
                          scale: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The hard rows ``E z = e`` as a full-row-rank, always consistent system with the same
    least-squares solutions: ``(Σ_r V_rᵀ) z = U_rᵀ e`` from the SVD ``E = U Σ Vᵀ`` truncated at
    ``rcond · max(σ_max, scale)`` (rank ``r``; ``scale`` as in :func:`~gaussqp.linalg.pinv_solve`).

    This is the one semantics of hard tasks that cannot all be met (more rows than reachable
    directions, a singular Jacobian, two tasks asking for different accelerations of one
    frame): the answer meets the least-squares task acceleration ``argmin ‖E z − e‖`` exactly —
    the projection of ``e`` onto the range of ``E``, as Theorem 3's pseudo-inverse does — and
    every backend sees the same consistent, independent rows (no backend has to cope with
    dependent or contradictory equalities).
    """
    if E.shape[0] == 0:
        return E, e
    cut = rcond * (0.0 if scale is None else scale)
    if E.shape[0] <= E.shape[1] and clearly_definite(E @ E.T, floor=cut**2) is not None:
        return E, e  # independent rows: already consistent
    U, sv, Vt = np.linalg.svd(E, full_matrices=False)
    rank = int(np.sum(sv > max(rcond * sv[0], cut))) if sv[0] > 0 else 0
    if rank == E.shape[0] and E.shape[0] <= E.shape[1]:
        return E, e
    return sv[:rank, None] * Vt[:rank], U[:, :rank].T @ e


def rejection(qp: CondensedQP, z: np.ndarray | None) -> str | None:
    """Why a backend's answer ``z`` is not an answer, or ``None`` when it is one.

    Checked on every answer before it is returned: finite ``z`` and finite ``(u, q̈, f)``, the
    hard rows met (``‖E z − e‖ ≤ tol · (1 + ‖e‖)``, ``tol`` the problem's ``feasibility_tol``), every inequality row within
    :func:`row_tolerance` of its bounds in the row's own units (the row and the amount are named).
    """
    if z is None or not all_finite(z):
        return "non-finite answer"
    if qp.E is not None:
        assert qp.e is not None  # E and e come together
        gap = qp.E @ z - qp.e
        if gap @ gap > qp.feasibility_tol**2 * (1.0 + math.sqrt(float(qp.e @ qp.e))) ** 2:
            return f"its answer misses the hard task rows by {math.sqrt(float(gap @ gap)):.3g}"
    if qp.G is not None:  # (every row of qp.rows is a row of G)
        # the rows' values G z + offset, in their own units, each within FEASIBILITY_TOL of its
        # bounds relative to the size of its terms (a cone row sums forces of hundreds of newtons
        # to a value near zero: a solver's rounding is relative to the terms, not to the sum)
        assert qp.G_offset is not None and qp.row_lo is not None and qp.row_hi is not None  # set with G
        gz = qp.G @ z
        val = gz + qp.G_offset
        with np.errstate(invalid="ignore"):  # inf − inf on a free side is no violation
            out = np.maximum(val - qp.row_hi, qp.row_lo - val) > row_tolerance(qp, z, val)
        if not out.any():
            return None
        bad = np.flatnonzero(out)
        i = bad[np.argmax(np.maximum(val - qp.row_hi, qp.row_lo - val)[bad])]
        label = [lab for r in qp.rows for lab in r.labels][i]
        limit = qp.row_hi[i] if val[i] > qp.row_hi[i] else qp.row_lo[i]
        return f"its answer violates {label}: {val[i]:.6g} against the limit {limit:.6g} ({bad.size} row(s) violated)"
    u, qdd = qp.answer(z)
    if not (all_finite(u) and all_finite(qdd) and all_finite(qp.forces(z))):
        return "its answer maps to non-finite torques, accelerations or forces"
    return None


def equality_optimum(qp: CondensedQP, rcond: float = RCOND) -> tuple[np.ndarray, int]:
    """The QP's optimum without its inequalities, in closed form, and the rank of ``B``.

    ``z = H⁻¹(g + Bᵀν)`` with ``(B H⁻¹ Bᵀ) ν = r − B H⁻¹ g`` (pseudo-inverse: an inconsistent
    hard stack gets the least-squares answer), ``H = I + Σ w CᵀC``, ``g = −c/2``.
    With no soft task (``H = I``, ``g = 0``) this is Theorem 3's ``z = B⁺ r``. A prioritised
    problem gets the lexicographic closed form (:func:`gaussqp.hierarchy.closed_form`).
    """
    if qp.levels is not None:
        from .hierarchy import closed_form as lexicographic

        z, ranks = lexicographic(qp.levels, qp.E, qp.e, qp.P.shape[0], rcond)
        return z, int(sum(ranks))
    H, g = 0.5 * qp.P, -0.5 * qp.c
    soft = not np.array_equal(H, np.eye(H.shape[0]))
    if qp.E is None:
        return (SPDSolver(H, "QP Hessian", SolverError).solve(g) if soft else g), 0
    assert qp.e is not None  # E and e come together
    if not soft:
        return pinv_solve(qp.E, qp.e, rcond)  # E already of full row rank (consistent_equalities)
    Hs = SPDSolver(H, "QP Hessian", SolverError)
    Hg, HBt = Hs.solve(g), Hs.solve(qp.E.T)
    nu, rank = pinv_solve(qp.E @ HBt, qp.e - qp.E @ Hg, rcond)
    return Hg + HBt @ nu, rank


def _check(r: Rows, qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None,
           tol: float = FEASIBILITY_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Row values and which of them leave ``[lo, hi]`` by more than the tolerance."""
    val = r.evaluate(qdd, u, f)
    return val, np.maximum(val - r.hi, r.lo - val) > tol * (1.0 + np.abs(val))


def meets_rows(qp: CondensedQP, z: np.ndarray) -> bool:
    """Whether ``z`` meets every inequality row of ``qp`` within its ``feasibility_tol`` — the
    rows' values ``G z + o`` in their own units (one product: the rows are already on ``z``)."""
    if qp.G is None:
        return True
    assert qp.G_offset is not None and qp.row_lo is not None and qp.row_hi is not None  # set with G
    val = qp.G @ z + qp.G_offset
    with np.errstate(invalid="ignore"):
        return not bool(np.any(np.maximum(val - qp.row_hi, qp.row_lo - val) > row_tolerance(qp, z, val)))


def row_tolerance(qp: CondensedQP, z: np.ndarray, val: np.ndarray) -> np.ndarray:
    """How far each inequality row's value ``val = G z + offset`` may leave its bounds and still
    count as met: the problem's ``feasibility_tol`` (:data:`FEASIBILITY_TOL` by default) ``· (1 + |val|)`` plus its rounding,
    ``min(ROUNDING_TOL · (|G| |z| + |offset|), ROUNDING_CAP)`` — relative to the row's value and,
    up to a fixed amount in the row's units, to its terms (never so loose that, at an extreme
    state, a negative normal force or a torque beyond its limit passes)."""
    assert qp.G is not None and qp.G_offset is not None  # called only with rows
    return _tolerance(val, np.abs(qp.G) @ np.abs(z) + np.abs(qp.G_offset), qp.feasibility_tol)


def _tolerance(val: np.ndarray, terms: np.ndarray, tol: float = FEASIBILITY_TOL) -> np.ndarray:
    return tol * (1.0 + np.abs(val)) + np.minimum(ROUNDING_TOL * terms, ROUNDING_CAP)


def active_rows(rows: list[Rows], qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None,
                tol: float = FEASIBILITY_TOL) -> list[str]:
    """The labels of the inequality rows that hold with equality at ``(q̈, u, f)`` — within the
    tolerance an answer is checked to (:func:`row_tolerance`, from the rows' own terms) — each
    with the side it is at, ``"… max"`` or ``"… min"``, and, where several rows share a label (a
    cone's faces), the face's number among them: ``"friction of contact 'left' (μ = 0.3) #2 max"``."""
    return [label for _, label in indexed_active_rows(rows, qdd, u, f, tol)]


def indexed_active_rows(rows: list[Rows], qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None,
                        tol: float = FEASIBILITY_TOL) -> list[tuple[int, str]]:
    """:func:`active_rows` with each row's index among all of ``rows``' rows stacked (its row of
    the condensed ``G``)."""
    out: list[tuple[int, str]] = []
    start = 0
    for r in rows:
        val = r.evaluate(qdd, u, f)
        slack = _tolerance(val, r.magnitude(qdd, u, f), tol)
        at_hi, at_lo = val >= r.hi - slack, val <= r.lo + slack  # (an infinite side is never reached)
        for i in np.flatnonzero(at_hi | at_lo):  # few rows: their labels only
            label = r.labels[i]
            name = label if r.labels.count(label) == 1 else f"{label} #{r.labels[:i + 1].count(label)}"
            out.append((start + int(i), f"{name} {'max' if at_hi[i] else 'min'}"))
        start += r.lo.size
    return out


def satisfies(rows: list[Rows], qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None,
              tol: float = FEASIBILITY_TOL) -> bool:
    """Whether ``(q̈, u, f)`` meets every row (within ``tol``, by default :data:`FEASIBILITY_TOL`)."""
    return not any(_check(r, qdd, u, f, tol)[1].any() for r in rows)


def violations(rows: list[Rows], qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None,
               tol: float = FEASIBILITY_TOL) -> list[tuple[str, float, float, float]]:
    """Rows that ``(q̈, u, f)`` violates (by more than ``tol``): ``(label, value, lo, hi)``."""
    out: list[tuple[str, float, float, float]] = []
    for r in rows:
        val, bad = _check(r, qdd, u, f, tol)
        out.extend((r.labels[i], float(val[i]), float(r.lo[i]), float(r.hi[i])) for i in np.flatnonzero(bad))
    return out


def clip_boxes(rows: list[Rows], u: np.ndarray) -> np.ndarray:
    """``u`` projected onto its actuator boxes (rows ``lo ≤ u ≤ hi``): an accepted answer leaves
    them by at most :data:`FEASIBILITY_TOL` of its terms — rounding in ``u = u1 + L z`` when
    ``u1`` is large — and the command sent to the motors then honours its bounds exactly."""
    for r in rows:
        if isinstance(r.G_u, str) and r.G_q is None and r.G_f is None:
            u = np.clip(u, r.lo, r.hi)
    return u


def any_active(qp: CondensedQP, z: np.ndarray) -> bool:
    """Whether some inequality holds with equality (within the problem's ``feasibility_tol``) at ``z``."""
    if qp.G is None:
        return False
    gz = qp.G @ z
    tol = qp.feasibility_tol * (1.0 + np.abs(gz))
    return bool(np.any(gz >= qp.hi - tol) or np.any(gz <= qp.lo + tol))


def explain(found: list[tuple[str, float, float, float]], culprits: dict[str, list[str]], notes: list[str],
            relaxed_notes: list[str] | None, envelope: str | None = None) -> str:
    """The message of :class:`~gaussqp.InfeasibleProblemError`, in the user's terms.

    ``notes``: what each backend said on the problem; ``relaxed_notes``: the same for the
    problem with the hard tasks relaxed (``on_infeasible="relax"``), ``None`` when not tried;
    ``envelope``: why the state is beyond the numerical envelope, when it is (the bounds then
    need not contradict each other: no answer can be checked against them).
    """
    if relaxed_notes is None:
        lines = ["no QP backend found an answer that meets the hard tasks within the bounds "
                 f"({'; '.join(notes)}); the unbounded answer leaves them:"]
    elif envelope is not None:
        lines = ["even with every hard task relaxed into a soft one, no answer within the inequalities was found "
                 f"({'; '.join(relaxed_notes)}) — {envelope}."]
    else:
        lines = ["even with every hard task relaxed into a soft one, the inequalities cannot all be met — they "
                 f"contradict each other at this state ({'; '.join(relaxed_notes)})."]
    for label, value, lo, hi in found[:8]:
        limit = hi if value > hi else lo
        who = culprits.get(label) or ["only all of them together"]
        lines.append(f"  {label}: the unbounded answer needs {value:.4g}, limit {limit:.4g} — needed by task(s) "
                     f"{', '.join(who)}")
    if len(found) > 8:
        lines.append(f"  … and {len(found) - 8} more rows")
    if envelope is not None and relaxed_notes is None:
        lines.append(f"But {envelope}.")
    if relaxed_notes is None:
        lines.append("Pass on_infeasible='relax' to get the best bounded answer and each task's residual.")
    return "\n".join(lines)

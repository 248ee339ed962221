"""Strict priorities: a lexicographic sequence of least-squares levels on the condensed variable.

After condensation (:mod:`gaussqp.qp`) every task is rows ``C z ≈ e`` on ``z`` (``u = u1 + L z``,
``L Lᵀ = N⁻¹``). A stack of levels ``0, 1, …`` is solved lexicographically::

    hard:     E z = e  (consistent rows),  lo ≤ G z ≤ hi
    level k:  minimise f_k(z) = ‖C_k z − e_k‖² + Σ_i (v_i / ‖g_i‖)²  among the optima of the levels above
    last:     minimise ½ zᵀ P z = (u − u1)ᵀ N (u − u1)  — the paper's principle as the tie-break

(``v_i`` the violation of an inequality row ``g_i`` placed at level ``k``, in units of that row's
norm; none for a level of tasks only.) A level is a least-squares problem of its residual and
slacks: whenever the hard rows have a common point it has an optimum, and :func:`solve` returns
it — never an exception for a priority level.

The solver is our own (:mod:`gaussqp.active_set`, one compiled call per tick): the hard
equalities by a pivoted QR, a phase 1 that finds a point of the hard inequalities or proves there
is none, then per level a primal active-set method on the null space of the levels above, every
iterate feasible, each answer exact on its working set (its KKT stationarity is reported:
:attr:`LevelReport.stationarity`). :class:`Hierarchy` keeps each level's working set from one
tick to the next, by row names, and starts the next tick from it (:attr:`LevelReport.warm`).

Without inequalities this is the nested pseudo-inverse ``z_k = z_{k−1} + Z (C_k Z)⁺(e_k − C_k
z_{k−1})`` (Siciliano & Slotine 1991) — :func:`closed_form` is the same solver with no inequality
row. ``SolverOptions(hierarchy="daqp")`` hands the same problem to DAQP's own hierarchical mode
instead (Arnström, Bemporad & Axehill 2022; for comparison: ``gaussqp bench whole-body``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import active_set
from .errors import DefinitionError
from .linalg import RCOND
from .qp import consistent_equalities
from .solvers import SETTINGS, BackendResult

#: A row's bound may be missed by this (relative to ``1 + |value|`` in the row's units) where a
#: level starts — the controller's own test of an answer (:data:`gaussqp.qp.FEASIBILITY_TOL`).
ACTIVE_TOL = 1e-7
#: A working row whose multiplier is below ``−MULTIPLIER_TOL`` of the level's gradient scale
#: leaves the working set; one above ``PIN_TOL`` of it is active on the level's whole optimal set
#: and is held for the levels below (Escande et al. 2014, §4.2).
MULTIPLIER_TOL, PIN_TOL = 1e-12, 1e-8
#: Active-set iterations per level before it returns its last (feasible) iterate, flagged
#: ``"iteration cap"`` (:attr:`gaussqp.SolverOptions.max_iter`).
MAX_ITER = 200
#: The methods a prioritised stack can be solved by (:attr:`gaussqp.SolverOptions.hierarchy`).
METHODS = ("active-set", "daqp")
_STATUS = {active_set.OPTIMAL: "optimal", active_set.CAP: "iteration cap"}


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
    #: a name per row of ``G`` (for the working sets' warm start and :attr:`LevelReport.active`)
    labels: list[str] | None = None


@dataclass
class LevelReport:
    """What one level achieved, and how: the evidence that it is the lexicographic optimum."""

    priority: int
    tasks: list[str]
    residual: float  #: ‖C z − e‖ at the answer (in the condensed, weighted units)
    violation: float  #: ‖v / ‖g‖‖ of the level's own inequality rows (0 without)
    rank: int  #: directions the level's task rows fixed (column-pivoted QR)
    iterations: int  #: active-set iterations on this level this tick
    #: ``"optimal"``, or ``"iteration cap"`` (the last feasible iterate: every hard row met)
    status: str = "optimal"
    #: the rows in the level's working set at its answer, by name and side (``"… max"``/``"… min"``)
    active: list[str] = field(default_factory=list)
    warm: int = 0  #: how many of them came from the previous tick's working set of this level
    changes: int = 0  #: rows that entered or left the working set relative to that warm start
    #: ‖Aᵀ(A y − r) + Σ μ_i b_i‖ relative to ‖A‖ ‖r‖: zero (rounding) for an exact answer
    stationarity: float = 0.0


@dataclass
class Solution(BackendResult):
    """A prioritised answer: :class:`~gaussqp.solvers.BackendResult` plus one report per level."""

    levels: list[LevelReport] = field(default_factory=list)
    hard_rank: int = 0  #: rank of the hard equality rows ``E``
    #: when the hard rows have no common point: the rows phase 1 found in conflict, by name
    conflict: list[str] = field(default_factory=list)


def row_labels(rows) -> list[str]:
    """One name per stacked row of ``rows`` (:class:`~gaussqp.constraints.Rows`): its label, numbered
    where several rows share one (a cone's faces: ``"… #2"``) — the names working sets are kept by."""
    out: list[str] = []
    for r in rows:
        labels = r.labels
        if len(set(labels)) == len(labels):
            out.extend(labels)
            continue
        seen: dict[str, int] = {}
        for label in labels:
            seen[label] = seen.get(label, 0) + 1
            out.append(label if labels.count(label) == 1 else f"{label} #{seen[label]}")
    return out


class Hierarchy:
    """The prioritised problem's solver, with each level's working set kept between ticks.

    ``method``: ``"active-set"`` (ours, :mod:`gaussqp.active_set`) or ``"daqp"`` (DAQP's
    hierarchical mode, for comparison: no warm start, no per-level report beyond residuals);
    ``max_iter``: active-set iterations per level (then ``"iteration cap"``)."""

    def __init__(self, method: str = "active-set", max_iter: int = MAX_ITER) -> None:
        if method not in METHODS:
            raise DefinitionError(f"hierarchy method {method!r:.80} is not one of {list(METHODS)}")
        self.method, self.max_iter = method, int(max_iter)
        self.reset()

    def reset(self) -> None:
        """Forget the working sets: the next tick starts cold."""
        self._keys: tuple | None = None  # (level priorities, row names) of the last tick
        self._act: np.ndarray | None = None  # its working sets, (levels + 2) × rows
        self._by_name: dict = {}
        self._z: np.ndarray | None = None  # the last answer: the next tick starts there

    def solve(self, P, E, e, G, lo, hi, levels: list[Level], rcond: float = RCOND, G_offset=None,
              labels: list[str] | None = None) -> Solution:
        """The lexicographic optimum (module docstring). ``G, lo, hi``: the hard inequality rows,
        ``G_offset`` their values at ``z = 0`` (tolerances relative to their values in their own
        units), ``labels`` their names. Returns a :class:`Solution`, not found only when the hard
        rows have no common point (:attr:`Solution.conflict` names the rows)."""
        n = P.shape[0]
        rows = _stack(n, G, lo, hi, G_offset, labels, levels)
        if self.method == "daqp":
            return _daqp(P, E, e, rows, levels)
        return self._active_set(P, E, e, rows, levels, rcond)

    def _active_set(self, P, E, e, rows, levels: list[Level], rcond: float) -> Solution:
        n = P.shape[0]
        G, lo, hi, go, level, names = rows
        K, mg = len(levels), G.shape[0]
        C = np.vstack([lv.C for lv in levels]) if levels else np.zeros((0, n))
        ce = np.concatenate([lv.e for lv in levels]) if levels else np.zeros(0)
        offsets = np.cumsum([0] + [lv.C.shape[0] for lv in levels]).astype(np.int64)
        scales = np.array([max(lv.scale or 0.0, _frobenius(lv.C)) for lv in levels])
        keys = (tuple(lv.priority for lv in levels), tuple(names))
        warm = self._warm(keys, K, mg, levels, names)
        z = np.zeros(n)
        rep = np.zeros((K + 2, 8))
        act = np.zeros((K + 2, mg), dtype=np.int64)
        mult = np.zeros((K + 2, mg))
        E_ = np.zeros((0, n)) if E is None else np.ascontiguousarray(E)
        e_ = np.zeros(0) if e is None else np.ascontiguousarray(e)
        hint = self._z if self._z is not None and self._z.shape == (n,) else z  # where the last tick ended
        status = active_set.hlsq(E_, e_, C, ce, offsets, scales, np.ascontiguousarray(P), G, lo, hi, go, level,
                                 warm, hint, rcond, ACTIVE_TOL, MULTIPLIER_TOL, PIN_TOL, self.max_iter, z, rep, act,
                                 mult)
        if status == active_set.INFEASIBLE:
            self.reset()
            hard = np.flatnonzero(level < 0)
            conflict = [names[i] for i in _irreducible(E_, e_, G, lo, hi, go, hard, np.flatnonzero(act[K + 1] == 3),
                                                       rcond, self.max_iter)]
            return Solution(None, False, "the hard rows have no common point; these cannot all hold (remove any "
                            "one and the others can): " + ", ".join(conflict), None, conflict=conflict)
        if status != active_set.OPTIMAL:
            self.reset()
            return Solution(None, False, "the hierarchy's arithmetic failed (non-finite rows, or an effort Hessian "
                            "that is not positive definite)", None)
        self._keys, self._act, self._z = keys, act, z
        self._by_name = {}
        reports = []
        for k, lv in enumerate(levels):
            sides = act[k]
            on = np.flatnonzero((sides == 1) | (sides == -1))
            reports.append(LevelReport(lv.priority, lv.tasks, float(rep[k, 0]), float(rep[k, 1]), int(rep[k, 2]),
                                       int(rep[k, 3]), _STATUS.get(int(rep[k, 5]), "optimal"),
                                       [f"{names[i]} {'max' if sides[i] == 1 else 'min'}" for i in on],
                                       int(rep[k, 6]), int(rep[k, 4]), float(rep[k, 7])))
        iterations = int(rep[:, 3].sum() + rep[K + 1, 1])
        capped = any(r.status != "optimal" for r in reports)
        hard_rank = int(rep[K + 1, 3])
        return Solution(z, True, "iteration cap on some level (its last feasible iterate)" if capped else "optimal",
                        iterations, levels=reports, hard_rank=hard_rank)

    def _warm(self, keys, K: int, mg: int, levels: list[Level], names: list[str]) -> np.ndarray:
        """Each level's guessed working set: the last tick's as it is when the levels and rows are
        the same, else mapped by level priority and row name."""
        if self._act is None:
            return np.zeros((K + 2, mg), dtype=np.int64)
        if keys == self._keys:
            return self._act
        if not self._by_name:  # the last tick's sets by (priority, row name), made once per change
            assert self._keys is not None  # (set with _act)
            old_levels, old_names = self._keys
            for k, priority in enumerate(list(old_levels) + ["effort", "phase 1"]):
                for row in np.flatnonzero(self._act[k]):
                    self._by_name[(priority, old_names[row])] = int(self._act[k, row])
        warm = np.zeros((K + 2, mg), dtype=np.int64)
        for k, priority in enumerate([lv.priority for lv in levels] + ["effort", "phase 1"]):
            for i, name in enumerate(names):
                warm[k, i] = self._by_name.get((priority, name), 0)
        return warm


def _irreducible(E, e, G, lo, hi, go, hard: np.ndarray, involved: np.ndarray, rcond: float,
                 max_iter: int) -> np.ndarray:
    """An irreducible set of hard inequality rows that have no common point with ``E z = e``:
    removing any one of them leaves a set that has one (a deletion filter, Chinneck & Dravnieks
    1991, each test one phase 1 of :func:`gaussqp.active_set.hlsq`). It starts from the rows
    phase 1 found involved (the ones still missed and those holding them back), or from every hard
    row if those alone have a common point. Only on the error path: a few phase 1s."""
    n = G.shape[1]

    def conflicting(rows: np.ndarray) -> bool:
        m = rows.size
        status = active_set.hlsq(E, e, np.zeros((0, n)), np.zeros(0), np.zeros(1, dtype=np.int64), np.zeros(0),
                                 2.0 * np.eye(n), np.ascontiguousarray(G[rows]), lo[rows], hi[rows], go[rows],
                                 np.full(m, -1, dtype=np.int64), np.zeros((2, m), dtype=np.int64), np.zeros(n),
                                 rcond, ACTIVE_TOL, MULTIPLIER_TOL, PIN_TOL, max_iter, np.zeros(n), np.zeros((2, 8)),
                                 np.zeros((2, m), dtype=np.int64), np.zeros((2, m)))
        return status == active_set.INFEASIBLE

    keep = list(involved) if involved.size and conflicting(involved) else list(hard)
    for row in list(keep):
        trial = np.array([r for r in keep if r != row], dtype=np.int64)
        if conflicting(trial):
            keep = list(trial)
    return np.array(keep, dtype=np.int64)


def solve(P, E, e, G, lo, hi, levels: list[Level], rcond: float = RCOND, G_offset=None,
          labels: list[str] | None = None, max_iter: int = MAX_ITER) -> Solution:
    """:meth:`Hierarchy.solve` without a warm start (a cold, one-off solve)."""
    return Hierarchy(max_iter=max_iter).solve(P, E, e, G, lo, hi, levels, rcond, G_offset, labels)


def closed_form(levels: list[Level], E: np.ndarray | None, e: np.ndarray | None, n: int,
                rcond: float = RCOND) -> tuple[np.ndarray, list[int]]:
    """The lexicographic least-squares, least-norm ``z`` for equality levels (no inequality), by
    the same solver. Returns ``z`` and the rank each level (hard rows first, if any) added."""
    if any(lv.G is not None for lv in levels):
        raise DefinitionError("the lexicographic closed form has no inequality below the top level; "
                              "the controller solves such a stack as a QP (hierarchy.solve)")
    sol = solve(2.0 * np.eye(n), E, e, None, None, None, levels, rcond)
    assert sol.z is not None  # no inequality: every level has its least-squares answer
    hard = [] if E is None or not E.shape[0] else [sol.hard_rank]
    return sol.z, hard + [lv.rank for lv in sol.levels]


def _stack(n: int, G, lo, hi, G_offset, labels, levels: list[Level]):
    """Every inequality row (hard ones first, then each level's own) as ``(G, lo, hi, offset,
    level index, names)`` for the kernel (``lo``/``hi`` clipped to ±1e300; level −1: hard)."""
    blocks = [] if G is None else [(G, lo, hi, np.zeros(G.shape[0]) if G_offset is None else G_offset, -1,
                                    labels if labels is not None else [f"row {i}" for i in range(G.shape[0])])]
    for k, lv in enumerate(levels):
        if lv.G is not None:
            assert lv.lo is not None and lv.hi is not None  # set together with G
            blocks.append((lv.G, lv.lo, lv.hi, np.zeros(lv.G.shape[0]), k,
                           lv.labels if lv.labels is not None else [f"level {lv.priority} row {i}"
                                                                     for i in range(lv.G.shape[0])]))
    if not blocks:
        return (np.zeros((0, n)), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int64), [])
    if len(blocks) == 1:
        Gs, los, his, offs, k, names = blocks[0]
        level = np.full(Gs.shape[0], k, dtype=np.int64)
    else:
        Gs = np.vstack([b[0] for b in blocks])
        los, his, offs = (np.concatenate([b[i] for b in blocks]) for i in (1, 2, 3))
        level = np.concatenate([np.full(b[0].shape[0], b[4], dtype=np.int64) for b in blocks])
        names = [name for b in blocks for name in b[5]]
    return (np.ascontiguousarray(Gs, dtype=float), np.clip(los, -1e300, 1e300), np.clip(his, -1e300, 1e300),
            np.ascontiguousarray(offs, dtype=float), level, list(names))


def _daqp(P, E, e, rows, levels: list[Level]) -> Solution:
    """The hierarchy on DAQP's hierarchical mode (``break_points``): the hard rows, each level's
    task rows (equalities, sense 5) and own inequality rows (unit rows: DAQP weighs every row's
    violation alike), in level order; ``H = P/2`` is its least-distance tie-break."""
    import ctypes

    import daqp

    G, lo, hi, _, level, _ = rows
    n = P.shape[0]
    blocks, upper, lower, sense, breaks = [], [], [], [], []

    def add(A, up, down, s):
        blocks.append(A)
        upper.append(np.minimum(up, 1e30))
        lower.append(np.maximum(down, -1e30))
        sense.append(np.full(A.shape[0], s, dtype=np.intc))

    if E is not None and E.shape[0]:
        add(E, e, e, 5)
    hard = level < 0
    if hard.any():
        add(G[hard], hi[hard], lo[hard], 0)
    if blocks:
        breaks.append(sum(b.shape[0] for b in blocks))
    for k, lv in enumerate(levels):
        own = level == k
        if own.any():
            norms = np.maximum(np.sqrt(np.sum(G[own] ** 2, axis=1)), 1e-300)
            add(G[own] / norms[:, None], hi[own] / norms, lo[own] / norms, 0)
        if lv.C.shape[0]:  # as independent rows with the same least-squares cost up to a constant (DAQP
            # refuses dependent ones: "overdetermined initial working set")
            C_k, e_k = consistent_equalities(lv.C, lv.e, RCOND, lv.scale)
            add(C_k, e_k, e_k, 5)
        breaks.append(sum(b.shape[0] for b in blocks))
    A = np.vstack(blocks) if blocks else np.zeros((0, n))
    x, _, flag, info = daqp.solve(0.5 * P, np.zeros(n), A, np.concatenate(upper), np.concatenate(lower),
                                  np.concatenate(sense), break_points=np.array(breaks, dtype=ctypes.c_int),
                                  **SETTINGS["daqp"])
    if flag <= 0 or not np.all(np.isfinite(x)):
        return Solution(None, False, f"DAQP's hierarchical solve: exit flag {flag}", None)
    z = np.asarray(x, dtype=float)
    reports = [LevelReport(lv.priority, lv.tasks, _norm(lv.C @ z - lv.e), 0.0, 0,
                           int(info.get("iterations", 0)) if isinstance(info, dict) else 0) for lv in levels]
    return Solution(z, True, f"DAQP hierarchical (exit flag {flag})", None, levels=reports)


def _norm(x) -> float:
    return math.sqrt(float(x @ x))


def _frobenius(a: np.ndarray) -> float:
    return math.sqrt(float(np.sum(a * a)))

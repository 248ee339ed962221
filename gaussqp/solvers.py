"""QP backends: every ``qpsolvers`` backend by name (``"proxqp"`` on proxsuite's dense API, for
its iteration caps), proxsuite's native warm-started API, and DAQP's native API
(``"daqp-native"``, the default of ``solver="auto"``, not warm-started: through qpsolvers the same
DAQP solve made the tick about 40 % slower, ``docs/results/bench_solvers.json``).

All solve the condensed problem of :mod:`gaussqp.qp`::

    minimise ½ zᵀ P z + cᵀ z   subject to   E z = e,   lo ≤ G z ≤ hi

Tolerances are set tight where a backend's default is loose (:data:`SETTINGS`), and
:data:`ACCURACY` states, per backend, the agreement with an exact solution those settings buy
(relative to the size of the answer); the equivalence tests hold each backend to it.
"""

from __future__ import annotations

import math
import time
import warnings
from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import DefinitionError

#: Per-solve limits: iteration caps on every backend but quadprog (a finite active-set method,
#: the fallback) and wall-clock limits where the backend has one; a backend that hits one
#: reports a failure.
MAX_ITER, MAX_ITER_INNER, TIME_LIMIT_S = 1000, 200, 0.5
#: proxsuite (native, and ``"proxqp"``) has no wall-clock limit: its time is bounded by its outer
#: (proximal) iterations times its inner (semi-smooth Newton) ones. The answers it finds take at
#: most ~15 outer and ~30 inner iterations on the shipped problems, but a problem it cannot solve
#: ran to 1000 × 200 (3–18 s of CPU on Talos, more than a minute on some states): capped at
#: 100 × 50, at most 5000 Newton steps (~0.1–0.2 s on Talos's 29-variable, 98-row QPs) before it
#: reports a failure and the fallback answers.
PROXSUITE_MAX_ITER, PROXSUITE_MAX_ITER_INNER = 100, 50
#: Wall-clock budget [s] of one solve of a tick's problem, over every backend call it makes (the
#: chosen backend, then the fallback): once spent,
#: :func:`run` answers "budget spent" at once, so a tick's QP work ends within it plus the call in
#: progress — each call bounded by its backend's own caps; quadprog, which has none, is fast per
#: call (a few active-set steps) and only a sequence of calls could run long, which the budget
#: cuts. Set per solve by :func:`budget` (the controller does).
SOLVE_BUDGET_S = 1.0
_DEADLINE: ContextVar[float | None] = ContextVar("gaussqp_solve_deadline", default=None)
#: Keyword settings passed to each qpsolvers backend (tight tolerances, iteration and time caps).
SETTINGS: dict[str, dict] = {
    # DAQP's default primal_tol (1e-6) accepts answers that leave a bound by 1e-6: tightened
    "daqp": {"iter_limit": MAX_ITER, "primal_tol": 1e-10, "time_limit": TIME_LIMIT_S},
    # a finite dual active-set method (Goldfarb–Idnani) with neither an iteration nor a time limit
    # to set: each step adds or drops one row, so a call ends after finitely many (in practice a
    # few, ≤ 2 × rows on the shipped problems). It is the weighted problem's fallback (a
    # prioritised stack has its own solver); chosen by name, its calls are cut by the solve's
    # budget (SOLVE_BUDGET_S), a single call is not
    "quadprog": {},
    # proxqp is called on its own dense API (qpsolvers' route takes no inner-iteration cap)
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "max_iter": PROXSUITE_MAX_ITER,
               "max_iter_in": PROXSUITE_MAX_ITER_INNER},
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polishing": True, "polish_refine_iter": 10,
             "max_iter": 40 * MAX_ITER, "time_limit": TIME_LIMIT_S},
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10, "max_iter": 200,
                 "time_limit": TIME_LIMIT_S},
}
#: Relative agreement with the exact answer that each backend reaches with :data:`SETTINGS`
#: (measured by ``gaussqp bench solvers``; the equivalence tests hold each backend to it).
ACCURACY: dict[str, float] = {
    "daqp": 1e-9, "quadprog": 1e-9, "proxqp": 1e-6, "osqp": 1e-5, "clarabel": 1e-7, "proxsuite": 1e-6,
    "daqp-native": 1e-9,
}
NATIVE = "proxsuite"
DAQP_NATIVE = "daqp-native"
#: DAQP exit flags (its documentation), as statuses.
_DAQP_STATUS = {1: "optimal", 2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
                -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set"}


@dataclass
class BackendResult:
    """What a backend returned for one QP."""

    z: np.ndarray | None  #: solution, or None when not found
    found: bool
    status: str
    iterations: int | None
    #: the multipliers ``μ`` of the rows ``lo ≤ G z ≤ hi`` at the answer, where the backend gives
    #: them, in one convention for all: ``P z + c + Eᵀν + Gᵀμ = 0`` with ``μ_i ≥ 0`` at an upper
    #: bound, ``≤ 0`` at a lower one, zero where the row is slack (``None`` where not given)
    duals: np.ndarray | None = None


class Backend(ABC):
    """A QP solver with optional warm start across ticks.

    :meth:`solve` takes the condensed problem ``min ½ zᵀPz + cᵀz  s.t.  E z = e,  lo ≤ G z ≤ hi``
    (``E``/``G`` may be ``None``; ``lo``/``hi`` may hold ±inf) and returns a
    :class:`BackendResult`; it may raise anything (the backend's own exceptions): callers go
    through :func:`run`, which turns those into failed results naming the backend.
    """

    name: str
    #: the keyword settings of this backend's solves: :data:`SETTINGS`' entry for it, with a
    #: controller's :attr:`gaussqp.SolverOptions.backend_settings` over it
    settings: dict

    @abstractmethod
    def solve(self, P, c, E, e, G, lo, hi) -> BackendResult:
        """Solve ``min ½ zᵀPz + cᵀz  s.t.  E z = e,  lo ≤ G z ≤ hi`` (``P``: ``n × n`` SPD or PSD,
        ``E``: ``p × n`` or None, ``G``: ``k × n`` or None, ``lo``/``hi`` size ``k`` with ±inf
        where open). Returns a :class:`BackendResult` (``found`` False with a status rather than
        raising where the backend allows; the caller checks every answer, :func:`gaussqp.qp.rejection`)."""

    def reset(self) -> None:
        """Forget what the last solves left behind (warm starts): the next solve starts cold."""
        for key in ("_last", "_warm"):
            if hasattr(self, key):
                setattr(self, key, None)


@contextmanager
def budget(seconds: float = SOLVE_BUDGET_S) -> Iterator[None]:
    """Every :func:`run` inside gives up once ``seconds`` of wall-clock time have passed (an
    enclosing, earlier deadline is kept)."""
    outer = _DEADLINE.get()
    deadline = time.perf_counter() + seconds
    token = _DEADLINE.set(deadline if outer is None else min(outer, deadline))
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def run(backend: Backend, P, c, E, e, G, lo, hi) -> BackendResult:
    """``backend.solve`` with its exceptions caught: a raising backend is a failed solve whose
    status names the exception (never a raw traceback out of a control tick); inside a
    :func:`budget` that is spent, a failed solve at once."""
    deadline = _DEADLINE.get()
    if deadline is not None and time.perf_counter() > deadline:
        return BackendResult(None, False, "not called: the solve's time budget is spent", None)
    try:
        with np.errstate(all="ignore"):
            return backend.solve(P, c, E, e, G, lo, hi)
    except Exception as exc:  # noqa: BLE001 - every backend raises its own types (OSQPException, ValueError…)
        return BackendResult(None, False, f"{type(exc).__name__}: {exc}", None)


class QpsolversBackend(Backend):
    """Any ``qpsolvers`` backend; two-sided rows become ``G z ≤ hi`` and ``−G z ≤ −lo``."""

    def __init__(self, name: str, settings: Mapping | None = None) -> None:
        import qpsolvers

        if name not in qpsolvers.available_solvers:
            raise DefinitionError(f"QP backend {name!r} is not installed; available: "
                                f"{sorted(qpsolvers.available_solvers) + [NATIVE]}")
        self.name = name
        self.settings = {**SETTINGS.get(name, {}), **(settings or {})}
        self._sparse = name in ("osqp", "clarabel")
        self._last: np.ndarray | None = None

    def solve(self, P, c, E, e, G, lo, hi) -> BackendResult:
        """Through ``qpsolvers.solve_problem`` (two-sided rows split, warm start from the last answer);
        ``"proxqp"`` on proxsuite's dense API with both its iteration caps (:meth:`_proxqp`)."""
        if self.name == "proxqp":
            return self._proxqp(P, c, E, e, G, lo, hi)
        from qpsolvers import Problem, solve_problem

        Gs, hs = _one_sided(G, lo, hi)
        mats = [P, Gs, E]
        if self._sparse:
            from scipy import sparse

            mats = [None if x is None else sparse.csc_matrix(x) for x in mats]
        problem = Problem(mats[0], c, mats[1], hs, mats[2], e)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # status is reported through BackendResult instead
            sol = solve_problem(problem, solver=self.name, initvals=self._last, **self.settings)
        finite = sol.x is not None and bool(np.all(np.isfinite(sol.x)))
        found = bool(sol.found) and finite
        self._last = sol.x if found else None
        return BackendResult(sol.x if found else None, found, _status(sol), _iterations(sol),
                             duals=_two_sided(sol.z, lo, hi) if found else None)

    def _proxqp(self, P, c, E, e, G, lo, hi) -> BackendResult:
        """A fresh proxsuite dense QP per call (as qpsolvers makes one), two-sided rows as they are,
        warm-started from the last answer — with its outer and inner iteration caps, which
        qpsolvers' ``proxqp`` route cannot set (the inner one bounds its time)."""
        from proxsuite import proxqp

        qp = proxqp.dense.QP(P.shape[0], 0 if E is None else E.shape[0], 0 if G is None else G.shape[0])
        _configure(qp, self.settings)
        qp.init(P, c, E, e, G, None if G is None else np.maximum(lo, -1e20), None if G is None else np.minimum(hi, 1e20))
        if self._last is not None and self._last.shape == (P.shape[0],):
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
            qp.solve(self._last, None, None)
        else:
            qp.solve()
        res = qp.results
        found = res.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED and bool(np.all(np.isfinite(res.x)))
        self._last = res.x.copy() if found else None
        return BackendResult(res.x.copy() if found else None, found, str(res.info.status).split(".")[-1],
                             int(res.info.iter), duals=res.z.copy() if found and G is not None else None)


class ProxsuiteBackend(Backend):
    """proxsuite's dense ``proxqp`` API, kept across ticks and warm-started from the last answer.

    Guards against two proxsuite 0.8.0 bugs: ``WARM_START_WITH_PREVIOUS_RESULT`` is never used
    (explicit warm start with the previous primal/dual values instead), and ``update()`` is
    called before every ``solve()``; ``box_constraints`` is off.
    """

    name = NATIVE

    def __init__(self, settings: Mapping | None = None) -> None:
        self.settings = {**SETTINGS["proxqp"], **(settings or {})}
        self._qp: Any = None  # proxqp.dense.QP, made on the first solve
        self._shape: tuple[int, int, int] | None = None
        self._warm: tuple | None = None

    def solve(self, P, c, E, e, G, lo, hi) -> BackendResult:
        """proxsuite's dense QP, rebuilt when the sizes change, warm-started otherwise."""
        from proxsuite import proxqp

        n = P.shape[0]
        shape = (n, 0 if E is None else E.shape[0], 0 if G is None else G.shape[0])
        lo_f = None if G is None else np.maximum(lo, -1e20)
        hi_f = None if G is None else np.minimum(hi, 1e20)
        if self._qp is None or shape != self._shape:
            self._qp = proxqp.dense.QP(*shape)
            _configure(self._qp, self.settings)
            self._qp.init(P, c, E, e, G, lo_f, hi_f)
            self._shape, self._warm = shape, None
        else:
            self._qp.update(P, c, E, e, G, lo_f, hi_f)
        if self._warm is None:
            self._qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            self._qp.solve()
        else:
            self._qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
            self._qp.solve(*self._warm)
        res = self._qp.results
        found = res.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED and bool(np.all(np.isfinite(res.x)))
        self._warm = (res.x.copy(), res.y.copy(), res.z.copy()) if found else None
        return BackendResult(res.x.copy() if found else None, found, str(res.info.status).split(".")[-1],
                             int(res.info.iter), duals=res.z.copy() if found and G is not None else None)


class DaqpBackend(Backend):
    """DAQP called directly: two-sided rows as they are, equalities flagged (sense 5)."""

    name = DAQP_NATIVE

    def __init__(self, settings: Mapping | None = None) -> None:
        self.settings = {**SETTINGS["daqp"], **(settings or {})}

    def solve(self, P, c, E, e, G, lo, hi) -> BackendResult:
        """DAQP called natively (its two-sided rows and equality rows in one bound vector)."""
        import daqp

        blocks = [x for x in (G, E) if x is not None]
        A = np.vstack(blocks) if len(blocks) > 1 else (blocks[0] if blocks else np.zeros((0, P.shape[0])))
        n_in = 0 if G is None else G.shape[0]
        upper = np.concatenate([np.minimum(hi, 1e30) if G is not None else np.zeros(0), e if E is not None else np.zeros(0)])
        lower = np.concatenate([np.maximum(lo, -1e30) if G is not None else np.zeros(0), e if E is not None else np.zeros(0)])
        sense = np.zeros(upper.size, dtype=np.intc)
        sense[n_in:] = 5  # equality rows
        x, _, flag, info = daqp.solve(P, c, A, upper, lower, sense, **self.settings)
        found = flag > 0 and bool(np.all(np.isfinite(x)))  # DAQP: positive exit flags are solutions
        lam = info.get("lam") if isinstance(info, dict) else None  # (DAQP's sign convention is ours)
        return BackendResult(np.asarray(x) if found else None, found, _DAQP_STATUS.get(flag, f"exit flag {flag}"),
                             int(info.get("iterations", 0)) if isinstance(info, dict) else None,
                             duals=np.asarray(lam[:n_in], dtype=float) if found and lam is not None and n_in else None)


def _configure(qp, settings: dict) -> None:
    """A proxsuite QP's settings: quiet, its caps (:data:`PROXSUITE_MAX_ITER`), then ``settings``."""
    qp.settings.verbose = False
    qp.settings.max_iter, qp.settings.max_iter_in = PROXSUITE_MAX_ITER, PROXSUITE_MAX_ITER_INNER
    for key, value in settings.items():
        setattr(qp.settings, key, value)


def check_settings(name: str, settings) -> dict:
    """``settings`` for backend ``name`` as a dict, each a name the backend takes (DAQP's and
    proxsuite's checked against their own lists; a qpsolvers backend's passed on as they are) with
    a finite number or a bool — else a :class:`~gaussqp.DefinitionError` naming the backend and key."""
    from numbers import Real

    if not isinstance(settings, Mapping):
        raise DefinitionError(f"settings of backend {name!r} must be a mapping key → value, got {settings!r:.80}")
    known = _known_settings(name)
    for key, value in settings.items():
        if not isinstance(key, str) or (known is not None and key not in known):
            raise DefinitionError(f"backend {name!r} has no setting {key!r}"
                                  + ("" if known is None else f"; it has {sorted(known)}"))
        if isinstance(value, bool):
            continue
        if not isinstance(value, Real) or not math.isfinite(float(value)):
            raise DefinitionError(f"setting {key!r} of backend {name!r} must be a finite number or a bool, "
                                  f"got {value!r:.80}")
    return dict(settings)


def _known_settings(name: str) -> set[str] | None:
    if name in (DAQP_NATIVE, "daqp"):
        import inspect

        import daqp

        return set(inspect.signature(daqp.solve).parameters) - {"H", "f", "A", "bupper", "blower", "sense",
                                                                  "break_points", "primal_start", "dual_start"}
    if name in (NATIVE, "proxqp"):
        from proxsuite import proxqp

        return {a for a in dir(proxqp.dense.QP(1, 0, 0).settings) if not a.startswith("_")} - {"initial_guess"}
    return None


def _one_sided(G, lo, hi):
    if G is None:
        return None, None
    up, down = np.isfinite(hi), np.isfinite(lo)
    Gs = np.vstack([G[up], -G[down]])
    hs = np.concatenate([hi[up], -lo[down]])
    return (Gs, hs) if hs.size else (None, None)


def _two_sided(z, lo, hi) -> np.ndarray | None:
    """The multipliers of the two-sided rows from those of :func:`_one_sided`'s split
    (``G z ≤ hi`` rows first, then ``−G z ≤ −lo``): ``μ = z_up − z_down``, row by row."""
    if z is None or lo is None:
        return None
    up, down = np.isfinite(hi), np.isfinite(lo)
    if np.size(z) != up.sum() + down.sum():
        return None
    mu = np.zeros(lo.size)
    mu[up] += z[:int(up.sum())]
    mu[down] -= z[int(up.sum()):]
    return mu


def _status(sol) -> str:
    extras = sol.extras or {}
    status = getattr(extras.get("info"), "status", None) or extras.get("status")
    if status is None:
        return "solved" if sol.found else "not solved"
    return str(status).split(".")[-1]


def _iterations(sol) -> int | None:
    extras = sol.extras or {}
    info = extras.get("info")
    if info is not None and hasattr(info, "iter"):
        return int(info.iter)
    if "iterations" in extras:
        return int(np.asarray(extras["iterations"]).ravel()[0])
    return None


def backend(name: str, settings: Mapping | None = None) -> Backend:
    """A fresh backend by name: ``"proxsuite"`` (native, warm-started), ``"daqp-native"``, or a
    qpsolvers name; ``settings`` (:func:`check_settings`) over its :data:`SETTINGS`."""
    if name == NATIVE:
        return ProxsuiteBackend(settings)
    return DaqpBackend(settings) if name == DAQP_NATIVE else QpsolversBackend(name, settings)


def fallback_for(name: str) -> str:
    """The backend asked when ``name`` fails: quadprog (an exact dual active-set method), or
    DAQP for quadprog itself."""
    return DAQP_NATIVE if name == "quadprog" else "quadprog"


def check_name(name, extra: tuple[str, ...]) -> None:
    """:class:`DefinitionError` unless ``name`` is one of ``extra`` or an installed backend (all listed)."""
    if not isinstance(name, str) or (name not in extra and name not in available()):
        raise DefinitionError(f"unknown solver {name!r} (or its package is not installed); "
                            f"choose one of {list(extra) + available()}")


def available() -> list[str]:
    """Installed backends usable by name."""
    import qpsolvers

    return sorted(set(qpsolvers.available_solvers) & set(SETTINGS)) + [NATIVE, DAQP_NATIVE]

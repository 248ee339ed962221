"""Small numerical kernels shared by the whole library.

No explicit inverse is formed anywhere: systems are solved through Cholesky factors, and the
pseudo-inverse is an SVD with an explicit, user-visible tolerance (rank-revealing).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular

from . import kernels
from .errors import DefinitionError, GaussQPError, MetricError, ModelError, NonFiniteError, ShapeError, SolverError

#: Relative singular-value cut-off of :func:`pinv_solve`: singular values at or below
#: ``RCOND · max(σ_max, scale)`` are treated as zero (``scale``: the matrix's size without
#: cancellation, where the caller gives one; else ``RCOND · σ_max``).
RCOND = 1e-10


def _not_a_number(x) -> object | None:
    """The first entry of ``x`` (a scalar, array or nested sequence) that is text or a boolean,
    which ``np.asarray(x, dtype=float)`` would silently turn into a number; else None."""
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "biufc":
            return x.flat[0] if x.dtype.kind == "b" and x.size else None
        x = x.ravel().tolist()
    if isinstance(x, (bool, np.bool_, str, bytes)):
        return x
    if isinstance(x, (list, tuple)):
        stack = [x]
        while stack:
            for item in stack.pop():
                if isinstance(item, (list, tuple, np.ndarray)):
                    stack.append(item.ravel().tolist() if isinstance(item, np.ndarray) else item)
                elif isinstance(item, (bool, np.bool_, str, bytes)):
                    return item
    return None


def as_real(x, name: str) -> np.ndarray:
    """``x`` as a float array; :class:`DefinitionError` for text, booleans, objects or complex numbers."""
    try:
        complex_ = np.iscomplexobj(x)
    except (TypeError, ValueError) as exc:  # a ragged nested list
        raise DefinitionError(f"{name} must be numbers (a flat list or an array), got {x!r:.80} ({exc})") from None
    if complex_:
        raise DefinitionError(f"{name} must be real, got a complex array")
    bad = _not_a_number(x)
    if bad is not None:
        raise DefinitionError(f"{name} must be numbers, got {bad!r:.40} ({type(bad).__name__}) in {x!r:.80}")
    try:
        with np.errstate(all="ignore"):
            return np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise DefinitionError(f"{name} must be numbers, got {x!r:.80} ({exc})") from None


def as_scalar(x, name: str, *, lo: float | None = None, hi: float | None = None,
              lo_open: bool = False, finite: bool = True) -> float:
    """``x`` as a real number (not a bool or a string) in ``[lo, hi]`` (``(lo, hi]`` if ``lo_open``).

    Raises :class:`DefinitionError` naming ``name`` otherwise.
    """
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise DefinitionError(f"{name} must be a number, got {x!r:.80} ({type(x).__name__})")
    value = float(x)
    if math.isnan(value) or (finite and not math.isfinite(value)):
        raise NonFiniteError(f"{name} must be finite, got {value}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise DefinitionError(f"{name} must be {'>' if lo_open else '>='} {lo:g}, got {value:g}")
    if hi is not None and value > hi:
        raise DefinitionError(f"{name} must be <= {hi:g}, got {value:g}")
    return value


def as_rcond(rcond) -> float:
    """A pseudo-inverse cut-off: a finite number in ``[0, 1)`` (relative to ``σ_max``)."""
    value = as_scalar(rcond, "rcond", lo=0.0)
    if value >= 1.0:
        raise DefinitionError(f"rcond is relative to the largest singular value (or the matrix's size) and must be "
                              f"< 1, got {value:g}")
    return value


def as_matrix(x, shape: tuple[int | None, int | None], name: str) -> np.ndarray:
    """Return ``x`` as a finite real matrix of ``shape`` (``None`` = any), or raise naming it."""
    a = as_real(x, name)
    if a.ndim != 2 or any(s is not None and s != d for s, d in zip(shape, a.shape)):
        want = "×".join("?" if s is None else str(s) for s in shape)
        raise ShapeError(f"{name} must be a {want} matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or inf")
    return a


def all_finite(x: np.ndarray) -> bool:
    """Whether every entry is finite: one compiled pass for float arrays (no overflow warning)."""
    if x.dtype == np.float64:
        return kernels.finite(x if x.ndim == 1 else x.ravel())
    return bool(np.isfinite(x).all())


def as_vector(x, size: int | None, name: str) -> np.ndarray:
    """Return ``x`` as a finite float vector of ``size`` (``None`` = any), or raise naming it."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1 and (size is None or x.size == size):
        if not all_finite(x):  # the per-tick fast path: one check, no copy
            raise NonFiniteError(f"{name} contains NaN or inf: {x}")
        return x
    a = as_real(x, name)
    if a.ndim == 0 or (a.ndim == 2 and 1 in a.shape):
        a = a.reshape(-1)
    if a.ndim != 1 or (size is not None and a.shape[0] != size):
        raise ShapeError(f"{name} must be a vector of size {size}, got shape {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or inf: {a}")
    return a


def symmetrize(a: np.ndarray) -> np.ndarray:
    """Return ``(a + aᵀ) / 2`` — exact symmetry for a matrix that should be symmetric."""
    return 0.5 * (a + a.T)


def spd_lower_factor(a: np.ndarray, name: str, tol: float = 1e-9) -> np.ndarray:
    """Lower Cholesky factor ``R`` (``a = R Rᵀ``); :class:`MetricError` unless ``a`` is symmetric positive definite."""
    scale = max(1.0, float(np.abs(a).max()))
    if not np.allclose(a, a.T, rtol=0.0, atol=tol * scale):
        raise MetricError(f"{name} is not symmetric (max |N - Nᵀ| = {np.abs(a - a.T).max():.3g})")
    return SPDSolver(a, name, MetricError).lower()


class SPDSolver:
    """Cholesky factorisation ``a = R Rᵀ`` of an SPD matrix (:func:`gaussqp.kernels.cholesky`):
    the replacement of ``inv``. Only the lower triangle of ``a`` is read. A matrix that is not
    positive definite raises ``error`` naming it (:class:`~gaussqp.ModelError` by default: an
    inertia matrix; :class:`~gaussqp.MetricError` for a metric)."""

    __slots__ = ("_r",)

    def __init__(self, a: np.ndarray, name: str = "M", error: type[GaussQPError] = ModelError) -> None:
        if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
            raise ShapeError(f"{name} must be a non-empty square matrix, got shape {a.shape}")
        r, status = kernels.cholesky(_float(a))
        if status != kernels.OK:
            raise error(f"{name} is not positive definite")
        self._r = r

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """``a⁻¹ rhs`` for a vector or matrix right-hand side (same shape as ``rhs``)."""
        if rhs.ndim not in (1, 2) or rhs.shape[0] != self._r.shape[0]:
            raise ShapeError(f"solve: a {self._r.shape[0]} × {self._r.shape[0]} matrix against a right-hand side "
                             f"of shape {rhs.shape}")
        if rhs.ndim == 1:
            return kernels.cho_solve_vector(self._r, _float(rhs))
        return kernels.cho_solve(self._r, _float(rhs))

    def lower(self) -> np.ndarray:
        """The lower factor ``R`` (``a = R Rᵀ``)."""
        return self._r


def _float(a: np.ndarray) -> np.ndarray:
    return a if a.dtype == np.float64 else a.astype(np.float64)


def clearly_definite(a: np.ndarray, pivot_rcond: float = 1e-6, floor: float = 0.0) -> SPDSolver | None:
    """The Cholesky factor of a symmetric ``a`` when it is clearly positive definite — every
    squared pivot of the factor at least ``pivot_rcond`` times the largest diagonal entry, and
    above ``floor`` (an absolute scale: noise is not definite) — else
    None (the caller then takes its rank-revealing path, an SVD). A cheap screen for the common,
    well-posed case (independent contact rows), never a rank decision on its own."""
    r, status = kernels.cholesky(_float(a))
    if status != kernels.OK:
        return None
    pivots = np.diag(r)
    if pivots.min() ** 2 < max(pivot_rcond * float(np.max(np.diag(a))), floor):
        return None
    solver = SPDSolver.__new__(SPDSolver)
    solver._r = r
    return solver


def pinv_solve(a: np.ndarray, rhs: np.ndarray, rcond: float = RCOND, scale: float | None = None) -> tuple[np.ndarray, int]:
    """Minimum-norm least-squares solution ``a⁺ rhs`` and the numerical rank of ``a``.

    An SVD (one-sided Jacobi, :func:`gaussqp.kernels.pinv_solve`); singular values
    ``<= rcond · σ_max`` are discarded, so a task at a kinematic singularity gets the
    least-squares answer instead of an exploding one. An empty ``a`` (no rows or no columns)
    has rank 0 and the answer 0.

    ``scale`` (optional) is the size ``a`` would have without cancellation — e.g.
    ``‖A M⁻¹‖ ‖D L‖`` for Theorem 3's ``A M⁻¹ D L`` — and the cut-off is then
    ``rcond · max(σ_max, scale)``: a product that is zero in exact arithmetic (a floating base's
    centre of mass, which no actuator can accelerate without contacts) and only rounding noise
    in floating point has rank 0, not full rank relative to its own noise.

    Raises :class:`NonFiniteError` for a non-finite ``a`` and :class:`SolverError` if the SVD
    does not converge.
    """
    if a.ndim != 2 or rhs.shape[0] != a.shape[0] or rhs.ndim not in (1, 2):
        raise ShapeError(f"pinv_solve: {a.shape} matrix against a right-hand side of shape {rhs.shape}")
    vector = rhs.ndim == 1
    out, rank, status = kernels.pinv_solve(_float(a), _float(rhs.reshape(-1, 1) if vector else rhs), rcond,
                                           -1.0 if scale is None else float(scale))
    if status == kernels.NOT_FINITE:
        raise NonFiniteError(f"pinv_solve: the {a.shape[0]} × {a.shape[1]} matrix has non-finite entries")
    if status != kernels.OK:
        raise SolverError(f"pinv_solve: the SVD of a {a.shape[0]} × {a.shape[1]} matrix did not converge "
                          f"in {kernels.MAX_SWEEPS} Jacobi sweeps")
    return (out[:, 0] if vector else out), rank


def lower_inverse_transpose_apply(r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``R⁻ᵀ x`` for a lower-triangular ``R`` (a triangular solve, no inverse)."""
    return solve_triangular(r, x, lower=True, trans="T", check_finite=False)

"""Theorems 1 and 3 of the paper, with an actuation matrix, as pure functions on arrays.

Problem (eq. 13, with eq. 19's ``D``)::

    minimise (u − u1)ᵀ N (u − u1)   subject to   A M⁻¹ (D u + F) = b

Solution (Theorem 3, eq. 12, written with a factor ``L Lᵀ = N⁻¹`` instead of ``N^{-1/2}``)::

    u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))

``M⁻¹`` is applied through a Cholesky solve, the pseudo-inverse is an SVD with tolerance
``rcond`` (both compiled, :mod:`gaussqp.kernels`); an inconsistent task (more rows than reachable
directions, or a singular Jacobian)
yields the least-squares task acceleration and its residual ``‖A q̈ − b‖``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import kernels
from .errors import DefinitionError, InfeasibleTaskError, NonFiniteError, ShapeError, SolverError
from .linalg import RCOND, SPDSolver, as_matrix, as_rcond, as_vector, symmetrize
from .metrics import factor_of

#: Residual ``‖A q̈ − b‖`` (relative to ``1 + ‖b‖``) above which a task counts as not met.
RESIDUAL_TOL = 1e-8


class TaskResidualWarning(UserWarning):
    """``closed_form`` met the task only in the least-squares sense."""


@dataclass
class Solution:
    """The answer of Theorem 3 and what it achieves."""

    u: np.ndarray  #: motor command
    qdd: np.ndarray  #: predicted acceleration M⁻¹ (D u + F)
    residual: float  #: ‖A q̈ − b‖ of that acceleration
    rank: int  #: numerical rank of A M⁻¹ D L
    task_error: np.ndarray  #: A q̈ − b (zero when the task is met)

    def met(self, b: np.ndarray) -> bool:
        """Whether the residual is within :data:`RESIDUAL_TOL` relative to ``1 + ‖b‖``."""
        return self.residual <= RESIDUAL_TOL * (1.0 + float(np.linalg.norm(b)))


_IDENTITY = np.zeros((0, 0))  # the kernel's "None": an identity L or D


def solve(
    M_solver: SPDSolver,
    F: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    L: np.ndarray | None,
    u1: np.ndarray | None,
    D: np.ndarray | None,
    rcond: float = RCOND,
) -> Solution:
    """Theorem 3 on pre-validated arrays: ``u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))``.

    ``L = None`` stands for ``L = I`` (``N = I``), ``D = None`` for ``D = I``, ``u1 = None``
    for ``u1 = 0``. This is the kernel used on every control tick: one compiled call
    (:func:`gaussqp.kernels.theorem3`), its answer checked finite there; a non-finite one raises
    :class:`~gaussqp.NonFiniteError`.
    """
    m = F.size if D is None else D.shape[1]
    u, qdd, task_error, residual, rank, status = kernels.theorem3(
        M_solver.lower(), F, A, b,
        _IDENTITY if L is None else L, np.zeros(m) if u1 is None else u1, _IDENTITY if D is None else D, rcond)
    if status == kernels.BAD_SHAPE:
        raise ShapeError(f"Theorem 3: sizes do not fit — M {M_solver.lower().shape}, F {F.shape}, A {A.shape}, "
                         f"b {b.shape}, L {None if L is None else L.shape}, u1 (the joint law's command) "
                         f"{None if u1 is None else u1.shape}, D {None if D is None else D.shape}")
    if status == kernels.NO_CONVERGENCE:
        raise SolverError(f"Theorem 3: the SVD of the {A.shape[0]} × {m} matrix A M⁻¹ D L did not converge in "
                          f"{kernels.MAX_SWEEPS} Jacobi sweeps")
    if status != kernels.OK:
        raise NonFiniteError("Theorem 3 produced a non-finite command from finite inputs: the problem is "
                             "numerically out of range (docs/design.md, 'Guarantees')")
    return Solution(u=u, qdd=qdd, residual=residual, rank=rank, task_error=task_error)


def closed_form(
    M: np.ndarray,
    F: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    N: np.ndarray | None = None,
    u1: np.ndarray | None = None,
    D: np.ndarray | None = None,
    *,
    rcond: float = RCOND,
    exact: bool = False,
) -> np.ndarray:
    """The ``u`` minimising ``(u − u1)ᵀ N (u − u1)`` subject to ``A M⁻¹ (D u + F) = b`` (Theorem 3).

    Parameters
    ----------
    M: ``n × n`` SPD inertia matrix (symmetrised here).
    F: ``n`` generalised forces other than the motor command (``−(C + G)``).
    A, b: task ``A q̈ = b`` with ``A`` of shape ``k × n`` (``k = 0``: no task, ``u = u1``).
    N: ``m × m`` SPD metric (default ``I``), ``m`` = columns of ``D``.
    u1: ``m`` joint-space command the answer stays closest to (default 0).
    D: ``n × m`` actuation matrix (default ``I``).
    rcond: relative singular-value cut-off of the pseudo-inverse.
    exact: raise :class:`InfeasibleTaskError` instead of warning when the task can only be met
        in the least-squares sense.

    Returns
    -------
    ``u`` (size ``m``). A task that cannot be met gives the least-squares answer and a
    :class:`TaskResidualWarning` stating the residual (or the error if ``exact``).
    """
    if not isinstance(exact, (bool, np.bool_)):
        raise DefinitionError(f"closed_form: exact must be True or False, got {exact!r:.80}")
    M = as_matrix(M, (None, None), "M")
    n = M.shape[0]
    if M.shape != (n, n) or n == 0:
        raise ShapeError(f"M must be a non-empty square matrix, got {M.shape}")
    M = symmetrize(M)
    F = as_vector(F, n, "F")
    A = as_matrix(A, (None, n), "A")
    b = as_vector(b, A.shape[0], "b")
    D = None if D is None else as_matrix(D, (n, None), "D")
    if D is not None and D.shape[1] == 0:
        raise ShapeError(f"D must have at least one column (actuator), got shape {D.shape}")
    m = n if D is None else D.shape[1]
    rcond = as_rcond(rcond)
    L = None if N is None else factor_of(as_matrix(N, (m, m), "N"), "N")
    u1 = None if u1 is None else as_vector(u1, m, "u1")
    sol = solve(SPDSolver(M, "M"), F, A, b, L, u1, D, rcond)
    if not sol.met(b):
        msg = (f"task A q̈ = b cannot be met exactly (rank {sol.rank} of {A.shape[0]} rows): "
               f"least-squares residual ‖A q̈ − b‖ = {sol.residual:.3e}")
        if exact:
            raise InfeasibleTaskError(msg, sol.residual)
        warnings.warn(msg, TaskResidualWarning, stacklevel=2)
    return sol.u

"""Every error gaussqp raises, rooted at :class:`GaussQPError`.

Each exception names its culprit (robot, frame, task, input, metric) in its message so that a
user can act on it without reading a traceback into the library.
"""

from __future__ import annotations


class GaussQPError(Exception):
    """Base class of all gaussqp errors."""

    #: Simulated time [s] at which a simulation's controller or plant raised it (set by ``simulate``).
    t: float | None = None


class UnknownRobotError(GaussQPError, KeyError):
    """A robot name that is neither shipped, in example-robot-data, nor a URDF path."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class UnknownFrameError(GaussQPError, KeyError):
    """A frame (or joint) name the robot model does not have."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class UnknownEntryError(GaussQPError, KeyError):
    """A name a gaussqp mapping does not hold (a log entry)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class DefinitionError(GaussQPError, ValueError):
    """A bad argument to the API: wrong type, out-of-range value, an object used before it is bound."""


class ShapeError(DefinitionError):
    """An array whose shape does not fit the problem."""


class NonFiniteError(DefinitionError):
    """NaN or inf in a state, target or model quantity."""


class MetricError(DefinitionError):
    """A metric N that is not symmetric positive definite (or not the right size): a definition error."""


class ModelError(GaussQPError, ValueError):
    """The robot model yields an impossible quantity: an inertia matrix ``M`` (or a closure's
    ``J M⁻¹ Jᵀ``) that is not positive definite — a URDF with a massless or degenerate body."""


class PlantError(GaussQPError, RuntimeError):
    """The simulator's plant failed: its contact solver did not converge, or its state became
    non-finite (an unstable closed loop). ``t`` says when, in simulated time."""


class InfeasibleTaskError(GaussQPError):
    """The task cannot be met exactly (``A q̈ = b`` has no solution) and exactness was asked for.

    ``residual`` holds ``‖A q̈ − b‖`` of the least-squares answer.
    """

    def __init__(self, message: str, residual: float) -> None:
        super().__init__(message)
        self.residual = residual


class InfeasibleProblemError(GaussQPError):
    """The hard tasks cannot be met within the inequalities (or the solver gave up).

    ``violations`` lists, for the unbounded (closed-form) answer, each violated row:
    ``(label, value, lo, hi, tasks)`` with the names of the hard tasks that alone already
    violate it (empty when only all of them together do, or when the bounds contradict each
    other). ``status`` is what each backend said; ``problem`` the condensed QP that failed
    (:class:`gaussqp.qp.CondensedQP`), for inspection or another solver.
    """

    def __init__(self, message: str, violations: list, status: str = "", problem=None) -> None:
        super().__init__(message)
        self.violations = violations
        self.status = status
        self.problem = problem


class ScenarioError(DefinitionError):
    """A scenario file or command-line request that cannot be carried out (and, historically, a
    definition error; new code raises :class:`DefinitionError` for plain API misuse)."""


class StorageError(GaussQPError, OSError):
    """A file gaussqp was asked to write or read (a simulation's logs) that cannot be: the
    message names the file and what the system said."""


class SolverError(GaussQPError, RuntimeError):
    """A QP backend raised, exceeded its iteration limit, or returned an answer that violates the
    problem's rows; the message names the backend and, for a violated row, the row and by how much."""

"""The task interface and the attractor of eq. (9) shared by every task."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .. import kernels
from ..errors import DefinitionError, NonFiniteError, ShapeError
from ..linalg import as_real, as_scalar, as_vector
from ..robot import Robot, RobotState
from ..trajectories import Constant, Sample, Trajectory


@dataclass
class TaskEquation:
    """One task evaluated at one instant: ``A q̈ = b`` plus what to log."""

    A: np.ndarray
    b: np.ndarray
    position: np.ndarray  #: current task-space position x = f(q) (for logs and RMS)
    target: np.ndarray  #: desired position x_d(t)
    error: np.ndarray  #: task error used by the attractor (x_d − x, or the SO(3) log for rotations)
    velocity_target: np.ndarray | None = None  #: desired task velocity (A q̇ should equal it on the path)
    on_forces: bool = False  #: the rows act on the stacked contact forces ``f`` (``A f = b``), not on ``q̈``


def gain_matrix(gain, dim: int, name: str) -> np.ndarray:
    """A scalar, vector (diagonal) or ``dim × dim`` gain as a matrix: finite, real and positive
    semi-definite (its symmetric part), else a :class:`~gaussqp.DefinitionError` naming it."""
    if isinstance(gain, (bool, np.bool_, str)):
        raise DefinitionError(f"{name} must be a number, vector or matrix, got {gain!r}")
    g = as_real(gain, name)
    if g.ndim == 1 and g.size not in (1, dim):
        raise ShapeError(f"{name} must be a scalar, {dim}-vector or {dim}×{dim} matrix, got shape {g.shape}")
    if g.ndim == 0 or g.ndim == 1:
        g = np.diag(np.broadcast_to(g, (dim,)))
    if g.shape != (dim, dim):
        raise ShapeError(f"{name} must be a scalar, {dim}-vector or {dim}×{dim} matrix, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise NonFiniteError(f"{name} contains NaN or inf")
    if np.any(np.linalg.eigvalsh(0.5 * (g + g.T)) < -1e-12 * max(1.0, float(np.abs(g).max()))):
        raise DefinitionError(f"{name} must be positive semi-definite (no negative gain), got {gain}")
    return g


def named(name, default: str) -> str:
    """A task's (or contact's) ``name``: ``default`` for ``None``, else a non-empty string (a
    :class:`~gaussqp.DefinitionError` otherwise: names key the residuals and the logs)."""
    if name is None:
        return default
    if not isinstance(name, str) or not name:
        raise DefinitionError(f"a name must be a non-empty string (or None for {default!r}), got {name!r:.80}")
    return name


def frame_name(frame, what: str) -> str:
    """``frame`` checked to be a frame name (a string); resolved against the robot at bind time."""
    if not isinstance(frame, str) or not frame:
        raise DefinitionError(f"{what}: the frame must be a frame name (a string), got {frame!r:.80} "
                              f"({type(frame).__name__})")
    return frame


def as_trajectory(target, dim: int, name: str) -> Trajectory:
    """A :class:`Trajectory` of positions of size ``dim`` (a constant array is wrapped)."""
    if target is None:
        raise DefinitionError(f"task {name!r}: a target is a Trajectory or {dim} numbers, got None")
    try:
        traj = target if isinstance(target, Trajectory) else Constant(target)
    except (DefinitionError, NonFiniteError, ShapeError) as exc:  # (a NaN, an empty list …: said for this task)
        raise type(exc)(f"task {name!r}: {exc}") from None
    if not isinstance(traj.dim, (int, np.integer)) or traj.dim < 1:
        raise ShapeError(f"task {name!r}: its target has {traj.dim} entries; a task needs at least one")
    if traj.dim != dim:
        raise ShapeError(f"task {name!r}: target has dimension {traj.dim}, the task needs {dim}")
    return traj


def describe_nonfinite(task: Task, t: float) -> str:
    """Say which part of a task's target is NaN or inf at ``t`` (for error messages)."""
    parts = [p for p, x in zip(("position", "velocity", "acceleration"), getattr(task, "trajectory", lambda t: ())(t))
             if not np.all(np.isfinite(x))]
    where = f"its target {'/'.join(parts)} at t = {t:g}" if parts else f"its equation at t = {t:g} (state or gains)"
    return f"task {task.name!r}: NaN or inf in {where}"


class Task(ABC):
    """A task ``A q̈ = b`` made an attractor (eq. 9): ``ẍ* = ẍ_d + K_D (ẋ_d − ẋ) + K_P (x_d − x)``.

    Subclasses implement :meth:`bind` (check names against the robot) and :meth:`evaluate`.
    ``kd`` defaults to critical damping ``2 √K_P``. ``weight=None`` makes the task hard (met
    exactly); a positive weight makes it soft (``w ‖A q̈ − b‖²`` in the QP's objective).
    ``priority=k`` (an integer ≥ 0, 0 first) puts it at level ``k`` of a strict hierarchy, where
    ``weight`` (default 1) weighs it against the other tasks of its level
    (:mod:`gaussqp.hierarchy`).
    """

    dim: int
    unit = "task units"  #: of the logged position and error (for printed numbers)

    def __init__(self, name: str, dim: int, kp, kd=None, weight: float | None = None,
                 priority: int | None = None, *, gain_names: tuple[str, str] = ("kp", "kd")) -> None:
        if not isinstance(name, str) or not name:
            raise DefinitionError(f"a task name must be a non-empty string, got {name!r}")
        self.name = name
        self.dim = dim
        self.set_weight(weight)
        self.set_priority(priority)
        self.Kp = gain_matrix(kp, dim, f"task {name!r} {gain_names[0]}")
        self.Kd = gain_matrix(2.0 * np.sqrt(np.diag(self.Kp)) if kd is None else kd, dim,
                              f"task {name!r} {gain_names[1]}")
        self._no_drift = np.zeros(dim)

    def attractor(self, sample: Sample, error: np.ndarray, velocity: np.ndarray,
                  drift: np.ndarray | None = None) -> np.ndarray:
        """The task's ``b``: ``ẍ_d + K_D (ẋ_d − ẋ) + K_P e − J̇ q̇`` (eq. 9 with ``e = x_d − x``, and
        eq. 28's drift; ``drift=None``: none) — one compiled call (:func:`gaussqp.kernels.attractor`)."""
        drift = self._no_drift if drift is None else drift
        try:
            b = kernels.attractor(sample.acc, sample.vel, error, self.Kp, self.Kd, velocity, drift)
            if b.size == self.dim:
                return b
        except TypeError:  # not float64 vectors (a user trajectory's lists or integers): converted below
            pass
        # the slow path, only for inputs the kernel refused: each converted and sized, or named in a ShapeError
        vectors = [as_vector(x, self.dim, f"task {self.name!r}: {what}") for what, x in
                   (("target acceleration", sample.acc), ("target velocity", sample.vel), ("error", error),
                    ("velocity", velocity), ("drift", drift))]
        return kernels.attractor(*vectors[:3], self.Kp, self.Kd, *vectors[3:])

    def set_target(self, target) -> None:
        """A new target from the next tick on: a :class:`~gaussqp.Trajectory` or a constant value of
        the task's size (checked now: a :class:`~gaussqp.ShapeError` naming the task). Here, for
        the tasks that follow a trajectory ``self.trajectory``; tasks with another kind of target
        (a rotation, a configuration, a reference wrench) override it."""
        current = getattr(self, "trajectory", None)
        if not isinstance(current, Trajectory):
            raise DefinitionError(f"task {self.name!r} ({type(self).__name__}) has no target to set")
        self.trajectory: Trajectory = as_trajectory(target, current.dim, self.name)

    def set_weight(self, weight: float | None) -> None:
        """``None``: hard (met exactly); a positive weight: soft (``w ‖A q̈ − b‖²``), or its weight
        within its level. Checked now; the controller rebuilds its stack at the next tick (and
        refuses one that no longer holds together: a soft task without a level among levels)."""
        self.weight = None if weight is None else as_scalar(weight, f"task {self.name!r}: weight (None = hard)",
                                                            lo=0.0, lo_open=True)

    def set_priority(self, priority: int | None) -> None:
        """``None`` or the level ``k ≥ 0`` of a strict hierarchy (0 first). Checked now; the
        controller rebuilds its levels at the next tick."""
        if priority is not None and (isinstance(priority, bool) or not isinstance(priority, (int, np.integer))
                                     or priority < 0):
            raise DefinitionError(f"task {self.name!r}: priority must be None or an integer level >= 0, "
                                  f"got {priority!r}")
        self.priority = None if priority is None else int(priority)

    def set_gains(self, kp, kd=None) -> None:
        """New gains from the next tick on: ``kp`` and ``kd`` as the constructor takes them (a number,
        one per row, or a matrix; ``kd=None``: critical damping ``2 √K_P``), checked now."""
        Kp = gain_matrix(kp, self.dim, f"task {self.name!r} kp")
        self.Kd = gain_matrix(2.0 * np.sqrt(np.diag(Kp)) if kd is None else kd, self.dim, f"task {self.name!r} kd")
        self.Kp = Kp

    @property
    def hard(self) -> bool:
        """Met exactly, above every priority level (no weight, no priority)."""
        return self.weight is None and self.priority is None

    def bind(self, robot: Robot) -> None:
        """Resolve names against ``robot`` once, before the first tick; raise a
        :class:`~gaussqp.GaussQPError` naming what is missing (:class:`~gaussqp.UnknownFrameError`
        with the closest frame names, :class:`~gaussqp.ShapeError` for a target of the wrong size)."""

    @abstractmethod
    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """The task at ``state`` (after :meth:`Robot.update`) and time ``t`` [s].

        Returns a :class:`TaskEquation`: ``A`` of shape ``dim × nv`` (``dim × n_forces`` with
        ``on_forces``), ``b`` of size ``dim`` in the task's units per s² (world axes for
        Cartesian tasks, eq. 9 with the drift ``J̇ q̇`` subtracted), the position, target and
        error logged for the RMS. Must not modify ``state``; may raise a
        :class:`~gaussqp.GaussQPError` (never return NaN: the controller checks ``b``)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

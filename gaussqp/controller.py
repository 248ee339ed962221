"""The controller: robot state → tasks → Theorem 3 → a :class:`Command`, once per tick."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .closed_form import solve as theorem3
from .errors import InfeasibleTaskError, NonFiniteError, ScenarioError
from .joint_laws import JointLaw
from .linalg import RCOND, all_finite, as_vector
from .metrics import MetricLike, as_metric
from .robot import Robot
from .tasks import Task, TaskEquation
from .tasks.base import describe_nonfinite


@dataclass
class Command:
    """What one control tick produced."""

    u: np.ndarray  #: actuator command (size nu)
    qdd: np.ndarray  #: accelerations the controller's model predicts, M⁻¹ (D u + F)
    residuals: dict[str, float]  #: ‖A_i q̈ − b_i‖ per task
    equations: list[TaskEquation] = field(repr=False)  #: the evaluated tasks (positions, targets)
    rank: int  #: numerical rank of the stacked A M⁻¹ D L
    time_s: float  #: wall time of :meth:`Controller.compute`


class Controller:
    """``u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))`` for a stack of tasks (Theorem 3).

    Parameters
    ----------
    robot: the controller's model of the robot (may be :meth:`Robot.perturbed`).
    tasks: tasks whose rows are stacked into one ``A q̈ = b`` (all met exactly when consistent).
    metric: ``"M^-2"``, ``"M^-1"``, ``"I"``, ``"torque-limited"``, an SPD array or a callable.
    joint_law: ``u1`` as a :class:`JointLaw` (e.g. ``RestPosture() + GravityCompensation()``);
        ``None`` means ``u1 = 0`` (bare Theorem 1).
    exact: raise :class:`InfeasibleTaskError` when the stacked task can only be met in the
        least-squares sense, instead of returning that answer with its residuals.
    rcond: pseudo-inverse cut-off (relative to the largest singular value).
    """

    def __init__(self, robot: Robot, tasks: list[Task] | Task, metric: MetricLike = "M^-1",
                 joint_law: JointLaw | None = None, *, exact: bool = False, rcond: float = RCOND) -> None:
        self.robot = robot
        self.tasks = [tasks] if isinstance(tasks, Task) else list(tasks)
        if not self.tasks:
            raise ScenarioError("a controller needs at least one task")
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise ScenarioError(f"task names must be unique, got {names}")
        for task in self.tasks:
            task.bind(robot)
        self.metric = as_metric(metric, robot)
        self.joint_law = joint_law
        if joint_law is not None:
            joint_law.bind(robot)
        self.exact = exact
        self.rcond = rcond
        self._D = None if robot.fully_actuated else robot.D

    def compute(self, q, v, t: float) -> Command:
        """The command for state ``(q, v)`` at time ``t``; never NaN (raises a GaussQPError instead)."""
        start = time.perf_counter()
        robot = self.robot
        q = as_vector(q, robot.nq, "q")
        v = as_vector(v, robot.nv, "v")
        state = robot.update(q, v)
        eqs = [task.evaluate(state, t) for task in self.tasks]
        A = eqs[0].A if len(eqs) == 1 else np.vstack([e.A for e in eqs])
        b = eqs[0].b if len(eqs) == 1 else np.concatenate([e.b for e in eqs])
        if not all_finite(b):
            bad = next(task for task, e in zip(self.tasks, eqs) if not all_finite(e.b))
            raise NonFiniteError(describe_nonfinite(bad, t))
        u1 = None
        if self.joint_law is not None:
            tau1 = self.joint_law.torque(state)
            u1 = tau1 if self._D is None else robot.D_pinv @ tau1
        sol = theorem3(state.M_solver, -state.h, A, b, self.metric.factor(state), u1, self._D, self.rcond)
        residuals = self._split_residual(sol.task_error, eqs)
        if not all_finite(sol.u):
            raise NonFiniteError(f"controller produced non-finite torques at t = {t:g} (q = {q}, v = {v})")
        if self.exact and not sol.met(b):
            worst = max(residuals, key=residuals.get)
            raise InfeasibleTaskError(
                f"tasks cannot all be met at t = {t:g}: rank {sol.rank} for {b.size} rows; "
                f"largest residual in task {worst!r}: {residuals[worst]:.3e}", sol.residual)
        return Command(sol.u, sol.qdd, residuals, eqs, sol.rank, time.perf_counter() - start)

    def _split_residual(self, error: np.ndarray, eqs: list[TaskEquation]) -> dict[str, float]:
        """``‖A_i q̈ − b_i‖`` per task from the stacked task error ``A q̈ − b``."""
        out, row = {}, 0
        for task, e in zip(self.tasks, eqs):
            part = error[row:row + e.b.size]
            out[task.name] = math.sqrt(float(part @ part))
            row += e.b.size
        return out

    def __repr__(self) -> str:
        return f"Controller({self.robot.name!r}, tasks={[t.name for t in self.tasks]}, metric={self.metric.name!r})"

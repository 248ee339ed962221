"""The controller: robot state → tasks → one problem → one solver → a :class:`Command`, per tick."""

from __future__ import annotations

import difflib
import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import hierarchy, solvers
from . import qp as qpmod
from .closed_form import RESIDUAL_TOL, TaskResidualWarning
from .closed_form import solve as theorem3
from .constraints import Constraint, Rows
from .contacts import Contact, SoleContact, SurfaceContact
from .errors import (
    DefinitionError,
    InfeasibleProblemError,
    InfeasibleTaskError,
    NonFiniteError,
    SolverError,
)
from .joint_laws import JointLaw
from .linalg import RCOND, all_finite, as_rcond, as_scalar, as_vector
from .metrics import MetricLike, as_metric
from .robot import Robot, RobotState
from .stack import ContactSet, to_actuators
from .tasks import Task, TaskEquation
from .tasks.base import describe_nonfinite

SOLVERS = ("auto", "closed-form")
#: Size of the inequality rows' terms (their value at ``z = 0``, in the rows' units) beyond which an
#: infeasible problem is reported as out of the numerical envelope (rounding of 1e-16 of them
#: reaches the answer check's slack).
ENVELOPE_TERMS = 1e8
_NO_FORCES = np.zeros(0)


def _instances(items, kind: type | tuple[type, ...], what: str, expected: str) -> list:
    """``items`` as a list of ``kind`` instances, or :class:`DefinitionError` naming the misfit."""
    if items is None or isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
        raise DefinitionError(f"{what} must be {expected}, got {items!r:.80}")
    out = list(items)
    for i, item in enumerate(out):
        if not isinstance(item, kind):
            kinds = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
            raise DefinitionError(f"{what}[{i}] must be a {kinds}, got {item!r:.80} ({type(item).__name__})")
    return out
ON_INFEASIBLE = ("raise", "relax")


def _structure(robot: Robot) -> tuple:
    """What a bound task, constraint, contact or joint law depends on: the model's joints and frames."""
    model = robot.model
    return (model.nq, model.nv, model.njoints, model.nframes, robot.nu, tuple(model.names))


def claim(robot: Robot, items: list, mark: bool = False) -> None:
    """A :class:`DefinitionError` naming the item and both robots if one of ``items`` is bound to a
    robot of another structure (its frame indices and sizes belong to that one; ``robot``'s
    perturbed copies share its structure); with ``mark``, record them as bound to ``robot``."""
    key = _structure(robot)
    for item in items:
        mine = getattr(item, "_gaussqp_bound", None)
        if mine is not None and mine[0] != key:
            raise DefinitionError(f"{item!r} is already bound to robot {mine[1]!r} (a controller of it holds its frame "
                                  f"indices and sizes); make a new one for robot {robot.name!r}")
    for item in items if mark else ():
        try:
            item._gaussqp_bound = (key, robot.name)
        except AttributeError:  # (a user class with __slots__: not tracked)
            pass


#: A prioritised stack's default continuity bound [N·m/s] (:attr:`SolverOptions.torque_rate`):
#: 1.5 N·m per 1 ms tick — libfranka rejects more than 1000 N·m/s on a Panda; a humanoid's
#: contact transfers need more than that (docs/design.md, "Continuity").
TORQUE_RATE = 1500.0
#: The priorities of the levels the controller adds in front of a user's: the hard tasks turned
#: soft by ``on_infeasible="relax"``, then the continuity rows (:attr:`SolverOptions.torque_rate`).
RELAX_LEVEL, RATE_LEVEL = -2, -1
#: The loosest :attr:`SolverOptions.feasibility_tol` accepted (relative to ``1 + |row|``).
MAX_FEASIBILITY_TOL = 1e-3


@dataclass(frozen=True)
class SolverOptions:
    """What a controller's solves may spend, how exact they must be and how it relaxes, checked
    when made (defaults: the library's values):

    ``time_budget_s`` — wall-clock seconds every backend call of one tick's solve shares,
    fallback included (a call after it is spent is not made; :func:`gaussqp.solvers.budget`);
    ``relax_weight`` — the weight hard tasks get when ``on_infeasible="relax"`` turns them soft;
    ``feasibility_tol`` — how far (relative, :func:`gaussqp.qp.row_tolerance`) an answer's rows
    may leave their bounds and the hard rows their targets and still count as an answer, and
    within which a row counts as :attr:`Command.active` (at most :data:`MAX_FEASIBILITY_TOL`: an
    answer past a torque bound by more would reach the motors);
    ``backend_settings`` — per backend name (``"daqp-native"``, ``"proxsuite"``, ``"osqp"``, …),
    keyword settings over :data:`gaussqp.solvers.SETTINGS` (tolerances, iteration and time caps),
    e.g. ``{"osqp": {"eps_abs": 1e-8}}``; DAQP's and proxsuite's names are checked;
    ``hierarchy`` — how a prioritised stack is solved: ``"active-set"`` (our own, warm-started,
    :mod:`gaussqp.active_set`) or ``"daqp"`` (DAQP's hierarchical mode, to compare);
    ``max_iter`` — active-set iterations per priority level before it returns its last feasible
    iterate, reported as ``"iteration cap"`` (:attr:`gaussqp.hierarchy.LevelReport.status`);
    ``torque_rate`` — a prioritised stack's continuity [N·m/s, N/s for linear actuators]: each
    command stays within ``torque_rate · dt`` of the last one sent, as a level of its own right
    below the hard rows (it yields only to them; its violation and rows are on
    :attr:`Command.levels`, priority :data:`RATE_LEVEL`) — a strict hierarchy's answer jumps where
    a level's optimal set changes shape (docs/design.md, "Continuity"); ``None``: off."""

    time_budget_s: float = solvers.SOLVE_BUDGET_S
    relax_weight: float = qpmod.RELAX_WEIGHT
    feasibility_tol: float = qpmod.FEASIBILITY_TOL
    backend_settings: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    max_iter: int = hierarchy.MAX_ITER
    hierarchy: str = "active-set"
    torque_rate: float | None = TORQUE_RATE

    def __post_init__(self) -> None:
        if self.torque_rate is not None:
            as_scalar(self.torque_rate, "SolverOptions: torque_rate [N·m/s]", lo=0.0, lo_open=True)
        if self.hierarchy not in hierarchy.METHODS:
            raise DefinitionError(f"SolverOptions: hierarchy must be one of {list(hierarchy.METHODS)}, got "
                                  f"{self.hierarchy!r:.80}")
        if isinstance(self.max_iter, (bool, np.bool_)) or not isinstance(self.max_iter, (int, np.integer)) \
                or not 1 <= self.max_iter <= 100_000:
            raise DefinitionError(f"SolverOptions: max_iter must be an integer from 1 to 100000, got {self.max_iter!r:.80}")
        as_scalar(self.time_budget_s, "SolverOptions: time_budget_s [s]", lo=0.0, lo_open=True)
        as_scalar(self.relax_weight, "SolverOptions: relax_weight", lo=0.0, lo_open=True)
        as_scalar(self.feasibility_tol, "SolverOptions: feasibility_tol", lo=0.0, lo_open=True, hi=MAX_FEASIBILITY_TOL)
        if not isinstance(self.backend_settings, Mapping):
            raise DefinitionError("SolverOptions: backend_settings must map a backend name to its settings, got "
                                  f"{self.backend_settings!r:.80}")
        known = solvers.available()
        for name, settings in self.backend_settings.items():
            if name not in known:
                raise DefinitionError(f"SolverOptions: backend_settings names {name!r}, not a backend; "
                                      f"choose among {known}")
            solvers.check_settings(name, settings)


@dataclass
class Command:
    """What one control tick produced."""

    u: np.ndarray  #: actuator command (size nu)
    qdd: np.ndarray  #: accelerations the controller's model predicts, M⁻¹ (D u + F)
    residuals: dict[str, float]  #: ‖A_i q̈ − b_i‖ per task (hard and soft)
    equations: list[TaskEquation] = field(repr=False)  #: the evaluated tasks (positions, targets)
    rank: int  #: numerical rank of the hard stack's A M⁻¹ D L (0 when it went through a QP)
    time_s: float  #: wall time of :meth:`Controller.compute`
    path: str = "closed-form"  #: "closed-form" or the QP backend that produced u
    iterations: int | None = None  #: QP iterations, where the backend reports them
    relaxed: bool = False  #: hard tasks were turned into heavily weighted soft ones
    constraint_forces: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: predicted closure forces
    #: one report per priority level (residual, rank, working set, warm start, stationarity,
    #: status; :class:`gaussqp.hierarchy.LevelReport`) — empty without priorities
    levels: list[hierarchy.LevelReport] = field(default_factory=list)
    #: ``‖J_c q̈ − γ‖`` per loop closure and contact (by name) at the answer: zero within rounding,
    #: unless their rows are dependent and ask for what no acceleration gives (a singular
    #: configuration: a stretched leg, a loop at a dead point) — then the least-squares answer is
    #: returned with its residual here, or :class:`~gaussqp.InfeasibleTaskError` raised with ``exact=True``
    closure_residuals: dict[str, float] = field(default_factory=dict)
    #: the tick's inequality rows, read by :attr:`active` when asked (not on the tick's clock)
    rows: list[Rows] = field(default_factory=list, repr=False)
    #: the condensed problem's variable at the answer — for :meth:`Controller.problem`'s matrices at
    #: the same state and time (``problem.answer(z)`` gives ``u`` and ``q̈`` back; after a relax, the
    #: relaxed problem's); ``None`` where Theorem 3 answered without the condensed problem
    z: np.ndarray | None = None
    #: wall time of the tick's stages [s]: ``update`` (Pinocchio's reads), ``tasks`` (their
    #: equations, the metric, the rows), ``solve`` (closed form or QP, the check, the command)
    stage_times: dict[str, float] = field(default_factory=dict)
    #: the tick's closures and contacts with their offsets in ``constraint_forces``, read by
    #: :attr:`wrenches` when asked (:meth:`gaussqp.stack.ContactSet.layout`)
    layout: list = field(default_factory=list, repr=False)
    #: each sole contact's frame origin (world) at the tick, where its wrench's torque is taken
    origins: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    #: the backend's multipliers of all the tick's inequality rows (stacked as :attr:`rows`; the
    #: convention of :attr:`gaussqp.solvers.BackendResult.duals`), read by :attr:`multipliers`
    duals: np.ndarray | None = field(default=None, repr=False)
    #: the tolerance the answer was checked to (:attr:`SolverOptions.feasibility_tol`)
    feasibility_tol: float = field(default=qpmod.FEASIBILITY_TOL, repr=False)

    @property
    def wrenches(self) -> dict[str, np.ndarray]:
        """Each contact's (and loop closure's) wrench on the robot at the answer, by name: world
        axes, force first, about the contact frame's origin (6; a point contact's torque is zero)."""
        f = self.constraint_forces
        return {item.name: item.wrench(f[offset:offset + item.n_forces]) for item, offset in self.layout
                if f.size >= offset + item.n_forces}

    @property
    def active(self) -> list[str]:
        """The inequality rows that hold with equality at the answer, by label and side
        (``"actuator 'leg_left_4_joint' [N·m] max"``, ``"friction of contact 'left' (μ = 0.3) #2 max"``;
        :func:`gaussqp.qp.active_rows`, worked out when read) — empty when none is."""
        return qpmod.active_rows(self.rows, self.qdd, self.u, self.constraint_forces, self.feasibility_tol)

    @property
    def multipliers(self) -> dict[str, float]:
        """The multiplier of each :attr:`active` row, by the same label, where the backend that
        answered gives them (DAQP, proxsuite, the qpsolvers backends; empty after the closed form,
        which has no active row, and after a prioritised stack's solve, whose levels each solve
        their own problem). ``μ`` is the KKT multiplier of the condensed QP, ``P z + c + Eᵀν + Gᵀμ = 0``:
        the rate at which the tick's optimal cost — the effort ``(u − u1)ᵀ N (u − u1)`` plus the
        weighted soft tasks — falls per unit (the row's own unit) the bound is moved outward;
        positive at a ``max``, negative at a ``min``."""
        if self.duals is None:
            return {}
        return {label: float(self.duals[i])
                for i, label in qpmod.indexed_active_rows(self.rows, self.qdd, self.u, self.constraint_forces,
                                                          self.feasibility_tol)}

    def cop(self, name: str) -> np.ndarray:
        """The centre of pressure of sole contact ``name`` (world coordinates): the point of its
        surface about which the wrench has no tangential torque, ``p + n × τ / (n · f)`` (``p`` the
        sole frame's origin on the surface, ``n`` its normal, ``(f, τ)`` :meth:`wrench`)."""
        w = self.wrench(name)
        item = next(item for item, _ in self.layout if item.name == name)
        if not isinstance(item, SoleContact):
            raise DefinitionError(f"contact {name!r} is not a sole: a centre of pressure needs a surface contact")
        n = item.normal
        fn = float(n @ w[:3])
        if fn <= 0.0:
            raise DefinitionError(f"sole {name!r} carries no normal force at this tick: it has no centre of pressure")
        return self.origins[name] + np.cross(n, w[3:]) / fn

    def wrench(self, name: str, axes: str = "world") -> np.ndarray:
        """:attr:`wrenches` ``[name]`` (``axes="world"``), or the same wrench in the contact's own
        axes (``axes="contact"``: ``(t1, t2, n)``, the axes its cone is written in — the force
        then torque ``λ`` the problem solved for; a loop closure's axes are the world's). A
        :class:`~gaussqp.DefinitionError` listing the names for an unknown one."""
        if axes not in ("world", "contact"):
            raise DefinitionError(f"axes must be 'world' or 'contact', got {axes!r:.80}")
        wrenches = self.wrenches
        if name not in wrenches:
            raise DefinitionError(f"no contact or closure {name!r} at this tick; there are {sorted(wrenches)}")
        w = wrenches[name]
        if axes == "world":
            return w
        R = next(getattr(item, "axes", np.eye(3)) for item, _ in self.layout if item.name == name)
        return np.concatenate([R.T @ w[:3], R.T @ w[3:]])


class Controller:
    """Least motor effort under a metric ``N`` subject to the tasks (Theorem 3, or its QP).

    Without inequalities or soft tasks, ``u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))``.
    With them, the same problem as a QP (:mod:`gaussqp.qp`).

    Parameters
    ----------
    robot: the controller's model of the robot (may be :meth:`Robot.perturbed`; a floating base).
    tasks: hard tasks (no weight, no priority) are met exactly; soft ones add ``w ‖A q̈ − b‖²``;
        tasks with ``priority=k`` form a strict hierarchy (:mod:`gaussqp.hierarchy`): level ``k``
        is optimised among the optima of the levels above, the effort ``(u − u1)ᵀN(u − u1)`` last.
    metric: ``"M^-2"``, ``"M^-1"``, ``"I"``, ``"torque-limited"``, an SPD array or a callable.
    joint_law: ``u1`` as a :class:`JointLaw` (e.g. ``RestPosture() + GravityCompensation()``);
        ``None`` means ``u1 = 0`` (bare Theorem 1).
    constraints: inequalities (:mod:`gaussqp.constraints`), e.g. ``[TorqueBounds()]``; hard,
        or at a priority level (``TorqueBounds().at_level(k)``).
    solver: ``"auto"`` (closed form first; if it violates an inequality, the QP with
        ``qp_backend``; the default, daqp-native, is not warm-started), ``"closed-form"`` (refuses inequalities), or a backend
        name (``"daqp"``, ``"quadprog"``, ``"proxqp"``, ``"osqp"``, ``"clarabel"`` through
        qpsolvers; ``"proxsuite"`` native and warm-started; ``"daqp-native"``), which always
        solves the QP. ``qp_backend`` is the one ``"auto"`` falls back to. A prioritised stack
        goes to gaussqp's own hierarchical active-set solver (:class:`gaussqp.hierarchy.Hierarchy`,
        warm-started; :attr:`SolverOptions.hierarchy` chooses another), whatever ``solver`` says;
        each level is reported on :attr:`Command.levels`. Every answer is checked
        (:func:`gaussqp.qp.rejection`); a failed weighted one goes to a fallback backend
        (quadprog; DAQP for quadprog).
    on_infeasible: ``"raise"`` an :class:`~gaussqp.InfeasibleProblemError` naming the
        conflicting tasks and bounds, or ``"relax"`` the hard tasks into soft ones of weight
        ``options.relax_weight`` (:class:`SolverOptions`; into a first level of a prioritised stack) and return
        the best bounded answer with its residuals.
    contacts: contacts whose forces are unknowns of the problem: a foot flat on the ground
        (:class:`~gaussqp.contacts.SoleContact`, in its wrench cone), a point in a friction
        pyramid (:class:`~gaussqp.contacts.PointContact`), a hand on a wall
        (:class:`~gaussqp.contacts.SurfaceContact`; with :class:`~gaussqp.tasks.ContactForceTask`,
        hybrid force/position control). Made and broken at run time by :meth:`add_contact` and
        :meth:`remove_contact`.
    force_frame: the frame whose measured contact force ``F_C`` (the force the robot exerts, world
        axes) is passed to :meth:`compute`: the dynamics become eq. (32),
        ``M q̈ = D u − h − Jᵀ F_C``, and impedance tasks read it.
    exact: raise :class:`InfeasibleTaskError` when the hard stack can only be met in the
        least-squares sense, instead of returning that answer with its residuals.
    rcond: pseudo-inverse cut-off, relative to ``max(σ_max, the matrix's size without
        cancellation)`` (:data:`gaussqp.linalg.RCOND`).
    options: :class:`SolverOptions` (the solve's time budget, the relax weight); settable between
        ticks through :attr:`options`.
    """

    def __init__(self, robot: Robot, tasks: list[Task] | Task, metric: MetricLike = "M^-1",
                 joint_law: JointLaw | None = None, *, constraints: Sequence[Constraint] | None = None,
                 solver: str = "auto", qp_backend: str = "daqp-native", on_infeasible: str = "raise",
                 contacts: Sequence[Contact | SurfaceContact] | None = None, force_frame: str | None = None,
                 exact: bool = False, rcond: float = RCOND, options: SolverOptions | None = None) -> None:
        if not isinstance(robot, Robot):
            raise DefinitionError(f"robot must be a gaussqp.Robot (load_robot(...)), got {type(robot).__name__}")
        self.robot = robot
        self.tasks = _instances([tasks] if isinstance(tasks, Task) else tasks, Task, "tasks",
                                "a Task (e.g. FramePositionTask) or a list of them")
        if not self.tasks:
            raise DefinitionError("a controller needs at least one task")
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise DefinitionError(f"task names must be unique, got {names}")
        if joint_law is not None and not isinstance(joint_law, JointLaw):
            raise DefinitionError(f"joint_law must be a gaussqp.JointLaw (e.g. GravityCompensation()) or None, "
                                  f"got {type(joint_law).__name__}; wrap a function in a JointLaw subclass")
        self.constraints = _instances([] if constraints is None else constraints, Constraint, "constraints",
                                      "a list of Constraint")
        contacts = _instances([] if contacts is None else contacts, (Contact, SurfaceContact), "contacts",
                              "a list of contacts (SoleContact, PointContact, SurfaceContact)")
        # each holds its robot's frame indices and sizes once bound: one bound to another robot is
        # refused before anything is bound here (rebinding it would change the other controller)
        claim(robot, self.tasks + ([] if joint_law is None else [joint_law]) + self.constraints + contacts)
        for task in self.tasks:
            task.bind(robot)
        self.metric = as_metric(metric, robot)
        self.joint_law = joint_law
        if joint_law is not None:
            joint_law.bind(robot)
        for con in self.constraints:
            con.bind(robot)
        for what, value in (("solver", solver), ("qp_backend", qp_backend), ("on_infeasible", on_infeasible)):
            if not isinstance(value, str):
                raise DefinitionError(f"{what} must be a name (a string), got {value!r:.80} ({type(value).__name__})")
        if not isinstance(exact, (bool, np.bool_)):
            raise DefinitionError(f"exact must be True or False, got {exact!r:.80}")
        if force_frame is not None and not isinstance(force_frame, str):
            raise DefinitionError(f"force_frame must be a frame name or None, got {force_frame!r:.80}")
        if solver == "closed-form" and self.constraints:
            raise DefinitionError("solver='closed-form' cannot honour inequalities "
                                f"({[c.name for c in self.constraints]}); use solver='auto' or a QP backend")
        if on_infeasible not in ON_INFEASIBLE:
            raise DefinitionError(f"on_infeasible must be one of {ON_INFEASIBLE}, got {on_infeasible!r}")
        self.solver, self.on_infeasible = solver, on_infeasible
        solvers.check_name(solver, SOLVERS)
        if solver == "auto":
            solvers.check_name(qp_backend, ())
        #: the QP backend's name (None: Theorem 3 only); the backends are made with the options
        self._backend_name = None if solver == "closed-form" else (qp_backend if solver == "auto" else solver)
        #: Equalities with reaction forces — the robot's loop closures, then the contacts; their
        #: forces are eliminated from the problem (qp.build) and stacked in this order.
        self.contacts = ContactSet(robot, contacts)
        claim(robot, self.tasks + ([] if joint_law is None else [joint_law]) + self.constraints + contacts, mark=True)
        for task in self.tasks:
            target = getattr(task, "contact", None)
            if target is not None and not any(c is target for c in self.contacts.contacts):
                raise DefinitionError(f"task {task.name!r}: its contact {target.name!r} is not in contacts=")
        #: constraints placed at a priority level (their violation minimised there), apart from the hard ones
        self._level_constraints = [c for c in self.constraints if c.priority is not None]
        self.constraints = [c for c in self.constraints if c.priority is None]
        if solver == "closed-form" and self.contacts.contacts:
            raise DefinitionError(f"solver='closed-form' cannot honour the contacts' friction cones and normal-force "
                                  f"bounds ({[c.name for c in self.contacts.contacts]}): its answer would be returned "
                                  "with forces outside them; use solver='auto' or a QP backend")
        self._closed_form_first = solver in SOLVERS
        self._stack()
        self._bound_active = False  # "auto": an inequality was active at the last QP answer
        self._last_t: float | None = None  # time of the last compute()
        self._sent: tuple[float, np.ndarray] | None = None  # (t, u) of the last command
        self._rate_labels: list[str] | None = None
        self.exact = bool(exact)
        self.rcond = as_rcond(rcond)
        self.options = SolverOptions() if options is None else options
        self._D = None if robot.fully_actuated else robot.D
        self.force_frame = force_frame
        self._force_fid = None if force_frame is None else robot.frame_id(force_frame)

    def compute(self, q, v, t: float, external_force=None) -> Command:
        """The command for state ``(q, v)`` at time ``t``; never NaN (raises a GaussQPError instead).

        ``external_force``: the measured contact force the robot exerts (3, world axes); it enters
        the dynamics (eq. 32) at ``force_frame`` when one is set — not with ``contacts``, whose
        forces are unknowns of the problem instead.
        """
        start = time.perf_counter()
        robot = self.robot
        if type(t) is not float or not math.isfinite(t):
            t = as_scalar(t, "t")
        self._last_t = t  # (a contact made or broken before it would skip its ramp)
        if self._signature != [(task.name, task.weight, task.priority) for task in self.tasks]:
            self._stack()  # a task added or removed, or its weight or priority changed, since the last tick
        q = robot.configuration(q)
        v = as_vector(v, robot.nv, "v")
        state = robot.update(q, v)
        read = time.perf_counter()
        closures, force_rows, activities = self.contacts.equations(state, t)
        if external_force is not None:  # the sensor: logged by force tasks, used in eq. (32) with force_frame
            state.external_force = as_vector(external_force, 3, "external_force")
            if self._force_fid is not None:
                state.tau_ext = robot.frame_jacobian(self._force_fid)[:3].T @ state.external_force
        eqs = [task.evaluate(state, t) for task in self.tasks]
        u1 = None if self.joint_law is None else self._u1(state, closures, activities)
        L = self.metric.factor(state)
        rows = [con.rows(state) for con in self.constraints] + force_rows
        posed = time.perf_counter()
        cmd = self._answer(state, eqs, L, u1, rows, closures, t, start)
        cmd.rows, cmd.layout = rows, self.contacts.layout(state)
        cmd.origins = {item.name: robot.frame_placement(item._fid).translation.copy()
                       for item, _ in cmd.layout if isinstance(item, SoleContact)}
        cmd.stage_times = {"update": read - start, "tasks": posed - read, "solve": time.perf_counter() - posed}
        self._sent = (t, cmd.u.copy())  # (the continuity rows of the next tick start from it)
        return cmd

    def _answer(self, state, eqs, L, u1, rows, closures, t: float, start: float) -> Command:
        """Theorem 3 where it is the answer (no contacts, no bound binding), else the QP."""
        # "auto" tries the closed form first, except right after a tick whose QP answer had an
        # active inequality: bounds bind on streaks of ticks, and the answer is the same either way.
        if self._theorem3 and not self._bound_active and not self.contacts.contacts:
            A = eqs[0].A if len(eqs) == 1 else np.vstack([e.A for e in eqs])
            b = eqs[0].b if len(eqs) == 1 else np.concatenate([e.b for e in eqs])
            try:  # the kernel checks its answer finite: a NaN anywhere upstream surfaces here
                sol = theorem3(state.M_solver, state.F, A, b, L, u1, self._D, self.rcond)
            except NonFiniteError:
                self._check_inputs(eqs, u1, t)
                raise
            if not rows or qpmod.satisfies(rows, sol.qdd, sol.u, tol=self._options.feasibility_tol):
                residuals = ({self.tasks[0].name: sol.residual} if len(eqs) == 1
                             else self._split_residual(sol.task_error, eqs))
                self._check_exact(eqs, residuals, sol.rank, t)
                return Command(sol.u, sol.qdd, residuals, eqs, sol.rank, time.perf_counter() - start,
                               feasibility_tol=self._options.feasibility_tol)
            return self._solve_qp(state, eqs, L, u1, rows, closures, t, start, closed_form_tried=True)
        self._check_inputs(eqs, u1, t)
        return self._solve_qp(state, eqs, L, u1, rows, closures, t, start)

    def problem(self, q, v, t: float) -> qpmod.CondensedQP:
        """The tick's condensed problem at ``(q, v, t)`` without solving it — its matrices
        (``P, c, E, e, G, lo, hi``, ``levels``), the maps back to ``(u, q̈, f)`` and the labelled
        rows — for inspection or another solver (:meth:`qp.CondensedQP.answer` reads a ``z``)."""
        q = self.robot.configuration(q)
        state = self.robot.update(q, as_vector(v, self.robot.nv, "v"))
        t = as_scalar(t, "t")
        closures, force_rows, activities = self.contacts.equations(state, t, commit=False)  # (the set unchanged)
        eqs = [task.evaluate(state, t) for task in self.tasks]
        u1 = None if self.joint_law is None else self._u1(state, closures, activities)
        rows = [con.rows(state) for con in self.constraints] + force_rows
        return self._build(state, eqs, self.metric.factor(state), u1, rows, closures, t=t)

    def _stack(self) -> None:
        """The stack's structure from its tasks' weights and priorities: which tasks are hard, the
        levels, whether Theorem 3 alone can answer (whenever no contact is in the set, checked per
        tick). Rebuilt at the next tick after a task's ``set_weight`` / ``set_priority``."""
        self._signature = [(t.name, t.weight, t.priority) for t in self.tasks]
        self._hard = [t.hard for t in self.tasks]
        self._levels = sorted({t.priority for t in self.tasks if t.priority is not None}
                              | {c.priority for c in self._level_constraints})
        if self._levels:
            loose = [t.name for t in self.tasks if t.weight is not None and t.priority is None]
            if loose:
                raise DefinitionError(f"tasks {loose} have a weight but no priority: in a prioritised stack every "
                                    "soft task needs a level (priority=k; its weight then counts within the level)")
        self._theorem3 = (self._closed_form_first and all(self._hard) and not self.contacts.closures
                          and not any(t.priority is not None for t in self.tasks))

    @property
    def options(self) -> SolverOptions:
        """The :class:`SolverOptions` of the next tick's solve."""
        return self._options

    @options.setter
    def options(self, options: SolverOptions) -> None:
        if not isinstance(options, SolverOptions):
            raise DefinitionError(f"options must be a gaussqp.SolverOptions, got {type(options).__name__}")
        old = getattr(self, "_options", None)
        self._options = options
        if old is None or (old.backend_settings, old.hierarchy, old.max_iter) != (
                options.backend_settings, options.hierarchy, options.max_iter):
            self._backends()  # (their warm starts go with them)

    def _backends(self) -> None:
        """The chosen backend; the one asked when it fails or returns an answer that violates a
        row; a prioritised stack's fallback (DAQP, made on first need) — each with
        :attr:`SolverOptions.backend_settings`' entry for it."""
        self._backend: solvers.Backend | None = None
        self._fallback: solvers.Backend | None = None
        self._hierarchy = hierarchy.Hierarchy(self._options.hierarchy, self._options.max_iter)
        self._labels_key: tuple | None = None
        self._labels: list[str] = []
        if self._backend_name is not None:
            given = self._options.backend_settings
            self._backend = solvers.backend(self._backend_name, given.get(self._backend_name))
            fallback = solvers.fallback_for(self._backend_name)
            self._fallback = solvers.backend(fallback, given.get(fallback))

    def add_task(self, task: Task) -> None:
        """Add ``task`` to the stack from the next tick on (a name not taken; bound to this robot
        now, so a wrong frame or size is refused here)."""
        if not isinstance(task, Task):
            raise DefinitionError(f"add_task needs a gaussqp Task, got {type(task).__name__}")
        if any(t.name == task.name for t in self.tasks):
            raise DefinitionError(f"a task called {task.name!r} is already in the stack {[t.name for t in self.tasks]}")
        target = getattr(task, "contact", None)
        if target is not None and not any(c is target for c in self.contacts.contacts):
            raise DefinitionError(f"task {task.name!r}: its contact {target.name!r} is not among this controller's")
        claim(self.robot, [task])
        task.bind(self.robot)
        claim(self.robot, [task], mark=True)
        self.tasks.append(task)  # (the stack is rebuilt at the next tick: its signature changed)

    def remove_task(self, name: str) -> Task:
        """Take task ``name`` out of the stack from the next tick on; returns it (one task at least stays)."""
        task = self.task(name)
        if len(self.tasks) == 1:
            raise DefinitionError(f"task {name!r} is the controller's only one: a controller needs at least one task")
        self.tasks.remove(task)
        return task

    def reset(self) -> None:
        """Start afresh, as before the first tick: the clock (a contact event may come at any time
        again), the ``"auto"`` memory of a binding bound, the backends' and the hierarchy's warm
        starts, the last command sent (the next tick has no continuity level). The tasks, their
        targets and the contact set are kept as they are."""
        self._last_t = None
        self._bound_active = False
        self._sent = None
        for backend in (self._backend, self._fallback):
            if backend is not None:
                backend.reset()
        self._hierarchy.reset()

    def task(self, name: str) -> Task:
        """The task called ``name`` — to change its target or gains between ticks
        (:meth:`Task.set_target`, :meth:`Task.set_gains`); a :class:`~gaussqp.DefinitionError`
        with the close names otherwise."""
        for task in self.tasks:
            if task.name == name:
                return task
        close = difflib.get_close_matches(str(name), [t.name for t in self.tasks], n=3, cutoff=0.5)
        hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        raise DefinitionError(f"no task {name!r:.80}{hint} (the tasks are {[t.name for t in self.tasks]})")

    def remove_contact(self, name: str, t: float, duration: float = 0.1) -> None:
        """Break contact ``name`` from time ``t`` [s], its force ramped to zero over ``duration`` [s]
        (``t`` not before the last tick: a ramp already under way would be skipped, the force dropped at once)."""
        self._not_past(t, f"remove_contact({name!r:.80})")
        self.contacts.remove(name, t, duration)

    def add_contact(self, contact, t: float, duration: float = 0.1) -> None:
        """Make ``contact`` from time ``t`` [s], its force bounds ramped up over ``duration`` [s]."""
        if self.solver == "closed-form":
            name = getattr(contact, "name", contact)
            raise DefinitionError(f"add_contact({name!r:.80}): solver='closed-form' cannot honour a contact's friction "
                                  "cone and normal-force bounds; build the controller with solver='auto' or a QP backend")
        self._not_past(t, f"add_contact({getattr(contact, 'name', contact)!r:.80})")
        self.contacts.add(contact, t, duration)  # (the tick then leaves Theorem 3's fast path: forces are unknowns)

    def _not_past(self, t, what: str) -> None:
        """:class:`DefinitionError` if ``t`` is before the last tick's time (its ramp would be skipped)."""
        if self._last_t is not None and isinstance(t, (int, float)) and not isinstance(t, bool) and \
                t < self._last_t - 1e-9:
            raise DefinitionError(f"{what}: t = {t:g} s is before the last tick (t = {self._last_t:g} s): the ramp "
                                  "would already be under way and its force would jump at once; give the current time")

    def _u1(self, state: RobotState, closures, activities) -> np.ndarray:
        """The joint law's ``τ1`` on the actuators (:func:`gaussqp.stack.to_actuators`)."""
        assert self.joint_law is not None  # called only with one
        tau = self.joint_law.torque(state)
        if type(tau) is not np.ndarray or tau.shape != (self.robot.nv,):  # a user law's list or wrong size
            tau = as_vector(tau, self.robot.nv, f"joint law {self.joint_law!r}: torque τ1")
        return to_actuators(tau, self.robot, closures, activities)

    def matching_velocity(self, q, t: float = 0.0) -> np.ndarray:
        """The least-squares joint velocity that moves every hard task (or, without one, every
        motion task) with its target and keeps the loop closures closed — a start "on the path"
        for a simulation."""
        q = self.robot.configuration(q)
        t = as_scalar(t, "t")
        state = self.robot.update(q, np.zeros(self.robot.nv))
        closures, _, _ = self.contacts.equations(state, t, commit=False)
        motion = [(e, h) for e, h in zip((task.evaluate(state, t) for task in self.tasks), self._hard) if not e.on_forces]
        eqs = [e for e, h in motion if h] or [e for e, _ in motion]
        if not eqs and not closures:
            return np.zeros(self.robot.nv)
        A = np.vstack([e.A for e in eqs] + [c.J for c in closures])
        rhs = np.concatenate([e.velocity_target for e in eqs] + [np.zeros(c.J.shape[0]) for c in closures])
        return np.linalg.lstsq(A, rhs, rcond=None)[0]

    # -- the QP path ---------------------------------------------------------------------------
    def _split(self, eqs: list[TaskEquation]):
        """Hard equations, soft ``(weight, equation)`` pairs (weighted stack), and the priority
        levels ``(priority, [(name, weight, equation), …])`` (prioritised stack, else None)."""
        hard = [e for e, h in zip(eqs, self._hard) if h]
        if not self._levels:
            return hard, [(task.weight, e) for task, e, h in zip(self.tasks, eqs, self._hard) if not h], None
        levels = [(k, [(task.name, 1.0 if task.weight is None else task.weight, e)
                       for task, e in zip(self.tasks, eqs) if task.priority == k]) for k in self._levels]
        return hard, [], levels

    def _build(self, state, eqs, L, u1, rows, closures, relax: bool = False, t: float | None = None
               ) -> qpmod.CondensedQP:
        hard, soft, levels = self._split(eqs)
        level_rows = [(c.priority, c.rows(state)) for c in self._level_constraints]
        rate = None if levels is None or t is None else self._rate_rows(t)
        if rate is not None:  # continuity: the command near the last one sent, first after the hard rows
            levels = [(RATE_LEVEL, [])] + levels
            level_rows.append((RATE_LEVEL, rate))
        if relax:  # the hard tasks become soft: heavily weighted, or the first level of a hierarchy
            names = [task.name for task, h in zip(self.tasks, self._hard) if h]
            if levels is None:
                hard, soft = [], soft + [(self._options.relax_weight, e) for e in hard]
            else:
                hard, levels = [], [(RELAX_LEVEL, [(n, 1.0, e) for n, e in zip(names, hard)])] + levels
        problem = qpmod.build(state.M_solver, state.F, hard, soft, L, u1, self._D, rows, closures, self.rcond, levels,
                              level_rows)
        problem.feasibility_tol = self._options.feasibility_tol
        return problem

    def _solve_qp(self, state: RobotState, eqs, L, u1, rows: list[Rows], closures, t: float, start: float,
                  closed_form_tried: bool = False) -> Command:
        problem = self._build(state, eqs, L, u1, rows, closures, t=t)
        # a prioritised stack goes to its solver directly (hierarchy.Hierarchy), unless its closed
        # form is tried first (solver "closed-form", or no bound active at the last tick)
        if (self._closed_form_first and not self._bound_active and not closed_form_tried
                and not self._level_constraints and (problem.levels is None or self._backend is None)):
            # the equality-constrained optimum in closed form (soft tasks, priorities, closures,
            # contacts): the answer whenever it meets every inequality
            z, rank = qpmod.equality_optimum(problem, self.rcond)
            u, qdd = problem.answer(z)
            f = problem.forces(z)
            if self._backend is None or not rows or qpmod.meets_rows(problem, z):  # (to the options' tolerance)
                residuals = self._residuals(eqs, qdd, f)
                self._check_exact(eqs, residuals, rank, t)
                return self._command(u, qdd, residuals, eqs, rank, start, "closed-form", forces=f, closures=closures,
                                     t=t, z=z)
        res, path, notes = self._solve(problem)
        if res.found and res.z is not None:
            self._bound_active = qpmod.any_active(problem, res.z)
            u, qdd = problem.answer(res.z)
            u = qpmod.clip_boxes(rows, u)
            f = problem.forces(res.z)
            return self._command(u, qdd, self._residuals(eqs, qdd, f), eqs, 0, start, path, res.iterations, forces=f,
                                 levels=getattr(res, "levels", None), closures=closures, t=t, z=res.z,
                                 duals=res.duals)
        return self._infeasible(state, eqs, L, u1, rows, closures, problem, notes, t, start)

    def _solve(self, problem: qpmod.CondensedQP) -> tuple[solvers.BackendResult, str, list[str]]:
        """The chosen backend, then the fallback; an answer counts only once :func:`qp.rejection`
        finds nothing wrong with it. Returns the result, the path that produced it and, per
        backend that failed, what went wrong."""
        notes: list[str] = []
        if problem.levels is not None:  # our hierarchical solver: an answer whenever the hard rows have one
            sol = self._hierarchy.solve(problem.P, problem.E, problem.e, problem.G, problem.lo, problem.hi,
                                        problem.levels, self.rcond, problem.G_offset, self._row_labels(problem.rows))
            reason = qpmod.rejection(problem, sol.z) if sol.found else sol.status
            if reason is None:
                return sol, f"hierarchy ({self._hierarchy.method})", notes
            self._hierarchy.reset()
            notes.append(f"hierarchy ({self._hierarchy.method}): {reason}")
            return solvers.BackendResult(None, False, "; ".join(notes), None), "", notes
        with solvers.budget(self._options.time_budget_s):  # every backend call of this solve, fallback included
            for backend in (self._backend, self._fallback):
                assert backend is not None  # the QP path runs only with a backend
                res = solvers.run(backend, problem.P, problem.c, problem.E, problem.e, problem.G, problem.lo,
                                  problem.hi)
                reason = qpmod.rejection(problem, res.z) if res.found else res.status
                if reason is None:
                    path = backend.name if not notes else f"{backend.name} (after {notes[0]})"
                    return res, path, notes
                notes.append(f"{backend.name}: {reason}")
        return solvers.BackendResult(None, False, "; ".join(notes), None), "", notes

    def _rate_rows(self, t: float) -> Rows | None:
        """The continuity rows of a prioritised stack, ``u_prev − r·dt ≤ u ≤ u_prev + r·dt`` with
        ``r`` :attr:`SolverOptions.torque_rate` and ``u_prev`` the command sent at the last tick,
        ``dt`` before (None on the first tick, after :meth:`reset`, or with the rate off)."""
        rate = self._options.torque_rate
        if rate is None or self._sent is None or not t > self._sent[0]:
            return None
        step = rate * (t - self._sent[0])
        if self._rate_labels is None:
            unit = self.robot.actuator_unit
            self._rate_labels = [f"torque rate of {name!r} [{unit}]" for name in self.robot.actuator_names]
        return Rows(None, "identity", self._sent[1] - step, self._sent[1] + step, self._rate_labels)

    def _row_labels(self, rows: list[Rows]) -> list[str]:
        """The names of the tick's stacked inequality rows (:func:`gaussqp.hierarchy.row_labels`),
        made again only when the rows' structure changes (a contact, a constraint)."""
        key = tuple((r.labels[0] if r.labels else "", len(r.labels)) for r in rows)
        if key != self._labels_key:
            self._labels_key, self._labels = key, hierarchy.row_labels(rows)
        return self._labels

    def _infeasible(self, state, eqs, L, u1, rows, closures, problem, notes, t, start) -> Command:
        """No backend answered: relax the hard tasks, or explain (InfeasibleProblemError / SolverError)."""
        if problem.levels is not None:  # the unbounded answer: the levels' task rows, without their inequalities
            tasks_only = [hierarchy.Level(lv.priority, lv.C, lv.e, lv.tasks, lv.scale) for lv in problem.levels]
            z = hierarchy.closed_form(tasks_only, problem.E, problem.e, problem.P.shape[0], self.rcond)[0]
        else:
            z = qpmod.equality_optimum(problem, self.rcond)[0]
        u_eq, qdd_eq = problem.answer(z)
        tol = self._options.feasibility_tol
        found = qpmod.violations(rows, qdd_eq, u_eq, problem.forces(z), tol)
        culprits: dict[str, list[str]] = {}
        hard_eqs = [e for e, h in zip(eqs, self._hard) if h]
        for task, eq, is_hard in zip(self.tasks, eqs, self._hard):
            if not is_hard or not found:
                continue
            alone = qpmod.build(state.M_solver, state.F, [eq], [], L, u1, self._D, rows, closures, self.rcond)
            z_alone = qpmod.equality_optimum(alone, self.rcond)[0]
            u_alone, qdd_alone = alone.answer(z_alone)
            for label, *_ in qpmod.violations(rows, qdd_alone, u_alone, alone.forces(z_alone), tol):
                if repr(task.name) not in culprits.setdefault(label, []):
                    culprits[label].append(repr(task.name))
        violations = [(label, value, lo, hi, culprits.get(label, [])) for label, value, lo, hi in found]
        relaxed_notes: list[str] = []
        if self.on_infeasible == "relax" and hard_eqs:
            relaxed = self._build(state, eqs, L, u1, rows, closures, relax=True, t=t)
            again, path, relaxed_notes = self._solve(relaxed)
            if again.found and again.z is not None:
                u, qdd = relaxed.answer(again.z)
                u = qpmod.clip_boxes(rows, u)
                f = relaxed.forces(again.z)
                return self._command(u, qdd, self._residuals(eqs, qdd, f), eqs, 0, start, path,
                                     again.iterations, relaxed=True, forces=f, levels=getattr(again, "levels", None),
                                     closures=closures, t=t, z=again.z, duals=again.duals)
        elif self.on_infeasible == "relax":
            relaxed_notes = notes
        if not found and not relaxed_notes:
            raise SolverError(f"at t = {t:g}: no QP backend answered although the unbounded answer meets every "
                              f"bound (a numerical failure, not an infeasible problem): {'; '.join(notes)}")
        terms = 0.0 if problem.G_offset is None or not problem.G_offset.size else float(np.max(np.abs(problem.G_offset)))
        envelope = None if terms <= ENVELOPE_TERMS else (  # rounding at an extreme state, not contradicting bounds
            f"at this state the rows' terms reach {terms:.1e} (|q̇| up to {np.max(np.abs(state.v)):.1e}): beyond the "
            "numerical envelope, where no answer can be checked against the bounds (docs/design.md, 'Guarantees')")
        message = qpmod.explain(found, culprits, notes, relaxed_notes if self.on_infeasible == "relax" else None,
                                envelope)
        raise InfeasibleProblemError(f"at t = {t:g}: {message}", violations, "; ".join(notes), problem)

    # -- helpers -------------------------------------------------------------------------------
    def _check_inputs(self, eqs: list[TaskEquation], u1: np.ndarray | None, t: float) -> None:
        """:class:`NonFiniteError` naming the task whose ``b``, or the joint law whose ``u1``, is not finite."""
        for task, e in zip(self.tasks, eqs):
            if not all_finite(e.b):
                raise NonFiniteError(describe_nonfinite(task, t))
        if u1 is not None and not all_finite(u1):
            raise NonFiniteError(f"joint law {self.joint_law!r} produced a non-finite u1 at t = {t:g}")

    def _command(self, u, qdd, residuals, eqs, rank, start, path, iterations=None, relaxed=False,
                 forces=None, levels=None, closures=None, t: float = 0.0, z=None, duals=None) -> Command:
        """The tick's :class:`Command`, every field finite (else :class:`NonFiniteError` naming it),
        with each closure's and contact's residual ``‖J_c q̈ − γ‖`` (with ``exact=True``, an
        :class:`InfeasibleTaskError` naming the one missed)."""
        forces = _NO_FORCES if forces is None else forces
        for name, x in (("torques u", u), ("accelerations qdd", qdd), ("constraint forces", forces)):
            if x.size and not all_finite(x):
                raise NonFiniteError(f"controller produced non-finite {name} (path {path!r}) from finite inputs: "
                                     "the problem is numerically out of range (docs/design.md, 'Guarantees')")
        if not math.isfinite(sum(residuals.values())):
            bad = [k for k, r in residuals.items() if not math.isfinite(r)]
            raise NonFiniteError(f"controller produced non-finite residuals for task(s) {bad} (path {path!r})")
        missed: dict[str, float] = {}
        qdd_norm = math.sqrt(float(qdd @ qdd)) if closures and self.exact else 0.0
        for c in closures or ():
            gap = c.J @ qdd - c.gamma
            missed[c.name] = math.sqrt(float(gap @ gap))
            if self.exact and missed[c.name] > RESIDUAL_TOL * (1.0 + math.sqrt(float(c.gamma @ c.gamma)) + qdd_norm):
                raise InfeasibleTaskError(
                    f"at t = {t:g}: the equations of {c.name!r} (J_c q̈ = −J̇_c q̇, {c.gamma.size} rows) cannot be met "
                    f"— its rows are dependent at this configuration (a singularity) and ask for an acceleration "
                    f"none gives: residual {missed[c.name]:.3e}", missed[c.name])
        cmd = Command(u, qdd, residuals, eqs, rank, time.perf_counter() - start, path, iterations, relaxed, forces,
                      levels or [], missed)
        cmd.z, cmd.duals, cmd.feasibility_tol = z, duals, self._options.feasibility_tol
        return cmd

    def _check_exact(self, eqs: list[TaskEquation], residuals: dict[str, float], rank: int, t: float) -> None:
        """Unless every hard task is met (relative to ``1 + ‖b‖``): with ``exact=True`` an
        :class:`InfeasibleTaskError`, else a :class:`~gaussqp.TaskResidualWarning` (the
        least-squares answer is returned, its residuals on the command) — naming the task."""
        hard = [(task.name, e) for task, e, h in zip(self.tasks, eqs, self._hard) if h]
        if not hard:
            return
        residual = math.sqrt(sum(residuals[name] ** 2 for name, _ in hard))
        scale = 1.0 + math.sqrt(sum(float(e.b @ e.b) for _, e in hard))
        if residual > RESIDUAL_TOL * scale:
            worst = max((name for name, _ in hard), key=lambda name: residuals[name])
            message = (f"tasks cannot all be met at t = {t:g}: rank {rank} for {sum(e.b.size for _, e in hard)} rows; "
                       f"largest residual in task {worst!r}: {residuals[worst]:.3e}")
            if self.exact:
                raise InfeasibleTaskError(message, residual)
            warnings.warn(TaskResidualWarning(message + " (the least-squares answer is returned; exact=True raises)"),
                          stacklevel=3)

    def _residuals(self, eqs: list[TaskEquation], qdd: np.ndarray, f: np.ndarray) -> dict[str, float]:
        """``‖A_i q̈ − b_i‖`` per task at the answer's acceleration (``‖A_i f − b_i‖`` for force tasks)."""
        out = {}
        for task, e in zip(self.tasks, eqs):
            err = e.A @ (f if e.on_forces else qdd) - e.b
            out[task.name] = math.sqrt(float(err @ err))
        return out

    def _split_residual(self, error: np.ndarray, eqs: list[TaskEquation]) -> dict[str, float]:
        """``‖A_i q̈ − b_i‖`` per task from the stacked task error ``A q̈ − b`` (all tasks hard)."""
        out, row = {}, 0
        for task, e in zip(self.tasks, eqs):
            part = error[row:row + e.b.size]
            out[task.name] = math.sqrt(float(part @ part))
            row += e.b.size
        return out

    def __repr__(self) -> str:
        return f"Controller({self.robot.name!r}, tasks={[t.name for t in self.tasks]}, metric={self.metric.name!r})"

"""Declarative task stacks: ``tasks/*.toml`` files read into a robot, controller and simulation.

A scenario file has the sections ``[robot]``, ``[controller]``, ``[joint_law]``, ``[[tasks]]``,
``[[constraints]]`` and ``[simulation]`` (see ``tasks/figure_eight.toml`` for every key). A
position written ``"start"`` means the task frame's position at the start configuration, plus an
optional ``shift``. Every unknown key or type is an error that names the file, section and key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..constraints import Constraint, JointLimits, TorqueBounds
from ..contacts import PointContact, SoleContact
from ..controller import TORQUE_RATE, Controller, SolverOptions
from ..environment import Floor, contacts_of
from ..errors import GaussQPError, ScenarioError
from ..joint_laws import GravityCompensation, JointLaw, RestPosture
from ..linalg import as_scalar
from ..mujoco_plant import MujocoPlant
from ..qp import RELAX_WEIGHT
from ..robot import Robot, joint_velocities, load_robot
from ..sim import INTEGRATORS, Push, SimulationResult, simulate, tick_count
from ..tasks import (
    AngularMomentumTask,
    CoMTask,
    ContactWrenchTask,
    FramePoseTask,
    FramePositionTask,
    JointTrajectoryTask,
    OrientationTask,
    PostureTask,
    Task,
)
from ..tasks.energy import SwingUpTask
from ..trajectories import Constant, FigureEight, MinimumJerk, Orientation, Sinusoid, Trajectory, Waypoints
from ..walking import FEET, FootstepPlan, WalkPattern
from ..walking.gait import Gait, GaitWalk, RollPitchYaw
from ..walking.walk import Heading, Walk, start_footsteps
from .names import close_matches, resolve, scenario_files, tomllib  # noqa: F401 (re-exported)

SECTIONS = {"robot", "controller", "joint_law", "tasks", "constraints", "simulation", "description", "contacts",
            "environment", "pushes", "events", "walk", "gait"}


@dataclass
class Scenario:
    """A loaded scenario: plant, controller, and how to simulate it."""

    name: str
    plant: Robot
    controller: Controller
    q0: np.ndarray
    v0: np.ndarray
    duration: float
    sim_options: dict
    #: the scenario's walk (``[walk]``, or a point-footed ``[gait]``): its tasks are in the
    #: controller, its events in the run
    walk: Walk | GaitWalk | None = None
    #: what its tasks say about a run, added to the run's ``meta`` (and so to ``gaussqp run --json``):
    #: a swing-up's ``reached_upright`` (:meth:`~gaussqp.tasks.energy.SwingUpTask.upright_report`), a
    #: differential drive's ``max_lateral_velocity_mps`` (:meth:`~gaussqp.constraints.DifferentialDrive.report`)
    reports: list = field(default_factory=list)

    def __post_init__(self) -> None:
        #: the controller's contact set and tasks as loaded: every run starts from them (its events
        #: change both; a contact removed in one run is back for the next)
        self._start = (self.controller.contacts.snapshot(), [dict(vars(t)) for t in self.controller.tasks])

    def run(self, duration: float | None = None, progress: bool = False) -> SimulationResult:
        """Simulate the scenario (its own duration unless ``duration`` is given) from its start —
        the contacts and task targets, gains, weights and priorities as loaded, whatever an earlier
        run's events changed — and return the logs."""
        contacts, tasks = self._start
        self.controller.contacts.restore(contacts)
        for task, attributes in zip(self.controller.tasks, tasks):
            vars(task).clear()
            vars(task).update(attributes)
        result = simulate(self.controller, self.duration if duration is None else duration, plant=self.plant,
                          q0=self.q0, v0=self.v0, progress=progress, **self.sim_options)
        for report in self.reports:
            result.meta.update(report(result))
        return result

    @property
    def legged(self) -> bool:
        """Whether the plant stands on a floor (its run has a contact report)."""
        return bool(contacts_of(self.plant))


class _Section:
    """A table of the file whose keys are consumed one by one, each checked against the type,
    size and range the schema gives it; leftovers are errors. Every message names the section
    and the key (the file's path is added by :func:`load_scenario`)."""

    def __init__(self, data, where: str) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(f"{where} must be a table, got {_show(data)}")
        self.data, self.where = data, where
        self.used: set[str] = set()
        self.asked: set[str] = set()  # every key the schema asked for, present or not: the hints

    def get(self, key: str, default=None, required: bool = False):
        self.asked.add(key)
        if key not in self.data:
            if required:
                typo = close_matches(key, set(self.data) - self.used, n=1).replace("did you mean", "is it")
                raise ScenarioError(f"{self.where}: missing key {key!r}{typo}")
            return default
        self.used.add(key)
        return self.data[key]

    def number(self, key: str, default=None, required: bool = False, lo: float | None = None,
               lo_open: bool = False, integer: bool = False):
        """A finite number (not a bool, not a string) in range; ``integer`` asks for a whole number."""
        value = self.get(key, default, required)
        if value is None or value is default:
            return value
        if integer and not (isinstance(value, int) and not isinstance(value, bool)):
            raise ScenarioError(f"{self.where}: {key} must be a whole number, got {_show(value)}")
        try:
            return as_scalar(value, f"{key}", lo=lo, lo_open=lo_open)
        except GaussQPError as exc:
            raise ScenarioError(f"{self.where}: {exc}") from None

    def string(self, key: str, default=None, required: bool = False, choices: tuple[str, ...] | None = None):
        value = self.get(key, default, required)
        if value is None or value is default:
            return value
        if not isinstance(value, str):
            raise ScenarioError(f"{self.where}: {key} must be a string, got {_show(value)}")
        if choices is not None and value not in choices:
            raise ScenarioError(f"{self.where}: {key} must be one of {list(choices)}, got {value!r}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.get(key, default)
        if not isinstance(value, bool):
            raise ScenarioError(f"{self.where}: {key} must be true or false, got {_show(value)}")
        return value

    def vector(self, key: str, size: int | None = None, default=None, required: bool = False,
               scalar: bool = False):
        """A flat list of finite numbers (of ``size`` if given); ``scalar`` also takes one number."""
        value = self.get(key, default, required)
        if value is None or value is default:
            return value
        return _vector(value, size, f"{self.where}: {key}", scalar)

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            hints = "".join(close_matches(k, self.asked - self.used).replace("; did you mean", f"; for {k!r}, did you mean")
                            for k in extra)
            raise ScenarioError(f"{self.where}: unknown key(s) {extra}{hints}")


def _show(value) -> str:
    """A short rendering of a value and its TOML type for messages."""
    kind = {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}
    return f"{str(value)[:60]!s} ({kind.get(type(value), type(value).__name__)})"


def _vector(value, size: int | None, where: str, scalar: bool = False) -> np.ndarray:
    """A flat list of finite numbers as an array; nested lists, strings and booleans are refused."""
    if scalar and isinstance(value, (int, float)) and not isinstance(value, bool):
        return _vector([value], None, where)  # one number for every entry
    if not isinstance(value, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
        raise ScenarioError(f"{where} must be a list of numbers{'' if size is None else f' ({size} of them)'}, "
                            f"got {_show(value)}")
    if size is not None and len(value) != size:
        raise ScenarioError(f"{where} must have {size} entries, got {len(value)}")
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ScenarioError(f"{where} must be finite, got {value}")
    return a


def _position(value, robot: Robot, frame: str, q0: np.ndarray, axes: str, shift, where: str,
              com: bool = False, start: np.ndarray | None = None) -> np.ndarray:
    """A position: numbers, or ``"start"`` — the frame's (or the CoM's, ``com``) at ``q0`` along
    ``axes``, or the given ``start`` (a joint task's joints at ``q0``)."""
    if isinstance(value, str):
        if value != "start":
            raise ScenarioError(f"{where}: a position is a list of numbers or \"start\", got {value!r}")
        if start is not None:
            value = start.copy()
        else:
            robot.update(q0, np.zeros(robot.nv))
            point = robot.com() if com else robot.frame_placement(robot.frame_id(frame)).translation
            value = point[["xyz".index(a) for a in axes]]
    else:
        value = _vector(value, len(axes) if axes else None, where)
    return value + (0.0 if shift is None else shift)


def _trajectory(spec: dict, robot: Robot, frame: str | None, q0: np.ndarray, axes: str, where: str,
                com: bool = False, start: np.ndarray | None = None) -> Trajectory:
    s = _Section(spec, where)
    kind = s.string("type", required=True, choices=("constant", "figure_eight", "sinusoid", "minimum_jerk",
                                                    "waypoints"))
    dim = len(axes) if axes else None

    def pos(key: str):
        return _position(s.get(key, required=True), robot, frame or "", q0, axes,
                         s.vector("shift", dim, scalar=True), f"{where}.{key}", com, start)

    traj: Trajectory
    if kind == "constant":
        traj = Constant(pos("value"))
    elif kind == "figure_eight":
        traj = FigureEight(pos("center"), s.number("period", required=True, lo=0.0, lo_open=True),
                           s.number("half_width", 0.1, lo=0.0), s.number("half_height", 0.15, lo=0.0),
                           tuple(s.vector("horizontal", 3, (0.0, 1.0, 0.0))),
                           tuple(s.vector("vertical", 3, (0.0, 0.0, 1.0))))
    elif kind == "sinusoid":
        traj = Sinusoid(pos("offset"), s.vector("amplitude", dim, required=True, scalar=True),
                        s.number("period", required=True, lo=0.0, lo_open=True),
                        s.vector("phase", dim, 0.0, scalar=True))
    elif kind == "waypoints":  # offsets from a start ("start" or a point), one per segment
        start = pos("start")
        raw = s.get("offsets", required=True)
        if not isinstance(raw, list) or not raw:
            raise ScenarioError(f"{where}: offsets must be a list of offsets from the start, one per segment")
        offsets = [_vector(o, start.size, f"{where}.offsets[{i}]") for i, o in enumerate(raw)]
        traj = Waypoints([start] + [start + o for o in offsets], s.vector("times", len(offsets), required=True),
                         s.vector("durations", len(offsets), required=True))
    else:
        start = pos("start")
        traj = MinimumJerk(start, s.vector("goal", start.size, required=True),
                           s.number("duration", required=True, lo=0.0, lo_open=True))
    s.done()
    return traj


def _joints(s: _Section, where: str) -> list[str] | None:
    """``joints``: the joint names a joint task is on (default: all of them)."""
    joints = s.get("joints")
    if joints is not None and not (isinstance(joints, list) and joints and all(isinstance(j, str) for j in joints)):
        raise ScenarioError(f"{where}: joints must be a non-empty list of joint names, got {_show(joints)}")
    return joints


def _gain(s: _Section, key: str, default):
    """A gain: one number, or one per task row."""
    return s.vector(key, None, default, scalar=True) if isinstance(s.data.get(key), list) else s.number(key, default, lo=0.0)


TASK_TYPES = ("joint_trajectory", "frame_position", "frame_pose", "com", "posture", "orientation", "contact_wrench",
              "angular_momentum", "swing_up")


def _axes(s: _Section, where: str) -> str:
    """``axes``: distinct letters of ``"xyz"`` (default all three)."""
    axes = s.string("axes", "xyz")
    if not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
        raise ScenarioError(f"{where}: axes must be distinct letters of \"xyz\" (e.g. \"xy\"), got {axes!r}")
    return axes


def _rotation(rotation, where: str) -> np.ndarray:
    if not (isinstance(rotation, list) and len(rotation) == 3):
        raise ScenarioError(f"{where}: rotation must be a 3×3 array (three rows of three numbers)")
    return np.array([_vector(row, 3, f"{where}: rotation row {i}") for i, row in enumerate(rotation)])


def _contact(spec: dict, where: str):
    s = _Section(spec, where)
    kind = s.string("type", required=True, choices=("sole", "point"))
    common = dict(normal=s.vector("normal", 3, (0.0, 0.0, 1.0)), mu=s.number("mu", 0.3, lo=0.0),
                  f_min=s.number("f_min", 5.0 if kind == "sole" else 0.0, lo=0.0),
                  f_max=s.number("f_max", 1000.0, lo=0.0), name=s.string("name"))
    frame = s.string("frame", required=True)
    contact = (SoleContact(frame, s.vector("size", 2, (0.20, 0.13)), **common) if kind == "sole"
               else PointContact(frame, **common))
    s.done()
    return contact


def _task(spec: dict, robot: Robot, q0: np.ndarray, where: str, contacts: dict | None = None,
          walk: Walk | GaitWalk | None = None) -> Task:
    s = _Section(spec, where)
    kind = s.string("type", required=True, choices=TASK_TYPES)
    common = dict(kp=_gain(s, "kp", 10.0 if kind == "posture" else 100.0), kd=_gain(s, "kd", None),
                  weight=s.number("weight", lo=0.0, lo_open=True),
                  priority=s.number("priority", lo=0, integer=True))
    if common["priority"] is not None:
        common["priority"] = int(common["priority"])
    contacts = contacts or {}
    task: Task
    if kind == "com":
        axes = _axes(s, where)
        target = _trajectory(s.get("target", required=True), robot, None, q0, axes, f"{where}.target", com=True)
        task = CoMTask(target, name=s.string("name", "com"), axes=axes, **common)
    elif kind == "posture":
        target = s.vector("target", robot.nq)
        task = PostureTask(target, name=s.string("name", "posture"), joints=_joints(s, where), **common)
    elif kind == "orientation":  # rotation: a 3×3, "heading" (the walk's: upright, facing the feet), or the rest one
        rotation = s.get("rotation")
        if rotation == "heading" and walk is None:
            raise ScenarioError(f"{where}: rotation = \"heading\" follows the walk's heading; there is no [walk]")
        facing: Heading | Orientation | np.ndarray | None = walk.heading if rotation == "heading" and walk is not None \
            else None if rotation is None else _rotation(rotation, where) if not isinstance(rotation, dict) else \
            RollPitchYaw(_trajectory(rotation, robot, None, q0, "xyz", f"{where}.rotation"))  # (roll, pitch, yaw) [rad]
        task = OrientationTask(s.string("frame", required=True), facing, name=s.string("name"), **common)
    elif kind == "swing_up":  # energy pumping, then a regulator upright (one joint's acceleration; hard)
        if common["weight"] is not None or common["priority"] is not None:
            raise ScenarioError(f"{where}: a swing_up task is hard (no weight, no priority)")
        lqr_q = s.vector("lqr_q", None, (10.0, 10.0, 1.0, 1.0), scalar=True)
        task = SwingUpTask(s.string("joint", required=True), s.vector("upright", robot.nq), common["kp"],
                           10.0 if common["kd"] is None else common["kd"], s.number("k_energy", 50.0, lo=0.0),
                           s.number("energy_sat", lo=0.0, lo_open=True), lqr_q,
                           s.number("lqr_r", 1e-2, lo=0.0, lo_open=True),
                           s.number("catch_torque", 1.5, lo=0.0, lo_open=True),
                           s.number("catch_angle", 1.0, lo=0.0, lo_open=True), s.string("tip"), s.string("name"))
    elif kind == "angular_momentum":  # (damping only: kd, default 10 1/s; no kp)
        if "kp" in s.data:
            raise ScenarioError(f"{where}: an angular_momentum task has no kp (it damps the momentum: kd)")
        axes = _axes(s, where)
        target = s.vector("target", len(axes))
        task = AngularMomentumTask(s.number("kd", 10.0, lo=0.0), target, common["weight"], common["priority"],
                                   s.string("name", "angular momentum"), axes)
    elif kind == "contact_wrench":
        common.pop("kp"), common.pop("kd")
        name = s.string("contact", required=True)
        if name not in contacts:
            raise ScenarioError(f"{where}: contact {name!r} is not among [[contacts]] {sorted(contacts)}")
        contact = contacts[name]
        task = ContactWrenchTask(contact, s.vector("reference", contact.n_forces), name=s.string("name"),
                                 weight=common["weight"] if common["weight"] is not None or common["priority"] is not None
                                 else 1e-3, priority=common["priority"])
    elif kind == "joint_trajectory":  # all joints, or `joints` (one-coordinate ones): a base's heading
        joints = _joints(s, where)
        if isinstance(s.data.get("target"), dict):  # "start": the joints' values at the start
            if joints is not None:
                joint_velocities(robot.model, joints, where, "joints")  # (unknown names said before the target)
            start = q0 if joints is None else np.array([q0[robot.model.idx_qs[robot.model.getJointId(j)]]
                                                         for j in joints])
            target = _trajectory(s.get("target"), robot, None, q0, "", f"{where}.target", start=start)
        else:
            target = s.vector("target", robot.nv if joints is None else len(joints), required=True)
        task = JointTrajectoryTask(target, name=s.string("name", "joints"), joints=joints, **common)
    else:
        frame = s.string("frame", required=True)
        axes = _axes(s, where) if kind == "frame_position" else "xyz"
        target = _trajectory(s.get("target", required=True), robot, frame, q0, axes, f"{where}.target")
        if kind == "frame_position":
            task = FramePositionTask(frame, target, name=s.string("name"), axes=axes, **common)
        else:
            task = FramePoseTask(frame, target, _rotation(s.get("rotation", required=True), where),
                                 name=s.string("name"), **common)
    s.done()
    return task


def _constraint(spec: dict, robot: Robot, where: str) -> Constraint:
    s = _Section(spec, where)
    kind = s.string("type", required=True, choices=("torque_bounds", "joint_limits"))
    con: Constraint
    if kind == "torque_bounds":
        con = TorqueBounds(s.vector("u_min", robot.nu, scalar=True), s.vector("u_max", robot.nu, scalar=True))
    else:
        con = JointLimits(s.number("horizon", 0.05, lo=0.0, lo_open=True), s.boolean("position", True),
                          s.boolean("velocity", True))
    priority = s.number("priority", lo=0, integer=True)
    s.done()
    return con if priority is None else con.at_level(int(priority))


def _joint_law(spec: dict, robot: Robot, where: str) -> JointLaw | None:
    s = _Section(spec, where)
    parts: list[JointLaw] = []
    rest = s.get("rest_posture")
    if rest is not None:
        r = _Section(rest, f"{where}.rest_posture")
        parts.append(RestPosture(r.number("kp", 10.0, lo=0.0), r.number("kd", None, lo=0.0),
                                 r.vector("q_rest", robot.nq)))
        r.done()
    if s.boolean("gravity_compensation", False):
        parts.append(GravityCompensation())
    s.done()
    if not parts:
        return None
    law = parts[0]
    for part in parts[1:]:
        law = law + part
    return law


def read_scenario(path: str | Path) -> tuple[Path, dict]:
    """The scenario file (or a shipped one by name, :func:`resolve`) and its TOML tables, unchecked
    beyond TOML itself (:func:`scenario_from_data` checks them)."""
    if not isinstance(path, (str, Path)):
        raise ScenarioError(f"a scenario is a file path or a shipped scenario's name, got {path!r:.80} "
                            f"({type(path).__name__})")
    path = resolve(path)
    try:
        return path, tomllib.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}: nested too deeply to be a scenario") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read ({exc})") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file (or a shipped one by name, :func:`resolve`) into a :class:`Scenario`.

    Every value is checked for its type, size and range; errors name the file, section and key.
    """
    return scenario_from_data(*read_scenario(path))


def scenario_from_data(path: Path, data: dict) -> Scenario:
    """A :class:`Scenario` from the tables of a file (``path`` names it in messages) — e.g. a file's
    tables with some values replaced (:mod:`gaussqp.apps.sweep`). Checked as :func:`load_scenario` does."""
    if not isinstance(path, (str, Path)) or not isinstance(data, dict):
        raise ScenarioError(f"scenario_from_data needs a path and the file's tables (a dict), got "
                            f"{type(path).__name__} and {type(data).__name__}")
    path = Path(path)
    unknown = sorted(set(data) - SECTIONS)
    if unknown:
        raise ScenarioError(f"{path}: unknown section(s) {unknown}; expected {sorted(SECTIONS)}")
    try:
        return _build(data, path)
    except GaussQPError as exc:
        if str(path) in str(exc):
            raise
        try:
            named = type(exc)(f"{path}: {exc}")
        except TypeError:  # an error class with more arguments (InfeasibleTaskError …): its kind kept
            exc.args = (f"{path}: {exc}",) + exc.args[1:]
            raise
        raise named from exc
    except RecursionError:
        raise ScenarioError(f"{path}: nested too deeply to be a scenario") from None


def _build(data: dict, path: Path) -> Scenario:
    if not isinstance(data.get("description", ""), str):
        raise ScenarioError("description must be a string")
    for key in ("tasks", "constraints"):
        if not isinstance(data.get(key, []), list):
            raise ScenarioError(f"{key} must be an array of tables ([[{key}]])")
    rs = _Section(data.get("robot", {}), "[robot]")
    plant = load_robot(rs.string("name", required=True), armature=rs.number("armature", lo=0.0),
                       floating_base=rs.boolean("floating_base", False))
    actuated = rs.get("actuated")  # joint names: the joints with a motor (the others passive)
    if actuated is not None:
        if not isinstance(actuated, list) or not all(isinstance(j, str) for j in actuated):
            raise ScenarioError(f"[robot]: actuated must be a list of joint names, got {_show(actuated)}")
        try:
            plant = plant.with_actuated(actuated)
        except GaussQPError as exc:
            raise ScenarioError(f"[robot]: actuated: {exc}") from None
    payload = rs.number("payload_kg", lo=0.0)
    if payload:
        plant = plant.with_payload(payload)
    model = plant
    pert = rs.get("perturbed")
    if pert is not None:
        p = _Section(pert, "[robot].perturbed")
        model = plant.perturbed(int(p.number("seed", 0, lo=0, integer=True)), p.number("mass", 0.0, lo=0.0),
                                p.number("com", 0.0, lo=0.0), p.number("inertia", 0.0, lo=0.0))
        p.done()
    rs.done()
    ss = _Section(data.get("simulation", {}), "[simulation]")
    start = ss.get("q0", "rest")
    if start == "rest":
        q0 = plant.q_rest.copy()
    elif isinstance(start, str):
        raise ScenarioError(f"[simulation]: q0 must be \"rest\" or a list of {plant.nq} numbers, got {start!r}")
    else:
        q0 = plant.configuration(_vector(start, plant.nq, "[simulation]: q0"), "[simulation]: q0")
    for key in ("contacts", "pushes", "events"):
        if not isinstance(data.get(key, []), list):
            raise ScenarioError(f"{key} must be an array of tables ([[{key}]])")
    contact_list = [_contact(c, f"[[contacts]] #{i + 1}") for i, c in enumerate(data.get("contacts", []))]
    contacts = {c.name: c for c in contact_list}
    if "walk" in data and "gait" in data:
        raise ScenarioError("give one of [walk] (sole feet) and [gait] (point feet), not both")
    walk: Walk | GaitWalk | None = (_walk(data["walk"], plant, q0, contacts) if "walk" in data else
                                    _gait(data["gait"], plant, q0, contacts) if "gait" in data else None)
    tasks = ([] if walk is None else walk.tasks) + [_task(t, plant, q0, f"[[tasks]] #{i + 1}", contacts, walk)
                                                     for i, t in enumerate(data.get("tasks", []))]
    constraints = [_constraint(c, plant, f"[[constraints]] #{i + 1}") for i, c in enumerate(data.get("constraints", []))]
    law = _joint_law(data.get("joint_law", {}), plant, "[joint_law]")
    cs = _Section(data.get("controller", {}), "[controller]")
    metric = cs.get("metric", "M^-1")
    if not isinstance(metric, str):
        raise ScenarioError(f"[controller]: metric must be a name (\"M^-2\", \"M^-1\", \"I\", \"torque-limited\"), "
                            f"got {_show(metric)}")
    ctrl = Controller(model, tasks, metric=metric, joint_law=law, constraints=constraints,
                      solver=cs.string("solver", "auto"), qp_backend=cs.string("qp_backend", "daqp-native"),
                      on_infeasible=cs.string("on_infeasible", "raise", choices=("raise", "relax")),
                      contacts=[c for c in contact_list if not _starts_later(c.name, data)],
                      options=SolverOptions(relax_weight=cs.number("relax_weight", RELAX_WEIGHT, lo=0.0, lo_open=True),
                                            torque_rate=_torque_rate(cs)))
    cs.done()
    plant = _environment(data.get("environment"), plant, contact_list)
    v0 = _start_velocity(ss.get("v0", "zero"), plant, ctrl, q0, "[simulation].v0")
    sim: dict = {"pushes": [_push(p, f"[[pushes]] #{i + 1}") for i, p in enumerate(data.get("pushes", []))],
                 "events": [_event(e, contacts, {t.name: t for t in tasks}, f"[[events]] #{i + 1}")
                            for i, e in enumerate(data.get("events", []))] + ([] if walk is None else walk.events())}
    for key in ("dt", "control_dt"):
        if key in ss.data:
            sim[key] = ss.number(key, lo=0.0, lo_open=True)
    if "integrator" in ss.data:
        sim["integrator"] = ss.string("integrator", choices=INTEGRATORS)
    # a walk's run lasts the walk unless the file says otherwise
    duration = ss.number("duration", None if walk is None else walk.pattern.duration, required=walk is None, lo=0.0,
                         lo_open=True)
    ss.done()
    tick_count(duration, sim.get("control_dt", sim.get("dt", 1e-3)), plant)
    return Scenario(path.stem, plant, ctrl, q0, v0, duration, sim, walk,
                    [t.upright_report for t in tasks if isinstance(t, SwingUpTask)]
                    + [lambda result, drive=drive: drive.report(result.q, result.v) for drive in plant.nonholonomic])


def _torque_rate(cs: _Section) -> float | None:
    """``[controller] torque_rate``: a prioritised stack's continuity bound [N·m/s] (a number > 0),
    ``"off"``, or the library's default when absent (:attr:`gaussqp.SolverOptions.torque_rate`)."""
    value = cs.get("torque_rate", TORQUE_RATE)
    if value == "off":
        return None
    if isinstance(value, str):
        raise ScenarioError(f"[controller]: torque_rate must be a number [N·m/s] or \"off\", got {_show(value)}")
    return cs.number("torque_rate", TORQUE_RATE, lo=0.0, lo_open=True)


def _walk(spec, robot: Robot, q0: np.ndarray, contacts: dict) -> Walk:
    """``[walk]``: a footstep plan (``[[walk.plan]]`` segments in order: ``type = "straight"`` with
    ``steps``, ``length`` [m], ``lateral`` [m]; ``type = "turn"`` with ``heading_deg`` (the world
    heading to turn to), ``steps``, ``radius`` [m]; either with ``first``), its timing
    (``step_duration``, ``double_support``, ``initial_double_support``, ``final_double_support``
    [s]), ``lift_height`` [m], ``com_height`` [m] (default: the CoM's at the start), the contacts'
    force ``ramp`` [s], and the gains and levels of its tasks (``com = {kp, kd, priority}``,
    ``feet = {…}``) — walking the sole contacts named ``left`` and ``right``
    (:class:`gaussqp.walking.Walk`; the walk's own checks name the step or field at fault)."""
    s = _Section(spec, "[walk]")
    soles: dict[str, SoleContact] = {foot: c for foot in FEET if isinstance(c := contacts.get(foot), SoleContact)}
    if len(soles) != len(FEET):
        raise ScenarioError(f"[walk]: walking needs two sole contacts named {list(FEET)} in [[contacts]], got "
                            f"{ {n: type(c).__name__ for n, c in contacts.items()} }")
    segments = s.get("plan", required=True)
    if not isinstance(segments, list) or not segments:
        raise ScenarioError("[walk]: plan must be a non-empty array of tables ([[walk.plan]])")
    gains = _walk_gains(s, "[walk]", {"com": (100.0, 20.0, 0), "feet": (400.0, 40.0, 1)})
    timing = {key: s.number(key, value, lo=0.0, lo_open=True) for key, value in
              (("step_duration", 0.8), ("double_support", 0.3), ("initial_double_support", 1.0),
               ("final_double_support", 1.5))}
    lift, ramp, height = s.number("lift_height", 0.05, lo=0.0), s.number("ramp", 0.05, lo=0.0), s.number("com_height")
    s.done()
    try:
        left, right = start_footsteps(robot, soles, q0)
        com = robot.com()
        sole = (soles["left"].length, soles["left"].width)
        plan = FootstepPlan(left, right, (), sole)
        for i, raw in enumerate(segments):
            g = _Section(raw, f"[[walk.plan]] #{i + 1}")
            kind = g.string("type", required=True, choices=("straight", "turn"))
            steps = int(g.number("steps", required=True, lo=1, integer=True))
            first = g.string("first", choices=FEET)
            if kind == "straight":
                plan = plan.then_straight(steps, g.number("length", required=True), g.number("lateral", 0.0), first)
            else:
                plan = plan.then_turn(math.radians(g.number("heading_deg", required=True)), steps,
                                      g.number("radius", 0.0, lo=0.0), first)
            g.done()
        pattern = WalkPattern(plan, timing["step_duration"], timing["double_support"],
                              com[2] if height is None else height, lift, timing["initial_double_support"],
                              timing["final_double_support"], com_start=com[:2])
        return Walk(pattern, soles, com_gains=gains["com"][:2], foot_gains=gains["feet"][:2],
                    com_priority=gains["com"][2], foot_priority=gains["feet"][2], ramp=ramp)
    except ScenarioError:
        raise
    except GaussQPError as exc:
        raise ScenarioError(f"[walk]: {exc}") from None


def _walk_gains(s: _Section, where: str, defaults: dict) -> dict:
    """The ``{kp, kd, priority}`` table of each walk task (``defaults``: key → (kp, kd, level));
    ``priority = "none"``: a hard task."""
    gains = {}
    for key, default in defaults.items():
        g = _Section(s.get(key, {}), f"{where}.{key}")
        level = g.get("priority", default[2])
        if level != "none":
            level = g.number("priority", default[2], lo=0, integer=True)
        gains[key] = (g.number("kp", default[0], lo=0.0), g.number("kd", default[1], lo=0.0),
                      None if level == "none" else int(level))
        g.done()
    return gains


def _gait(spec, robot: Robot, q0: np.ndarray, contacts: dict) -> GaitWalk:
    """``[gait]``: point feet walked by a gait (:class:`gaussqp.walking.GaitWalk`) — ``phases``
    (groups of point-contact names swinging in turn; default the trot's diagonal pairs
    ``[["FL", "RR"], ["FR", "RL"]]``), its timing (``swing``, ``support``, ``initial``,
    ``final`` [s], ``cycles``), ``speed`` [m/s], ``lift_height`` [m], ``com_height`` [m]
    (default: at the start), the contacts' force ``ramp`` [s], and ``com = {kp, kd, priority}``,
    ``feet = {…}`` (the gait's own checks name the foot or field at fault)."""
    s = _Section(spec, "[gait]")
    trot = Gait.trot()
    phases = s.get("phases", [list(group) for group in trot.phases])
    timing = dict(swing=s.number("swing", 0.25), support=s.number("support", 0.05),
                  cycles=int(s.number("cycles", 4, lo=1, integer=True)), initial=s.number("initial", 0.5),
                  final=s.number("final", 0.5))
    speed, lift = s.number("speed", required=True), s.number("lift_height", 0.05, lo=0.0)
    ramp, height = s.number("ramp", 0.02, lo=0.0), s.number("com_height")
    gains = _walk_gains(s, "[gait]", {"com": (100.0, 20.0, 1), "feet": (400.0, 40.0, 0)})
    s.done()
    try:
        gait = Gait(phases, name="trot" if phases == [list(group) for group in trot.phases] else "gait", **timing)
        points = {name: c for name, c in contacts.items() if isinstance(c, PointContact)}
        gait.check_feet(list(points), "point contacts in [[contacts]]", every=False)
        return GaitWalk(gait, {foot: points[foot] for foot in gait.feet}, robot, q0, speed, lift_height=lift,
                        com_height=height, com_gains=gains["com"][:2], foot_gains=gains["feet"][:2],
                        com_priority=gains["com"][2], foot_priority=gains["feet"][2], ramp=ramp)
    except ScenarioError:
        raise
    except GaussQPError as exc:
        raise ScenarioError(f"[gait]: {exc}") from None


def _environment(spec, plant: Robot, contacts: list) -> Robot:
    """``[environment]``: ``type = "floor"`` (``mu``, ``height``): the plant stands on a floor
    touched at the corners of every sole contact — of the contact's size, or of ``sole_size``
    (the real sole, when the controller's contacts use a smaller, safer one) — and at the frame
    origin of every point contact whose normal is the floor's (+z: a point foot).
    ``type = "mujoco"``: the plant is MuJoCo (:class:`~gaussqp.mujoco_plant.MujocoPlant`), on that
    floor when there are sole or point-foot contacts (an arm without)."""
    if spec is None:
        return plant
    s = _Section(spec, "[environment]")
    kind = s.string("type", required=True, choices=("floor", "mujoco"))
    floor = Floor(s.number("height", 0.0), s.number("mu", 0.3, lo=0.0))
    size = s.vector("sole_size", 2)
    s.done()
    if size is not None and np.any(size <= 0):
        raise ScenarioError(f"[environment]: sole_size (length, width) must be > 0 m, got {list(size)}")
    soles = {c.frame: (c.length, c.width) if size is None else (float(size[0]), float(size[1]))
             for c in contacts if isinstance(c, SoleContact)}
    points = [c.frame for c in contacts if isinstance(c, PointContact) and np.allclose(c.normal, (0.0, 0.0, 1.0))]
    if kind == "mujoco":
        return MujocoPlant(floor.attach(plant, soles, points or None) if soles or points else plant)
    if not soles and not points:
        raise ScenarioError("[environment]: a floor needs at least one sole or point-foot contact in [[contacts]]")
    return floor.attach(plant, soles, points or None)


def _push(spec, where: str) -> Push:
    s = _Section(spec, where)
    push = Push(s.string("frame", required=True), s.vector("force", 3, required=True),
                s.number("start", required=True, lo=0.0), s.number("duration", required=True, lo=0.0, lo_open=True))
    s.done()
    return push


def _starts_later(name: str, data: dict) -> bool:
    """Whether contact ``name`` is first made by an ``add_contact`` event (it is not active at t = 0)."""
    events = [e for e in data.get("events", []) if isinstance(e, dict) and name in (e.get("add_contact"),
                                                                                   e.get("remove_contact"))]
    events.sort(key=lambda e: e.get("t", 0.0) if isinstance(e.get("t"), (int, float)) else 0.0)
    return bool(events) and events[0].get("add_contact") == name


def _event(spec, contacts: dict, tasks: dict, where: str):
    """At time ``t``: ``remove_contact = NAME`` or ``add_contact = NAME`` (with ``duration``, the
    force ramp [s]); or, for ``task = NAME``, one change that takes effect at that tick —
    ``target = [...]`` (:meth:`Task.set_target`), ``kp``/``kd`` (:meth:`Task.set_gains`),
    ``weight`` (a number, or ``"hard"``) or ``priority`` (a level, or ``"none"``). Each value is
    checked now, on the task itself (and the task left as it was)."""
    s = _Section(spec, where)
    t = s.number("t", required=True, lo=0.0)
    if "task" in s.data:
        return t, _task_event(s, tasks, where)
    duration = s.number("duration", 0.1, lo=0.0)
    remove, add = s.string("remove_contact"), s.string("add_contact")
    s.done()
    if (remove is None) == (add is None):
        raise ScenarioError(f"{where}: give one of remove_contact or add_contact")
    name = remove or add
    if name not in contacts:
        raise ScenarioError(f"{where}: no contact {name!r} in [[contacts]] ({sorted(contacts)})")
    if remove is not None:
        return t, lambda ctrl, now: ctrl.remove_contact(name, now, duration)
    return t, lambda ctrl, now: ctrl.add_contact(contacts[name], now, duration)


def _task_event(s: _Section, tasks: dict, where: str):
    name = s.string("task", required=True)
    if name not in tasks:
        raise ScenarioError(f"{where}: no task {name!r}{close_matches(name, tasks)} (the tasks are {sorted(tasks)})")
    changes = [k for k in ("target", "kp", "weight", "priority") if k in s.data]
    if len(changes) != 1 or ("kd" in s.data and changes != ["kp"]):
        raise ScenarioError(f"{where}: a task event changes one thing: target, kp (and kd), weight or priority")
    if changes == ["target"]:
        value, setter = s.vector("target", required=True), "set_target"
        args: tuple = (value,)
    elif changes == ["kp"]:
        args, setter = (_gain(s, "kp", None), _gain(s, "kd", None)), "set_gains"
    elif changes == ["weight"]:
        raw = s.get("weight")
        args = (None if raw == "hard" else s.number("weight", lo=0.0, lo_open=True),)
        setter = "set_weight"
    else:
        raw = s.get("priority")
        args = (None if raw == "none" else s.number("priority", lo=0.0, integer=True),)
        setter = "set_priority"
    s.done()
    task = tasks[name]
    before = dict(vars(task))
    try:  # the value checked on the task itself, which is then left as it was
        getattr(task, setter)(*args)
    except GaussQPError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    finally:
        vars(task).clear()
        vars(task).update(before)
    return lambda ctrl, now: getattr(ctrl.task(name), setter)(*args)


def _start_velocity(spec, plant: Robot, ctrl: Controller, q0: np.ndarray, where: str) -> np.ndarray:
    """``"zero"``, a list, or ``"on_path"`` (:meth:`Controller.matching_velocity`)."""
    if spec == "zero":
        return np.zeros(plant.nv)
    if spec == "on_path":
        return ctrl.matching_velocity(q0)
    if isinstance(spec, str):
        raise ScenarioError(f"{where}: \"zero\", \"on_path\" or a list of {plant.nv} numbers, got {spec!r}")
    return _vector(spec, plant.nv, where)

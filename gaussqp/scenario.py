"""Declarative task stacks: ``tasks/*.toml`` files read into a robot, controller and simulation.

A scenario file has the sections ``[robot]``, ``[controller]``, ``[joint_law]``, ``[[tasks]]``,
``[[constraints]]`` and ``[simulation]`` (see ``tasks/figure_eight.toml`` for every key). A
position written ``"start"`` means the task frame's position at the start configuration, plus an
optional ``shift``. Every unknown key or type is an error that names the file, section and key.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .constraints import Constraint, JointLimits, TorqueBounds
from .controller import Controller
from .errors import GaussQPError, ScenarioError
from .joint_laws import GravityCompensation, JointLaw, RestPosture
from .robot import Robot, load_robot
from .sim import SimulationResult, simulate
from .tasks import FramePoseTask, FramePositionTask, JointTrajectoryTask, Task
from .trajectories import Constant, FigureEight, MinimumJerk, Sinusoid, Trajectory

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

SECTIONS = {"robot", "controller", "joint_law", "tasks", "constraints", "simulation", "description"}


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

    def run(self, duration: float | None = None, progress: bool = False) -> SimulationResult:
        return simulate(self.controller, self.duration if duration is None else duration, plant=self.plant,
                        q0=self.q0, v0=self.v0, progress=progress, **self.sim_options)


class _Section:
    """A table of the file whose keys are consumed one by one; leftovers are errors."""

    def __init__(self, data: dict, where: str) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(f"{where} must be a table, got {data!r}")
        self.data, self.where, self.used = data, where, set()

    def get(self, key: str, default=None, required: bool = False):
        if key not in self.data:
            if required:
                raise ScenarioError(f"{self.where}: missing key {key!r}")
            return default
        self.used.add(key)
        return self.data[key]

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            raise ScenarioError(f"{self.where}: unknown key(s) {extra}")


def _position(value, robot: Robot, frame: str, q0: np.ndarray, axes: str, shift, where: str) -> np.ndarray:
    if isinstance(value, str):
        if value != "start":
            raise ScenarioError(f"{where}: a position is a list of numbers or \"start\", got {value!r}")
        robot.update(q0, np.zeros(robot.nv))
        value = robot.frame_placement(robot.frame_id(frame)).translation[["xyz".index(a) for a in axes]]
    return np.asarray(value, dtype=float) + np.asarray(shift if shift is not None else 0.0, dtype=float)


def _trajectory(spec: dict, robot: Robot, frame: str | None, q0: np.ndarray, axes: str, where: str) -> Trajectory:
    s = _Section(spec, where)
    kind = s.get("type", required=True)

    def pos(key: str):
        return _position(s.get(key, required=True), robot, frame or "", q0, axes, s.get("shift"), f"{where}.{key}")

    if kind == "constant":
        traj = Constant(pos("value"))
    elif kind == "figure_eight":
        traj = FigureEight(pos("center"), float(s.get("period", required=True)), float(s.get("half_width", 0.1)),
                           float(s.get("half_height", 0.15)), tuple(s.get("horizontal", (0.0, 1.0, 0.0))),
                           tuple(s.get("vertical", (0.0, 0.0, 1.0))))
    elif kind == "sinusoid":
        traj = Sinusoid(pos("offset"), s.get("amplitude", required=True), float(s.get("period", required=True)),
                        s.get("phase", 0.0))
    elif kind == "minimum_jerk":
        traj = MinimumJerk(pos("start"), np.asarray(s.get("goal", required=True), float),
                           float(s.get("duration", required=True)))
    else:
        raise ScenarioError(f"{where}: unknown trajectory type {kind!r} "
                            "(constant, figure_eight, sinusoid, minimum_jerk)")
    s.done()
    return traj


def _task(spec: dict, robot: Robot, q0: np.ndarray, where: str) -> Task:
    s = _Section(spec, where)
    kind = s.get("type", required=True)
    common = dict(kp=s.get("kp", 100.0), kd=s.get("kd"), weight=s.get("weight"))
    if kind == "joint_trajectory":
        target = _trajectory(s.get("target", required=True), robot, None, q0, "", f"{where}.target") \
            if isinstance(s.data.get("target"), dict) else s.get("target", required=True)
        task = JointTrajectoryTask(target, name=s.get("name", "joints"), **common)
    elif kind in ("frame_position", "frame_pose"):
        frame = s.get("frame", required=True)
        axes = s.get("axes", "xyz") if kind == "frame_position" else "xyz"
        target = _trajectory(s.get("target", required=True), robot, frame, q0, axes, f"{where}.target")
        if kind == "frame_position":
            task = FramePositionTask(frame, target, name=s.get("name"), axes=axes, **common)
        else:
            task = FramePoseTask(frame, target, np.asarray(s.get("rotation", required=True), float),
                                 name=s.get("name"), **common)
    else:
        raise ScenarioError(f"{where}: unknown task type {kind!r} (joint_trajectory, frame_position, frame_pose)")
    s.done()
    return task


def _constraint(spec: dict, where: str) -> Constraint:
    s = _Section(spec, where)
    kind = s.get("type", required=True)
    if kind == "torque_bounds":
        con = TorqueBounds(s.get("u_min"), s.get("u_max"))
    elif kind == "joint_limits":
        con = JointLimits(float(s.get("horizon", 0.05)), bool(s.get("position", True)), bool(s.get("velocity", True)))
    else:
        raise ScenarioError(f"{where}: unknown constraint type {kind!r} (torque_bounds, joint_limits)")
    s.done()
    return con


def _joint_law(spec: dict, where: str) -> JointLaw | None:
    s = _Section(spec, where)
    parts: list[JointLaw] = []
    rest = s.get("rest_posture")
    if rest is not None:
        r = _Section(rest, f"{where}.rest_posture")
        parts.append(RestPosture(float(r.get("kp", 10.0)), r.get("kd"), r.get("q_rest")))
        r.done()
    if s.get("gravity_compensation", False):
        parts.append(GravityCompensation())
    s.done()
    if not parts:
        return None
    law = parts[0]
    for part in parts[1:]:
        law = law + part
    return law


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file into a :class:`Scenario`; errors name the file, section and key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    unknown = sorted(set(data) - SECTIONS)
    if unknown:
        raise ScenarioError(f"{path}: unknown section(s) {unknown}; expected {sorted(SECTIONS)}")
    try:
        return _build(data, path)
    except GaussQPError as exc:
        if str(path) in str(exc):
            raise
        raise type(exc)(f"{path}: {exc}") from exc


def _build(data: dict, path: Path) -> Scenario:
    rs = _Section(data.get("robot", {}), "[robot]")
    plant = load_robot(rs.get("name", required=True), armature=rs.get("armature"))
    payload = rs.get("payload_kg")
    if payload:
        plant = plant.with_payload(float(payload))
    model = plant
    pert = rs.get("perturbed")
    if pert is not None:
        p = _Section(pert, "[robot].perturbed")
        model = plant.perturbed(int(p.get("seed", 0)), float(p.get("mass", 0.0)), float(p.get("com", 0.0)),
                                float(p.get("inertia", 0.0)))
        p.done()
    rs.done()
    ss = _Section(data.get("simulation", {}), "[simulation]")
    start = ss.get("q0", "rest")
    q0 = plant.q_rest.copy() if start == "rest" else np.asarray(start, dtype=float)
    tasks = [_task(t, plant, q0, f"[[tasks]] #{i + 1}") for i, t in enumerate(data.get("tasks", []))]
    constraints = [_constraint(c, f"[[constraints]] #{i + 1}") for i, c in enumerate(data.get("constraints", []))]
    law = _joint_law(data.get("joint_law", {}), "[joint_law]")
    cs = _Section(data.get("controller", {}), "[controller]")
    ctrl = Controller(model, tasks, metric=cs.get("metric", "M^-1"), joint_law=law, constraints=constraints,
                      solver=cs.get("solver", "auto"), qp_backend=cs.get("qp_backend", "daqp-native"),
                      on_infeasible=cs.get("on_infeasible", "raise"))
    cs.done()
    v0 = _start_velocity(ss.get("v0", "zero"), plant, ctrl, q0, f"{path} [simulation].v0")
    sim = {k: ss.get(k) for k in ("dt", "control_dt", "integrator") if k in ss.data}
    duration = float(ss.get("duration", required=True))
    ss.done()
    return Scenario(path.stem, plant, ctrl, q0, v0, duration, sim)


def _start_velocity(spec, plant: Robot, ctrl: Controller, q0: np.ndarray, where: str) -> np.ndarray:
    """``"zero"``, a list, or ``"on_path"`` (:meth:`Controller.matching_velocity`)."""
    if spec == "zero":
        return np.zeros(plant.nv)
    if spec == "on_path":
        return ctrl.matching_velocity(q0)
    if isinstance(spec, str):
        raise ScenarioError(f"{where}: \"zero\", \"on_path\" or a list of {plant.nv} numbers, got {spec!r}")
    return np.asarray(spec, dtype=float)


def scenario_files() -> list[Path]:
    """The scenario files gaussqp ships (repository ``tasks/`` or the installed copy)."""
    here = Path(__file__).resolve().parent
    for folder in (here / "scenarios", here.parent / "tasks"):
        if folder.is_dir():
            return sorted(folder.glob("*.toml"))
    return []

"""Closed-loop simulation: the plant is the true robot, the controller may hold a wrong model.

Plant dynamics: ``q̈ = aba(q, q̇, D u)`` (Pinocchio's articulated-body algorithm, with the
plant model's rotor armature); a robot with loop closures (a closed chain) is simulated as one
with Pinocchio 4's ``constraintDynamics`` (rigid 3-D point constraints, Baumgarte-stabilised,
proximal solver), and its constraint forces and loop gaps are logged; a robot with nonholonomic
constraints (a :class:`~gaussqp.constraints.DifferentialDrive`) by Gauss's principle on ``aba``'s
acceleration (:meth:`_Plant.acceleration`), the rows' drift damped; a robot on an
``environment.Table`` (unilateral contacts with friction) is time-stepped at velocity level with
Pinocchio's ADMM constraint solver; a :class:`~gaussqp.mujoco_plant.MujocoPlant` is stepped by
MuJoCo (its state mapped to Pinocchio's for the controller and the logs). The command is held
constant between control ticks (zero-order hold). Integrators: semi-implicit Euler
(``v ← v + h q̈``, then ``q ← q ⊕ h v``) or classical RK4 on the tangent space. Task positions
and targets are logged at the plant's true state: read from the controller's own task evaluation
when it saw that state (no sensor noise, same kinematics), evaluated again on the plant otherwise.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import kernels
from .controller import Controller
from .environment import body_of, contacts_of
from .errors import DefinitionError, GaussQPError, PlantError, ShapeError
from .linalg import SPDSolver, all_finite, as_scalar, as_vector
from .log import Log, Recorder, load_log
from .mujoco_plant import MujocoDynamics, MujocoPlant
from .robot import Robot

INTEGRATORS = ("euler", "rk4")
#: Largest memory the logs of one simulation may take (a typo in ``duration`` is not a MemoryError).
MAX_LOG_BYTES = 4 * 2**30


@dataclass
class SimulationResult:
    """Logs of one run, sampled at every control tick, and its task errors."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    task_position: dict[str, np.ndarray]
    task_target: dict[str, np.ndarray]
    wall_s: float
    meta: dict = field(default_factory=dict)
    constraint_forces: np.ndarray | None = None  #: plant's closure / contact forces on the robot per tick (3 each)
    closure_gap: np.ndarray | None = None  #: per tick: each closure's frame distance, or each contact's gap [m]
    #: each tick's command fields (:class:`~gaussqp.log.Recorder`; empty for a result made otherwise)
    ticks: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def rms_errors(self) -> dict[str, float]:
        """RMS over time of ``‖x_d − x‖`` for every task (task units: metres for positions)."""
        return {k: float(np.sqrt(np.mean(np.sum((self.task_target[k] - x) ** 2, axis=1))))
                for k, x in self.task_position.items()}

    @property
    def rms_task_error(self) -> float:
        """RMS error of the first task."""
        return next(iter(self.rms_errors.values()))

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1] - self.t[0]) / self.wall_s if self.wall_s > 0 else float("inf")

    @property
    def log(self) -> Log:
        """Everything this run logged as one :class:`~gaussqp.log.Log` (named arrays with units):
        ``t, q, v, u``, each tick's command (``qdd``, ``residual/<task>``, ``level_residual/<k>``,
        ``wrench/<contact>``, ``active_count``, ``iterations``, ``relaxed``, ``qp``,
        ``tick_time_s``), the tasks' positions and targets, and the plant's contact or closure
        forces and gaps; :meth:`Log.save` / :func:`gaussqp.load_log` round-trip it."""
        arrays: dict[str, np.ndarray] = {"t": self.t, "q": self.q, "v": self.v, "u": self.u, **self.ticks}
        task_units = self.meta.get("task_units", {})
        units = {"t": "s", "q": "rad or m (the configuration)", "v": "rad/s or m/s", "u": self.meta.get("actuator_unit", ""),
                 "qdd": "rad/s² or m/s²", "tick_time_s": "s", "active_count": "", "iterations": "", "relaxed": "",
                 "qp": "", "path_index": "index into meta['paths']"}
        for k in self.task_position:
            arrays[f"task_position/{k}"], arrays[f"task_target/{k}"] = self.task_position[k], self.task_target[k]
            units[f"task_position/{k}"] = units[f"task_target/{k}"] = task_units.get(k, "")
            units[f"residual/{k}"] = f"({task_units.get(k, 'task units')})/s²"
        for key, name, unit in (("constraint_forces", "plant_force", "N"), ("closure_gap", "gap", "m")):
            if getattr(self, key) is not None:
                arrays[name], units[name] = getattr(self, key), unit
        units.update({k: "N (force), N·m (torque)" for k in arrays if k.startswith("wrench/")})
        units.update({k: "(task units)/s²" for k in arrays if k.startswith("level_residual/")})
        return Log(arrays, units, dict(self.meta, rms_errors=self.rms_errors, wall_s=self.wall_s))

    def save(self, path: str | Path) -> Path:
        """Write :attr:`log` to ``path`` (``.npz``); the path written."""
        return self.log.save(path)

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """The result written by :meth:`save` (a :class:`~gaussqp.errors.StorageError` naming the
        file if it cannot be read or is not one)."""
        return cls.from_log(load_log(path))

    @classmethod
    def from_log(cls, log: Log) -> SimulationResult:
        """A result from its :class:`~gaussqp.log.Log`."""
        meta = {k: v for k, v in log.meta.items() if k not in ("rms_errors", "wall_s")}
        ticks = {k: log[k] for k in log if k in _TICK_KEYS or k.split("/", 1)[0] in ("residual", "level_residual",
                                                                                     "wrench")}
        return cls(log["t"], log["q"], log["v"], log["u"], log.group("task_position"), log.group("task_target"),
                   float(log.meta.get("wall_s", 0.0)), meta, log.get("plant_force"), log.get("gap"), ticks)


_TICK_KEYS = ("qdd", "active_count", "iterations", "relaxed", "qp", "tick_time_s", "path_index")


#: Largest ADMM residual (primal/dual feasibility, complementarity; m/s) accepted when the solver
#: stops at its iteration cap without reaching its 1e-9 tolerance (nearly unloaded contacts): 1e-5 m/s
#: over a 1 ms step is 1e-8 m of penetration.
ADMM_ACCEPT = 1e-5
#: ADMM's iteration cap per plant step: it usually converges in tens; near sliding, at a sole's
#: edge (the strict-priority reaches), 2000 were seen to end just short of ADMM_ACCEPT.
ADMM_MAX_ITER = 10000
#: Baumgarte gains (1/s², 1/s) of the plant's loop closures: drift is pulled back, critically damped.
BAUMGARTE_KP, BAUMGARTE_KD = 400.0, 40.0


class _Plant:
    """Forward dynamics of the true robot: ``aba``, or ``constraintDynamics`` for closed chains,
    or Gauss's principle for nonholonomic rows (:meth:`acceleration`)."""

    def __init__(self, robot: Robot) -> None:
        self.robot, self.model, self.data = robot, robot.model, robot.model.createData()
        self.drives = list(robot.nonholonomic)
        for drive in self.drives:
            drive.bind(robot)
        if self.drives and robot.loop_closures:
            raise DefinitionError(f"plant {robot.name!r}: loop closures together with nonholonomic constraints "
                                  "are not supported")
        self.cms, self.cds = [], []
        for a, b in robot.loop_closures:
            fa, fb = (self.model.frames[robot.frame_id(f)] for f in (a, b))
            cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, self.model, fa.parentJoint, fa.placement,
                                          fb.parentJoint, fb.placement, pin.ReferenceFrame.LOCAL)
            cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(BAUMGARTE_KP, BAUMGARTE_KD))
            self.cms.append(cm)
            self.cds.append(cm.createData())
        if self.cms:
            pin.initConstraintDynamics(self.model, self.data, self.cms, self.cds)
            # a planar loop leaves one row of the 3-D constraint empty: a proximal mu > 0 handles it
            self.prox = pin.ProximalSettings(1e-12, 1e-8, 20)
            self._frames = [(robot.frame_id(a), robot.frame_id(b)) for a, b in robot.loop_closures]

    def acceleration(self, q, v, tau) -> np.ndarray:
        """``q̈`` of the plant under ``τ``. With nonholonomic rows ``a q̈ = γ`` (velocity-level,
        ``a q̇ = 0``), Gauss's principle of least constraint — the acceleration closest to the
        unconstrained one ``q̈_f = aba(q, q̇, τ)`` in the metric ``M`` that meets them (Udwadia &
        Kalaba 1992; the paper's footnote 1, whose weight is ``M``):
        ``q̈ = q̈_f + M⁻¹aᵀ (a M⁻¹ aᵀ)⁻¹ (γ − k a q̇ − a q̈_f)``, with the drift of
        ``a q̇`` (integration error) damped at ``k`` = :data:`BAUMGARTE_KD`."""
        if self.drives:
            free = pin.aba(self.model, self.data, q, v, tau)
            pin.crba(self.model, self.data, q)
            M = SPDSolver(np.triu(self.data.M) + np.triu(self.data.M, 1).T, "the plant's M")
            rows = [drive.rows(q, v) for drive in self.drives]
            a = np.vstack([r[0] for r in rows])
            gamma = np.concatenate([r[1] for r in rows]) - BAUMGARTE_KD * (a @ v)
            Minv_at = M.solve(a.T)
            S = SPDSolver(a @ Minv_at, "the plant's a M⁻¹ aᵀ")
            return free + Minv_at @ S.solve(gamma - a @ free)
        if not self.cms:
            return pin.aba(self.model, self.data, q, v, tau)
        return pin.constraintDynamics(self.model, self.data, q, v, tau, self.cms, self.cds, self.prox)

    def forces(self) -> np.ndarray:
        """Closure forces on frame a (−f on frame b), world axes: Pinocchio's λ is in joint 1's frame."""
        out = []
        for i, cm in enumerate(self.cms):
            R = (self.data.oMi[cm.joint1_id] * cm.joint1_placement).rotation
            out.append(R @ self.data.lambda_c[3 * i: 3 * i + 3])
        return np.concatenate(out)

    def gaps(self, q) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([np.linalg.norm(self.data.oMf[a].translation - self.data.oMf[b].translation)
                         for a, b in self._frames])


    @property
    def n_constraints(self) -> int:
        return len(self.cms)


class _FrictionalPlant:
    """Unilateral point contacts with Coulomb friction, time-stepped at velocity level.

    The free velocity ``v_f = v + h aba(q, v, τ)``; Pinocchio's ADMM solver then finds the contact
    impulses ``p`` — in the friction cones, complementary with separation — for the Delassus
    operator of the point contacts, and ``v⁺ = v_f + M⁻¹ Jᵀ p``. A contact whose point is above its
    plane (gap ``φ > 0``) acts only if it would reach it within the step (``φ/h`` is added to its
    normal velocity). Pinocchio expresses a point contact (velocity, impulse, the cone's axis z) in
    the frame of its first joint's placement, ``J = −R₁ᵀ J_point``; that frame is re-oriented every
    step so that its z is ``−n`` (z velocity = separation), and the force on the robot is ``−R₁ p / h``.
    """

    def __init__(self, robot: Robot) -> None:
        if robot.loop_closures or robot.nonholonomic:
            raise DefinitionError(f"plant {robot.name!r}: frictional contacts with loop closures or nonholonomic "
                                  "constraints are not supported")
        self.robot, self.model, self.data = robot, robot.model, robot.model.createData()
        self.contacts = contacts_of(robot)
        self._fids = [robot.frame_id(c.frame) for c in self.contacts]
        self._solver = pin.ADMMConstraintSolver(3 * len(self.contacts))
        self._settings = pin.ADMMSolverSettings()
        self._settings.absolute_feasibility_tol = 1e-9
        self._settings.absolute_complementarity_tol = 1e-9
        self._settings.max_iterations = ADMM_MAX_ITER
        self._forces = np.zeros(3 * len(self.contacts))

    @property
    def n_constraints(self) -> int:
        return len(self.contacts)

    def _constraints(self):
        cms, cds, rotations = pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData(), []
        for c, fid in zip(self.contacts, self._fids):
            fr = self.model.frames[fid]
            R_world = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), -c.normal).matrix()
            R_local = self.data.oMi[fr.parentJoint].rotation.T @ R_world
            local = fr.placement.act(c.offset)  # the contact point in its joint's frame
            # Pinocchio measures the relative velocity at the second placement: put it where the
            # robot's point is now (on the plane's side of the gap), so both placements coincide
            here = self.data.oMi[fr.parentJoint].act(local)
            anchor = here - (c.normal @ (here - c.point)) * c.normal
            pc = pin.PointContactConstraintModel(self.model, fr.parentJoint, pin.SE3(R_local, local),
                                                 0, pin.SE3(np.eye(3), anchor))
            pc.setFriction(c.mu)
            cm = pin.ConstraintModel(pc)
            cms.append(cm)
            cds.append(cm.createData())
            rotations.append(R_world)
        return cms, cds, rotations

    def step(self, q, v, tau, h):
        model, data = self.model, self.data
        v_free = v + h * pin.aba(model, data, q, v, tau)
        pin.crba(model, data, q)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        cms, cds, rotations = self._constraints()
        blocks = []
        for cm, cd in zip(cms, cds):
            cm.calc(model, data, cd)
            blocks.append(cm.jacobian(model, data, cd))
        J = np.vstack(blocks)
        g = J @ v_free
        for i, c in enumerate(self.contacts):
            g[3 * i + 2] += max(self._gap(i, c), 0.0) / h
        chol = pin.ConstraintCholeskyDecomposition(model, data, cms, cds)
        chol.compute(model, data, cms, cds, 1e-10)
        result = pin.ADMMSolverResult()
        self._solver.solve(chol.getDelassusOperatorCholeskyExpression(), g, cms, cds, self._settings, result)
        worst = max(result.primal_feasibility, result.dual_feasibility, result.complementarity)
        if not (result.converged or worst <= ADMM_ACCEPT):
            raise PlantError(f"plant {self.robot.name!r}: the contact solver (ADMM) did not converge "
                                 f"({result.iterations} iterations; primal {result.primal_feasibility:.2g}, dual "
                                 f"{result.dual_feasibility:.2g}, complementarity {result.complementarity:.2g})")
        impulse = np.asarray(result.retrieveConstraintImpulses())
        M = np.triu(data.M) + np.triu(data.M, 1).T
        v_next = v_free + np.linalg.solve(M, J.T @ impulse)
        self._forces = np.concatenate([-R @ impulse[3 * i:3 * i + 3] / h for i, R in enumerate(rotations)])
        return pin.integrate(model, q, h * v_next), v_next

    def _gap(self, i: int, c) -> float:
        return float(c.normal @ (self.data.oMf[self._fids[i]].act(c.offset) - c.point))

    def forces(self) -> np.ndarray:
        """Force of each contact on the robot's frame (world axes) over the last step."""
        return self._forces.copy()

    def gaps(self, q) -> np.ndarray:
        """Signed distance of each contact point above its plane [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self._gap(i, c) for i, c in enumerate(self.contacts)])


#: How far a contact point may start inside its surface [m] (rounding of a start "on the floor").
START_PENETRATION = 1e-3
#: Times closer than this are the same instant [s] (step times are ``k · dt`` in floating point).
TIME_EPS = 1e-9


@dataclass
class Push:
    """An external force ``force`` [N, world axes] on the origin of ``frame`` from ``start`` for
    ``duration`` seconds — part of the plant, unknown to the controller."""

    frame: str
    force: np.ndarray
    start: float
    duration: float

    def __post_init__(self) -> None:
        if not isinstance(self.frame, str) or not self.frame:
            raise DefinitionError(f"a push needs the name of the frame it acts on, got {self.frame!r:.80}")
        self.force = as_vector(self.force, 3, f"push on {self.frame!r}: force [N]")
        self.start = as_scalar(self.start, f"push on {self.frame!r}: start [s]", lo=0.0)
        self.duration = as_scalar(self.duration, f"push on {self.frame!r}: duration [s]", lo=0.0, lo_open=True)

    def torque(self, plant: Robot, data, q: np.ndarray, t: float) -> np.ndarray | None:
        """``Jᵀ F`` while the push acts at ``t`` (``start ≤ t < start + duration``, each side to
        :data:`TIME_EPS`: step times ``k·dt`` land on the ends only up to rounding), else None."""
        if not self.start - TIME_EPS <= t < self.start + self.duration - TIME_EPS:
            return None
        J = pin.computeFrameJacobian(plant.model, data, q, plant.frame_id(self.frame), pin.LOCAL_WORLD_ALIGNED)
        return J[:3].T @ self.force


def _step_contacts(plant: _FrictionalPlant | MujocoDynamics, q, v, tau, h):
    return plant.step(q, v, tau, h)


def _step_euler(plant: _Plant, q, v, tau, h):
    v = v + h * plant.acceleration(q, v, tau)
    return pin.integrate(plant.model, q, h * v), v


def _step_rk4(plant: _Plant, q, v, tau, h):
    """The classical Runge–Kutta step on ``(q, v)``, each stage's configuration reached by
    ``pinocchio.integrate`` (the manifold's exponential) from ``q``."""
    model, half = plant.model, 0.5 * h
    a1 = plant.acceleration(q, v, tau)
    v2 = v + half * a1
    a2 = plant.acceleration(pin.integrate(model, q, half * v), v2, tau)
    v3 = v + half * a2
    a3 = plant.acceleration(pin.integrate(model, q, half * v2), v3, tau)
    v4 = v + h * a3
    a4 = plant.acceleration(pin.integrate(model, q, h * v3), v4, tau)
    dq, v_next = kernels.rk4_combine(h, v, v2, v3, v4, a1, a2, a3, a4)
    return pin.integrate(model, q, dq), v_next


def simulate(
    controller: Controller,
    duration: float,
    *,
    plant: Robot | None = None,
    q0=None,
    v0=None,
    dt: float = 1e-3,
    control_dt: float | None = None,
    integrator: str = "euler",
    sensor_noise: tuple[float, float] = (0.0, 0.0),
    seed: int = 0,
    progress: bool = False,
    pushes: list[Push] | None = None,
    events: list[tuple[float, Callable[[Controller, float], None]]] | None = None,
) -> SimulationResult:
    """Run ``controller`` in closed loop on ``plant`` for ``duration`` seconds.

    Parameters
    ----------
    plant: the true robot (default: the controller's own model, i.e. a perfect model).
    q0, v0: initial state (default: the plant's rest posture, at rest).
    dt: integration step; control_dt: control period (default ``dt``; a multiple of ``dt``).
    integrator: ``"euler"`` (semi-implicit) or ``"rk4"``.
    sensor_noise: standard deviations (rad, rad/s) of Gaussian noise on the measured q and v.
    progress: show a progress bar (tqdm), only where stderr is a terminal.
    pushes: external forces on the plant (:class:`Push`), unknown to the controller.
    events: ``(t, action)`` pairs; ``action(controller, t)`` runs before the first tick at or after
    ``t`` (e.g. ``lambda c, t: c.remove_contact("right", t, 0.1)``).
    """
    if not isinstance(controller, Controller):
        raise DefinitionError(f"simulate() needs a gaussqp.Controller, got {type(controller).__name__}")
    if plant is not None and not isinstance(plant, Robot):
        raise DefinitionError(f"plant must be a gaussqp.Robot, got {type(plant).__name__}")
    duration = as_scalar(duration, "simulate: duration [s]", lo=0.0, lo_open=True)
    dt = as_scalar(dt, "simulate: dt [s]", lo=0.0, lo_open=True)
    control_dt = dt if control_dt is None else as_scalar(control_dt, "simulate: control_dt [s]", lo=0.0, lo_open=True)
    plant = controller.robot if plant is None else plant
    # a plant with an environment attached (environment.Surface) carries extra, unactuated DOFs
    # after the robot's; the controller sees the robot's part of the state
    body = body_of(plant)
    nq_c, nv_c = controller.robot.nq, controller.robot.nv
    if body.nv != nv_c or body.nq != nq_c or plant.nu != controller.robot.nu:
        raise DefinitionError(f"plant {plant.name!r} and controller model {controller.robot.name!r} differ in size: nq "
                              f"{body.nq} / {nq_c}, nv {body.nv} / {nv_c}, actuators {plant.nu} / {controller.robot.nu}")
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise DefinitionError(f"unknown integrator {integrator!r}; choose one of {INTEGRATORS}")
    ratio = int(round(control_dt / dt))
    if ratio < 1 or abs(ratio * dt - control_dt) > 1e-9 * control_dt:
        raise DefinitionError(f"control_dt must be a multiple of dt (got dt = {dt:g} s, control_dt = {control_dt:g} s)")
    n_ticks = tick_count(duration, control_dt, plant)
    if not isinstance(progress, (bool, np.bool_)):
        raise DefinitionError(f"simulate: progress must be True or False, got {progress!r:.80}")
    if not isinstance(sensor_noise, (tuple, list)) or len(sensor_noise) != 2:
        raise ShapeError(f"simulate: sensor_noise is (sigma_q [rad], sigma_v [rad/s]), got {sensor_noise!r}")
    sq, sv = (as_scalar(x, "simulate: sensor_noise", lo=0.0) for x in sensor_noise)
    step: Callable = _step_euler if integrator == "euler" else _step_rk4
    dynamics: _Plant | _FrictionalPlant | MujocoDynamics
    if isinstance(plant, MujocoPlant):  # MuJoCo steps the robot (and its contacts) itself
        dynamics, step = plant.dynamics(dt, integrator), _step_contacts
    elif contacts_of(plant):
        if integrator != "euler":
            raise DefinitionError("frictional contacts are time-stepped at velocity level: use integrator='euler'")
        dynamics = _FrictionalPlant(plant)
        step = _step_contacts
    else:
        dynamics = _Plant(plant)
    q = plant.q_rest.copy() if q0 is None else plant.configuration(q0, "q0").copy()
    v = np.zeros(plant.nv) if v0 is None else as_vector(v0, plant.nv, "v0").copy()
    if isinstance(dynamics, _FrictionalPlant):  # a start inside the floor or table: refused, not held there
        gaps = dynamics.gaps(q)
        if gaps.size and gaps.min() < -START_PENETRATION:
            worst = contacts_of(plant)[int(np.argmin(gaps))]
            raise DefinitionError(f"simulate: at the start, contact point {worst.offset.round(3).tolist()} of "
                                  f"{worst.group or worst.frame!r} is {-gaps.min():.3g} m inside the surface it rests on "
                                  f"(at most {START_PENETRATION:g} m): raise the surface or the robot (q0)")
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise DefinitionError(f"simulate: seed must be a whole number >= 0, got {seed!r:.80}")
    rng = np.random.default_rng(seed)
    if pushes is not None and (isinstance(pushes, (str, bytes, Push)) or not hasattr(pushes, "__iter__")):
        raise DefinitionError(f"simulate: pushes must be a list of gaussqp.sim.Push, got {pushes!r:.80}")
    pushes = list(pushes or [])
    for push in pushes:
        if not isinstance(push, Push):
            raise DefinitionError(f"pushes must be gaussqp.sim.Push objects, got {type(push).__name__}")
        plant.frame_id(push.frame)
    push_data = plant.model.createData()
    log_t, log_q, log_v, log_u = (np.empty(n_ticks), np.empty((n_ticks, plant.nq)),
                                  np.empty((n_ticks, plant.nv)), np.empty((n_ticks, plant.nu)))
    closed = dynamics.n_constraints > 0
    touching = body is not plant or bool(contacts_of(plant))  # the plant reports a contact force
    log_f = np.empty((n_ticks, 3 * dynamics.n_constraints))  # (no columns without closures: not returned)
    log_gap = np.empty((n_ticks, dynamics.n_constraints))
    ticks = range(n_ticks)
    if progress and sys.stderr.isatty():  # a progress bar in a log file is noise
        from tqdm import tqdm

        ticks = tqdm(ticks, desc=f"simulate {controller.metric.name}", unit="tick", leave=False)
    from_commands = sq == 0 and sv == 0 and same_kinematics(controller.robot, body)
    sensed = None  # contact force F_C the robot exerts (last closure = the environment), one tick old
    logged: list = []
    recorder = Recorder(n_ticks, controller.tasks, controller.robot.nv)
    names = [t.name for t in controller.tasks]  # (an event may add or remove a task: then re-evaluated below)
    qp_ticks = 0  # ticks whose command came from a QP backend, not the closed form
    start = time.perf_counter()
    pending = sorted(_checked_events(events), key=lambda ev: ev[0])
    controller.reset()  # a new run: its clock starts again (events at its times are not "in the past"), cold
    for k in ticks:
        t = k * control_dt
        while pending and pending[0][0] <= t + 1e-12:
            try:
                pending.pop(0)[1](controller, t)
            except GaussQPError as exc:  # an event the controller refuses (a contact it does not have …)
                exc.t = t
                raise
        q_body, v_body = (q, v) if body is plant else (q[:nq_c], v[:nv_c])
        q_meas = q_body if sq == 0 else pin.integrate(body.model, q_body, rng.normal(0.0, sq, nv_c))
        v_meas = v_body if sv == 0 else v_body + rng.normal(0.0, sv, nv_c)
        if touching and sensed is None:
            sensed = np.zeros(3)  # nothing measured before the first step
        try:
            cmd = controller.compute(q_meas, v_meas, t, sensed)
        except GaussQPError as exc:
            exc.t = t  # when, in simulated time, the controller gave up
            raise
        u = cmd.u
        recorder.record(k, cmd)
        qp_ticks += cmd.path != "closed-form"
        log_t[k], log_q[k], log_v[k], log_u[k] = t, q, v, u
        if from_commands:
            logged.append(cmd.equations)
        tau = u if plant.fully_actuated else plant.D @ u
        if closed:
            log_gap[k] = dynamics.gaps(q)
        for sub in range(ratio):
            tau_k = tau
            for push in pushes:
                extra = push.torque(plant, push_data, q, t + sub * dt)
                tau_k = tau_k if extra is None else tau_k + extra
            try:
                q, v = step(dynamics, q, v, tau_k, dt)
            except GaussQPError as exc:
                exc.t = t + sub * dt  # when, in simulated time, the plant gave up
                exc.args = (f"at t = {exc.t:.4g} s: {exc.args[0]}",) + exc.args[1:]
                raise
        if closed:
            log_f[k] = dynamics.forces()
            if touching:
                sensed = -log_f[k, -3:]  # the surface pushes the hand with f; the hand pushes with −f
        if not (all_finite(q) and all_finite(v)):
            blown = PlantError(f"plant state became non-finite at t = {t + control_dt:g} s "
                                   f"({controller!r}); the closed loop is unstable")
            blown.t = t + control_dt
            raise blown
    wall = time.perf_counter() - start
    if from_commands and all(len(eqs) == len(controller.tasks) for eqs in logged) and \
            [t.name for t in controller.tasks] == names:
        pos = {task.name: np.array([eqs[i].position for eqs in logged]) for i, task in enumerate(controller.tasks)}
        tgt = {task.name: np.array([eqs[i].target for eqs in logged]) for i, task in enumerate(controller.tasks)}
    else:
        pos, tgt = _task_logs(controller, body, log_t, log_q[:, :nq_c], log_v[:, :nv_c])
    meta = {"robot": plant.name, "controller_model": controller.robot.name, "metric": controller.metric.name,
            "duration": duration, "dt": dt, "control_dt": control_dt, "integrator": integrator,
            "sensor_noise": [sq, sv], "seed": seed, "qp_share": qp_ticks / n_ticks,
            "task_units": {task.name: task.unit for task in controller.tasks},
            "actuator_unit": controller.robot.actuator_unit, "paths": recorder.paths,
            "active_ticks": recorder.active, "u_min": _bounds(controller.robot.u_min), "u_max": _bounds(controller.robot.u_max)}
    if isinstance(dynamics, MujocoDynamics):
        meta["mujoco"] = dynamics.settings
    return SimulationResult(log_t, log_q, log_v, log_u, pos, tgt, wall, meta, log_f if closed else None,
                            log_gap if closed else None, recorder.arrays)


def _bounds(x: np.ndarray) -> list:
    """Actuator bounds for the run's settings (JSON): numbers, ``None`` for an unbounded side."""
    return [float(b) if np.isfinite(b) else None for b in x]


def _checked_events(events) -> list[tuple[float, Callable]]:
    """``events`` as ``(t, action)`` pairs with ``t`` a finite time >= 0 [s] and ``action`` callable as
    ``action(controller, t)``; a :class:`DefinitionError` naming the misfit event otherwise."""
    if events is None:
        return []
    if isinstance(events, (str, bytes, dict)) or not hasattr(events, "__iter__"):
        raise DefinitionError(f"simulate: events must be a list of (t, action) pairs, got {events!r:.80}")
    out = []
    for i, event in enumerate(events):
        if not isinstance(event, (tuple, list)) or len(event) != 2:
            raise DefinitionError(f"simulate: events[{i}] must be a (t, action) pair, got {event!r:.80}")
        t = as_scalar(event[0], f"simulate: events[{i}] time t [s]", lo=0.0)
        if not callable(event[1]):
            raise DefinitionError(f"simulate: events[{i}] action must be callable as action(controller, t), "
                                  f"got {event[1]!r:.80} ({type(event[1]).__name__})")
        out.append((t, event[1]))
    return out


def tick_count(duration: float, control_dt: float, plant: Robot) -> int:
    """Control ticks in ``duration``; :class:`DefinitionError` unless at least one and the logs fit
    in :data:`MAX_LOG_BYTES`."""
    n_ticks = int(round(duration / control_dt))
    log_bytes = 8 * n_ticks * (plant.nq + plant.nv + plant.nu + 1)
    if n_ticks < 1 or log_bytes > MAX_LOG_BYTES:
        raise DefinitionError(f"simulate: {duration:g} s at control_dt = {control_dt:g} s is {n_ticks:,} ticks "
                            f"({log_bytes / 2**30:.3g} GiB of logs); need between 1 tick and "
                            f"{MAX_LOG_BYTES / 2**30:g} GiB")
    return n_ticks


def same_kinematics(a: Robot, b: Robot) -> bool:
    """Whether two robots share joints, joint placements and frames (inertias may differ)."""
    ma, mb = a.model, b.model
    if (ma.nq, ma.nv, ma.njoints, ma.nframes) != (mb.nq, mb.nv, mb.njoints, mb.nframes):
        return False
    joints = all(ja.shortname() == jb.shortname() and pa.isApprox(pb, 1e-12)
                 for ja, jb, pa, pb in zip(ma.joints, mb.joints, ma.jointPlacements, mb.jointPlacements))
    return joints and all(fa.parentJoint == fb.parentJoint and fa.placement.isApprox(fb.placement, 1e-12)
                          for fa, fb in zip(ma.frames, mb.frames))


def _task_logs(controller: Controller, plant: Robot, t, q, v):
    """Each task's position and target along the run, evaluated on the plant's true state."""
    pos: dict[str, list] = {task.name: [] for task in controller.tasks}
    tgt: dict[str, list] = {task.name: [] for task in controller.tasks}
    for tk, qk, vk in zip(t, q, v):
        state = plant.update(qk, vk)
        for task in controller.tasks:
            eq = task.evaluate(state, float(tk))
            pos[task.name].append(eq.position)
            tgt[task.name].append(eq.target)
    return {k: np.array(x) for k, x in pos.items()}, {k: np.array(x) for k, x in tgt.items()}


#: A sole supports the robot (for :func:`contact_report`'s CoP margin while supporting) when it
#: carries at least this share of the floor's total normal force.
SUPPORT_SHARE = 0.25


def contact_report(result: SimulationResult, plant: Robot, loaded: float = 1.0) -> dict:
    """What a legged robot's feet did in a run on an :class:`~gaussqp.environment.Floor`
    (plant contacts grouped by sole): per sole, the smallest total normal force while loaded
    (> ``loaded`` N) [N], the largest horizontal slip of the sole frame within one stance (a
    stretch of ticks it is loaded, from where that stance began) [m], the number of stances,
    the smallest centre-of-pressure margin to the sole's edge while loaded [m] — and while it
    supports the robot (carries at least :data:`SUPPORT_SHARE` of the floor's normal force: a foot
    rolling onto its edge as it lands or lifts off left out) —, ``None`` for a point foot (one
    contact point: no area, no margin); and whether the robot fell (its base below 60 % of its
    start height, or no sole loaded at some tick).
    """
    contacts = contacts_of(plant)
    if result.constraint_forces is None or not contacts:
        raise DefinitionError("contact_report needs a run on a plant with frictional contacts (a Floor)")
    normals = result.constraint_forces.reshape(len(result.t), len(contacts), 3) @ np.array([0.0, 0.0, 1.0])
    groups = dict.fromkeys(c.group or c.frame for c in contacts)
    data = plant.model.createData()
    report: dict = {"soles": {}}
    for group in groups:
        idx = [i for i, c in enumerate(contacts) if (c.group or c.frame) == group]
        fid = plant.frame_id(contacts[idx[0]].frame)
        total = normals[:, idx].sum(axis=1)
        on = total > loaded
        support = total >= SUPPORT_SHARE * normals.sum(axis=1)
        margins, supporting = [], []
        offsets = np.array([contacts[i].offset for i in idx])
        half = np.abs(offsets).max(axis=0)[:2]
        slip, first, stances = 0.0, None, 0
        for k in range(len(result.t)):
            if not on[k]:
                first = None
                continue
            pin.framesForwardKinematics(plant.model, data, result.q[k])
            p = data.oMf[fid].translation[:2]
            if first is None:  # a stance begins
                first, stances = p.copy(), stances + 1
            slip = max(slip, float(np.linalg.norm(p - first)))
            if len(idx) == 1:  # a point foot: its centre of pressure is the point
                continue
            cop = (normals[k, idx] @ offsets[:, :2]) / total[k]
            margins.append(float(np.min(half - np.abs(cop))))
            if support[k]:
                supporting.append(margins[-1])
        report["soles"][group] = {"min_normal_force_n": float(total[on].min()) if on.any() else 0.0,
                                  "loaded_share": float(on.mean()), "max_slip_m": slip, "stances": stances,
                                  "contact_points": len(idx),
                                  "min_cop_margin_m": float(min(margins)) if margins else None,
                                  "min_cop_margin_support_m": float(min(supporting)) if supporting else None}
    base_z = result.q[:, 2]
    airborne = bool(np.any(normals.sum(axis=1) <= loaded))
    report["fell"] = bool(base_z.min() < 0.6 * base_z[0] or airborne)
    report["min_base_height_m"] = float(base_z.min())
    return report

"""MuJoCo as a plant: the robot's URDF through MuJoCo's compiler, stepped by MuJoCo, seen by the
controller in Pinocchio's coordinates.

``simulate(controller, duration, plant=MujocoPlant(robot))`` runs the controller on MuJoCo instead
of gaussqp's own plants (``aba`` / ``constraintDynamics`` / the ADMM floor). ``robot`` is a
:class:`~gaussqp.Robot` — an arm (a fixed base) or a floating base standing on an
:class:`~gaussqp.environment.Floor` (a :class:`~gaussqp.environment.Plant` with frictional contacts);
its Pinocchio model stays the plant's reference for everything the controller and the logs read.
A closed chain (loop closures), a :class:`~gaussqp.environment.Surface` (a bilateral plane
through a carriage) and a nonholonomic base are refused, with the reason (:func:`unsupported`).

The MuJoCo model
----------------
* **Kinematics** from the robot's URDF (``urdf=``, or the shipped / example-robot-data robot named
  by the first word of ``robot.name``), read by MuJoCo's own URDF compiler with every ``<visual>``
  and ``<collision>`` element stripped (no meshes to resolve; the robot collides only through the
  feet below) and everything but links and joints dropped (``<gazebo>``, ``<transmission>``).
  Joints locked in the Pinocchio model (the Panda's fingers) are removed and their bodies placed
  where Pinocchio locked them; a mimic joint's equality goes with them. A free joint is added on the
  root body of a floating base (frame not re-aligned to the inertia: ``align="false"``). The two
  kinematics are compared at construction on two states (body frames within 1e-9 m / 1e-9).
* **Inertias** (``inertia="model"``, the default) written from the Pinocchio model body by body —
  so a payload (:meth:`Robot.with_payload`), a perturbed model or a locked joint is simulated as
  the Pinocchio plant would; ``inertia="urdf"`` keeps MuJoCo's own reading of the URDF's
  ``<inertial>`` elements (an independent check of both parsers: M agrees to 1e-15 for the panda
  and Talos with MuJoCo 4.1, once the locked fingers sit where Pinocchio locked them).
* **Joints**: damping, dry friction and springs zeroed and position limits off, rotor
  ``armature`` copied from ``model.armature`` — the Pinocchio plant (``aba``) has none of the first
  and the same rotor inertia (``joint_limits=True`` turns MuJoCo's soft limits on). Gravity is the
  model's.
* **Actuation**: the command ``τ = D u`` (plus any :class:`~gaussqp.sim.Push`) enters as MuJoCo's
  applied generalised force, mapped to MuJoCo's coordinates (``qfrc_applied``); actuator bounds are
  the controller's to respect, as for the other plants.
* **Contacts** (a Floor's sole and point-foot contacts, or a Table's): one plane per surface
  (``<geom type="plane">`` through its point, along its normal) and, per sole, a box of the
  sole's length × width (1 cm thick, its bottom face on the sole frame's z = 0) fixed to the
  ankle; per point foot, a sphere (the robot's foot radius from :data:`gaussqp.robot.POINT_FEET`,
  go2's 0.023 m, else :data:`FOOT_RADIUS`) whose lowest point in the rest posture is the contact
  point. Only feet and surfaces collide (``contype``/``conaffinity``).

State mapping (:class:`StateMap`)
---------------------------------
Joints are matched by name (MuJoCo orders Talos's torso before its legs; Pinocchio the legs
first). The free-flyer's quaternion is ``x y z w`` in Pinocchio and ``w x y z`` in MuJoCo; its
linear velocity is in the base frame in Pinocchio and in world axes in MuJoCo (angular velocity in
the base frame in both): ``v_mj = T v`` with ``T = blockdiag(R, I)`` (permuted), forces
``τ_mj = T τ`` (``T⁻ᵀ = T``), and ``M = Tᵀ M_mj T``, ``h = Tᵀ (h_mj + M_mj Ṫ v)`` with
``Ṫ v = (R (ω × v_lin), 0)`` — checked by ``tests/test_mujoco.py`` on random states (M and h agree
to 2e-15 relative with MuJoCo 4.1, 3e-8 with MuJoCo 3.3, whose compiler diagonalises inertias less
precisely). A continuous (unbounded) joint's ``(cos, sin)`` is MuJoCo's angle.

Contact parameters, and why
---------------------------
Measured on ``talos_com_sway`` (2 s) and ``talos_shift_and_step`` (6 s, a foot lifted and put
down), against the own rigid floor (slip 0.07 mm; the stepping foot's RMS error 0.13 mm):

* **timestep** = ``simulate``'s ``dt`` (1 ms in the scenarios), the same step as the own plants.
* **integrator**: ``simulate``'s — ``"euler"`` is MuJoCo's semi-implicit Euler (with no joint
  damping it is exactly the own plants' ``v ← v + h q̈; q ← q ⊕ h v``: the panda's figure eight
  agrees to rounding), ``"rk4"`` MuJoCo's RK4 (agrees with the own RK4 plant to 4e-16 rad);
  ``integrator=`` overrides it with a MuJoCo name (``"implicitfast"`` …).
* **cone** elliptic (:data:`CONE`): the exact Coulomb cone ``‖f_t‖ ≤ μ f_n`` the own floor's
  ADMM solves; MuJoCo's Newton solver (``tolerance`` 1e-10) handles it. A pyramid slipped 0.23 mm
  in the sway (elliptic 0.06 mm) and spread the force unevenly (smallest sole force 206 N, not 397 N).
* **condim** 3: point friction at each contact, no torsional or rolling friction — the own floor's
  model (a sole resists yaw through its corners' friction, not through a torsional term).
* **friction** ``μ`` = the contact's (the floor's) on both geoms.
* **solref** ``(0.002, 1)`` (:data:`SOLREF`): critically damped with a 2 ms time constant, two
  steps at 1 ms — the stiffest MuJoCo accepts (it raises a smaller one to 2 × timestep itself) and
  the closest to the own rigid floor: sway slip 0.06 mm, penetration 0.01 mm; the stepping foot
  0.31 mm RMS. 4 ms gave 0.19 mm of slip and 0.87 mm on the foot; MuJoCo's defaults (0.02 s, and
  the default solimp and impratio) 1.3 mm of slip, 0.8–2.3 mm of penetration and 9.4 mm on the
  foot (it lands on a spring).
* **solimp** ``(0.95, 0.99, 0.001, 0.5, 2)`` (:data:`SOLIMP`): impedance from 0.95 to 0.99 over
  the first millimetre of penetration, harder than the default (0.9, 0.95, 0.001).
* **impratio** 10 (:data:`IMPRATIO`): friction rows 10× less soft than the normal one (an elliptic
  cone's option against creep); measured effect small here (sway slip 0.063 mm against 0.077 mm
  with 1).
* **margin** 1 µm (:data:`MARGIN`): a contact acts from 1 µm apart, so a foot that starts a
  fraction of a micrometre above its surface stands on it — as the own floor, whose contact acts
  when the point would reach the plane within the step. Without it g1_walk (its base height
  written to 6 decimals: the soles 0.23 µm up) dropped for one step, the first tick had no contact
  force (``contact_report``'s "fell"), and the landing rocked the soles (0.33 mm corner
  penetration, the CoP on a sole's edge); with it the start is the own floor's (smallest sole
  force 146.8 N on both plants). On Talos it changes little: sway slip 0.063 mm either way,
  penetration 0.0084 → 0.0065 mm, smallest sole force 397 → 404 N, the stepping foot 0.311 →
  0.314 mm RMS.

Contact forces are read back after each control tick's last step (``mj_contactForce``, rotated to
world axes) and handed to the log per :class:`~gaussqp.environment.FrictionalContact` — a sole's
MuJoCo contacts spread onto its four corners by bilinear weights of where they act, which keeps
each sole's net force and centre of pressure exactly (the yaw torque about the CoP is not
represented) — so that :func:`gaussqp.sim.contact_report` works as on the own floor.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .environment import FrictionalContact, Plant, body_of, contacts_of
from .errors import DefinitionError, GaussQPError, PlantError, UnknownRobotError
from .robot import POINT_FEET, Robot, shipped_robot_path

#: Contact time constant [s] and damping ratio (MuJoCo ``solref``).
SOLREF = (0.002, 1.0)
#: Contact impedance (MuJoCo ``solimp``: d0, d_width, width [m], midpoint, power).
SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: Distance [m] below which a contact acts (MuJoCo ``margin``): a foot this close to its surface is touching it.
MARGIN = 1e-6
#: Friction cone.
CONE = "elliptic"
#: Ratio of frictional to normal constraint impedance (MuJoCo ``impratio``).
IMPRATIO = 10.0
#: Radius of the sphere of a point foot [m] (a robot of :data:`gaussqp.robot.POINT_FEET` gets its own).
FOOT_RADIUS = 0.02
#: Thickness of a sole's box [m].
SOLE_THICKNESS = 0.01
#: How closely the MuJoCo model's body frames must match Pinocchio's joint frames [m, and rotation].
KINEMATICS_TOL = 1e-9
#: MuJoCo integrators by name; simulate's ``"euler"`` / ``"rk4"`` map to the first two.
INTEGRATORS = {"euler": "mjINT_EULER", "rk4": "mjINT_RK4", "implicit": "mjINT_IMPLICIT",
               "implicitfast": "mjINT_IMPLICITFAST"}
INSTALL_HINT = 'pip install "gaussqp[mujoco]"'
#: The oldest MuJoCo this plant runs on (checked: 3.3.0 and 4.1.0; 3.2 lacks parts of ``MjSpec``).
MUJOCO_MIN = (3, 3)


class MujocoMissingError(GaussQPError, ImportError):
    """MuJoCo (the optional dependency ``gaussqp[mujoco]``) is not installed."""


def import_mujoco():
    """The ``mujoco`` module, or a :class:`MujocoMissingError` saying how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise MujocoMissingError(f"the MuJoCo plant needs MuJoCo, which is not installed ({exc}): {INSTALL_HINT}") from None
    version = tuple(int(part) for part in mujoco.__version__.split(".")[:2] if part.isdigit())
    if version < MUJOCO_MIN:
        raise MujocoMissingError(f"the MuJoCo plant needs MuJoCo >= {'.'.join(map(str, MUJOCO_MIN))} (its MjSpec "
                                 f"editing), found {mujoco.__version__}: {INSTALL_HINT}")
    return mujoco


def urdf_path(name: str) -> Path:
    """The URDF of a robot gaussqp loads by ``name`` (shipped, or from example-robot-data)."""
    shipped = shipped_robot_path(name)
    if shipped is not None:
        return shipped
    import example_robot_data

    loader = example_robot_data.ROBOTS.get(name)
    if loader is None or not getattr(loader, "urdf_filename", ""):
        raise UnknownRobotError(f"no URDF known for robot {name!r}: pass MujocoPlant(robot, urdf=PATH)")
    relative = str(Path(loader.path) / loader.urdf_subpath / loader.urdf_filename)
    return Path(example_robot_data.getModelPath(relative)) / relative


def stripped_urdf(path: Path) -> str:
    """The URDF at ``path`` with its ``<visual>`` and ``<collision>`` elements removed and only its
    links and joints kept (no meshes for MuJoCo's compiler to find); a ``<limit>`` whose lower and
    upper bounds are equal (no range) loses both."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise UnknownRobotError(f"cannot read URDF {path}: {exc}") from None
    for element in list(root):
        if element.tag not in ("link", "joint"):
            root.remove(element)
    for link in root.iter("link"):
        for element in [e for e in link if e.tag in ("visual", "collision")]:
            link.remove(element)
    for limit in root.iter("limit"):  # lower = upper: no range (MuJoCo ignores it, and logs a warning to a file)
        if limit.get("lower") is not None and limit.get("lower") == limit.get("upper"):
            del limit.attrib["lower"], limit.attrib["upper"]
    return ET.tostring(root, encoding="unicode")


def unsupported(robot: Robot) -> str | None:
    """Why :class:`MujocoPlant` cannot simulate ``robot`` (a sentence naming the feature), or ``None``.

    Refused: a :class:`~gaussqp.environment.Surface` (the own plant adds a carriage of two prismatic
    joints and closes the frame onto it: a bilateral, frictionless contact this plant has no model
    of) and a loop closure (two frames held together by Pinocchio's constraint dynamics; MuJoCo's
    URDF compiler reads an open chain and this plant adds no equality constraints) and a nonholonomic
    constraint (:class:`~gaussqp.constraints.DifferentialDrive`'s rolling without slipping)."""
    if body_of(robot) is not robot:
        frame, carriage = robot.loop_closures[-1]
        surface = carriage.removesuffix("_carriage")
        return (f"robot {robot.name!r} touches the Surface {surface!r} at {frame!r} through a carriage (two prismatic "
                "joints the own plant adds, the frame closed onto them: a bilateral, frictionless contact); the MuJoCo "
                "plant has no bilateral contact — a Table (unilateral, with friction) or the own plant can run it")
    if robot.nonholonomic:
        names = ", ".join(type(c).__name__ + (f" {c.name!r}" if getattr(c, "name", "") else "") for c in robot.nonholonomic)
        return (f"robot {robot.name!r} has nonholonomic constraints ({names}: rolling without slipping, rows on the "
                "velocity the own plant meets by Gauss's principle); the MuJoCo plant has no such rows, its base would "
                "slide freely — run it on its own plant")
    if robot.loop_closures:
        pairs = ", ".join(f"{a!r} = {b!r}" for a, b in robot.loop_closures)
        return (f"robot {robot.name!r} is a closed chain (loop closure {pairs}, held by Pinocchio's constraint dynamics "
                "in the own plant); the MuJoCo plant takes open chains only (MuJoCo's URDF compiler reads the tree, and "
                "no equality constraint closes the loop) — run it on its own plant")
    return None


def _wxyz(rotation: np.ndarray) -> np.ndarray:
    """MuJoCo's ``w x y z`` quaternion of a rotation matrix."""
    x, y, z, w = pin.Quaternion(rotation).coeffs()
    return np.array([w, x, y, z])


class StateMap:
    """Pinocchio's ``(q, v)`` ↔ MuJoCo's ``(qpos, qvel)``, generalised forces, ``M`` and ``h``, joint by name.

    Pinocchio joints may be a free-flyer (the root), one-degree-of-freedom revolute or prismatic
    joints, or unbounded revolute ones (``(cos, sin)``); MuJoCo must have exactly those joints.
    """

    def __init__(self, model: pin.Model, mj_model) -> None:
        mujoco = import_mujoco()
        self.nq, self.nv = model.nq, model.nv
        self.mj_nq, self.mj_nv = mj_model.nq, mj_model.nv
        one_pin: list[int] = []
        one_mj: list[int] = []
        ub_pin: list[int] = []
        ub_mj: list[int] = []
        v_pin: list[int] = []
        v_mj: list[int] = []
        self.free: tuple[int, int, int, int] | None = None  # (q index, qpos index, v index, qvel index)
        #: MuJoCo body of each Pinocchio joint (index = joint id; 0 = world)
        self.body_of_joint = [0] * model.njoints
        for j in range(1, model.njoints):
            name = model.names[j]
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise DefinitionError(f"MuJoCo model has no joint {name!r} of the Pinocchio model")
            kind, nq, nv = int(mj_model.jnt_type[jid]), model.nqs[j], model.nvs[j]
            iq, iv = model.idx_qs[j], model.idx_vs[j]
            aq, av = int(mj_model.jnt_qposadr[jid]), int(mj_model.jnt_dofadr[jid])
            self.body_of_joint[j] = int(mj_model.jnt_bodyid[jid])
            if (nq, nv) == (7, 6) and kind == mujoco.mjtJoint.mjJNT_FREE:
                if j != 1:
                    raise DefinitionError(f"joint {name!r}: a free-flyer is supported as the root joint only")
                self.free = (iq, aq, iv, av)
            elif (nq, nv) == (1, 1) and kind in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                one_pin.append(iq)
                one_mj.append(aq)
            elif (nq, nv) == (2, 1) and kind == mujoco.mjtJoint.mjJNT_HINGE:
                ub_pin.append(iq)
                ub_mj.append(aq)
            else:
                raise DefinitionError(f"joint {name!r} ({model.joints[j].shortname()}, nq {nq}, nv {nv}) has no "
                                      f"MuJoCo counterpart here (MuJoCo joint type {kind})")
            v_pin += range(iv, iv + nv)
            v_mj += range(av, av + nv)
        if (len(v_pin), sum(model.nqs[1:])) != (mj_model.nv, model.nq) or mj_model.nv != model.nv:
            raise DefinitionError(f"MuJoCo model (nq {mj_model.nq}, nv {mj_model.nv}) and Pinocchio model "
                                  f"(nq {model.nq}, nv {model.nv}) do not have the same joints")
        self._one = (np.array(one_pin, dtype=np.intp), np.array(one_mj, dtype=np.intp))
        self._ub = (np.array(ub_pin, dtype=np.intp), np.array(ub_mj, dtype=np.intp))
        self._v = (np.array(v_pin, dtype=np.intp), np.array(v_mj, dtype=np.intp))

    def _rotation_pin(self, q: np.ndarray) -> np.ndarray:
        assert self.free is not None
        x, y, z, w = q[self.free[0] + 3:self.free[0] + 7]
        return pin.Quaternion(w, x, y, z).normalized().matrix()

    def to_mujoco(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's ``(qpos, qvel)`` of Pinocchio's ``(q, v)``."""
        qpos, qvel = np.zeros(self.mj_nq), np.zeros(self.mj_nv)
        qpos[self._one[1]] = q[self._one[0]]
        qpos[self._ub[1]] = np.arctan2(q[self._ub[0] + 1], q[self._ub[0]])
        qvel[self._v[1]] = v[self._v[0]]
        if self.free is not None:
            iq, aq, iv, av = self.free
            qpos[aq:aq + 3] = q[iq:iq + 3]
            qpos[aq + 3] = q[iq + 6]
            qpos[aq + 4:aq + 7] = q[iq + 3:iq + 6]
            qvel[av:av + 3] = self._rotation_pin(q) @ v[iv:iv + 3]
        return qpos, qvel

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's ``(q, v)`` of MuJoCo's ``(qpos, qvel)`` (the quaternion normalised)."""
        q, v = np.zeros(self.nq), np.zeros(self.nv)
        q[self._one[0]] = qpos[self._one[1]]
        q[self._ub[0]], q[self._ub[0] + 1] = np.cos(qpos[self._ub[1]]), np.sin(qpos[self._ub[1]])
        v[self._v[0]] = qvel[self._v[1]]
        if self.free is not None:
            iq, aq, iv, av = self.free
            w, x, y, z = qpos[aq + 3:aq + 7] / np.linalg.norm(qpos[aq + 3:aq + 7])
            q[iq:iq + 3] = qpos[aq:aq + 3]
            q[iq + 3:iq + 7] = (x, y, z, w)
            v[iv:iv + 3] = self._rotation_pin(q).T @ qvel[av:av + 3]
        return q, v

    def force_to_mujoco(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """MuJoCo's generalised force doing the same work as Pinocchio's ``tau`` at ``q``."""
        out = np.zeros(self.mj_nv)
        out[self._v[1]] = tau[self._v[0]]
        if self.free is not None:
            _, _, iv, av = self.free
            out[av:av + 3] = self._rotation_pin(q) @ tau[iv:iv + 3]
        return out

    def velocity_matrix(self, q: np.ndarray) -> np.ndarray:
        """``T`` (mj_nv × nv): ``qvel = T v`` at ``q``."""
        T = np.zeros((self.mj_nv, self.nv))
        T[self._v[1], self._v[0]] = 1.0
        if self.free is not None:
            _, _, iv, av = self.free
            T[av:av + 3, iv:iv + 3] = self._rotation_pin(q)
        return T

    def dynamics_to_pinocchio(self, q: np.ndarray, v: np.ndarray, M_mj: np.ndarray,
                              h_mj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's ``M`` and ``h`` from MuJoCo's (``M_mj``, ``qfrc_bias``) at ``(q, v)``."""
        T = self.velocity_matrix(q)
        drift = np.zeros(self.mj_nv)  # Ṫ v: the world-axes linear velocity turns with the base
        if self.free is not None:
            _, _, iv, av = self.free
            drift[av:av + 3] = self._rotation_pin(q) @ np.cross(v[iv + 3:iv + 6], v[iv:iv + 3])
        return T.T @ M_mj @ T, T.T @ (h_mj + M_mj @ drift)


@dataclass
class _Foot:
    """A MuJoCo geom standing for contacts of a frame: a sole's box (4 corners) or a point foot's sphere."""

    name: str
    contacts: list[int]  #: indices into the plant's frictional contacts (a box: its corners)
    half: tuple[float, float] | None = None  #: a box's half length and width [m] (None: a sphere)
    geom: int = -1  #: its id in the compiled model


class MujocoPlant(Plant):
    """The plant a :func:`~gaussqp.simulate` run steps with MuJoCo (see the module's docstring).

    A copy of ``robot`` (a :class:`~gaussqp.Robot`, or a :class:`~gaussqp.environment.Plant` on a
    Floor or Table) that carries its MuJoCo model: ``mj_model`` (compiled at 1 ms; each run
    copies it with its own ``dt``), ``mjcf`` (the model as MJCF text, e.g. to open it in MuJoCo's
    viewer) and ``state_map`` (:class:`StateMap`).

    Parameters
    ----------
    robot: the true robot, as the Pinocchio plant would be.
    urdf: its URDF (default: the shipped or example-robot-data robot named by the first word of
        ``robot.name``).
    inertia: ``"model"`` (the Pinocchio model's, default) or ``"urdf"`` (MuJoCo's reading).
    integrator: a MuJoCo integrator (:data:`INTEGRATORS`) instead of ``simulate``'s.
    solref, solimp, impratio, cone, margin: contact parameters (defaults :data:`SOLREF` …, :data:`MARGIN`).
    joint_limits: turn on MuJoCo's joint limits (the URDF's ranges); off like the Pinocchio plant.
    """

    def __init__(self, robot: Robot, *, urdf: str | Path | None = None, inertia: str = "model",
                 integrator: str | None = None, solref: tuple[float, float] = SOLREF,
                 solimp: tuple[float, ...] = SOLIMP, impratio: float = IMPRATIO, cone: str = CONE,
                 margin: float = MARGIN, joint_limits: bool = False) -> None:
        mujoco = import_mujoco()
        if not isinstance(robot, Robot):
            raise DefinitionError(f"MujocoPlant needs a gaussqp.Robot, got {type(robot).__name__}")
        refused = unsupported(robot)
        if refused:
            raise DefinitionError(f"MujocoPlant: {refused}")
        if inertia not in ("model", "urdf"):
            raise DefinitionError(f"MujocoPlant: inertia must be 'model' or 'urdf', got {inertia!r:.80}")
        if integrator is not None and integrator not in INTEGRATORS:
            raise DefinitionError(f"MujocoPlant: unknown integrator {integrator!r:.80}; choose one of {sorted(INTEGRATORS)}")
        if cone not in ("elliptic", "pyramidal"):
            raise DefinitionError(f"MujocoPlant: cone must be 'elliptic' or 'pyramidal', got {cone!r:.80}")
        if not (isinstance(margin, (int, float)) and 0.0 <= margin < SOLE_THICKNESS):
            raise DefinitionError(f"MujocoPlant: margin must be a distance in [0, {SOLE_THICKNESS:g}) m, got {margin!r:.80}")
        source = robot.copy()
        vars(self).update(vars(source))  # a Robot copy (its own model and data), plus the environment's
        self.frictional_contacts = list(contacts_of(robot))
        self.robot_part = None
        self.loaded_as = robot.name.split(" ")[0]  # the robot gaussqp loaded (a payload … renames it)
        self.urdf = (Path(urdf) if urdf is not None else urdf_path(self.loaded_as)).resolve()
        self.name = robot.name if isinstance(robot, MujocoPlant) else f"{robot.name} in MuJoCo"
        self.integrator = integrator
        self.settings = {"plant": "mujoco", "mujoco_version": mujoco.__version__, "urdf": str(self.urdf),
                         "inertia": inertia, "cone": cone, "condim": 3, "solref": [float(x) for x in solref],
                         "solimp": [float(x) for x in solimp], "impratio": float(impratio), "margin": float(margin),
                         "joint_limits": bool(joint_limits)}
        spec = self._spec(mujoco, inertia, joint_limits)
        self._feet = self._add_contacts(mujoco, spec, solref, solimp, float(margin))
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
        spec.option.impratio = float(impratio)
        spec.option.timestep = 1e-3
        spec.option.tolerance = 1e-10
        spec.option.gravity = np.asarray(self.model.gravity.linear, dtype=float)
        try:
            self.mj_model = spec.compile()
        except ValueError as exc:
            raise DefinitionError(f"MuJoCo could not compile {self.urdf.name} for {robot.name!r}: {exc}") from None
        self.mjcf = spec.to_xml()
        for foot in self._feet:
            foot.geom = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_GEOM, foot.name)
        self.state_map = StateMap(self.model, self.mj_model)
        self._check_kinematics(mujoco)

    def _spec(self, mujoco, inertia: str, joint_limits: bool):
        """The URDF through MuJoCo's compiler, its joints made to match the Pinocchio model's."""
        model = self.model
        try:
            spec = mujoco.MjSpec.from_string(stripped_urdf(self.urdf))
        except ValueError as exc:
            raise DefinitionError(f"MuJoCo cannot read {self.urdf}: {exc}") from None
        spec.modelname = self.name
        spec.compiler.fusestatic = True
        spec.compiler.alignfree = False
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        names = {model.names[j] for j in range(1, model.njoints)}
        locked = [j for j in spec.joints if j.name not in names]
        for eq in list(spec.equalities):  # a mimic joint: kept only between joints Pinocchio has
            if {eq.name1, eq.name2} - names:
                _delete(spec, eq)
            else:
                raise DefinitionError(f"{self.urdf.name}: joint {eq.name1!r} mimics {eq.name2!r}; the Pinocchio "
                                      "plant has no such coupling")
        pin_data = model.createData()
        pin.framesForwardKinematics(model, pin_data, self.q_rest)
        for joint in locked:  # where Pinocchio locked it: the body placed from Pinocchio's frames
            body = joint.parent
            _delete(spec, joint)
            a, b = body.parent.name, body.name
            if not (model.existFrame(a) and model.existFrame(b)):
                raise DefinitionError(f"joint {joint.name!r} of {self.urdf.name} is not in the Pinocchio model, and "
                                      f"its links {a!r}, {b!r} are not frames of it")
            rel = pin_data.oMf[model.getFrameId(a)].actInv(pin_data.oMf[model.getFrameId(b)])
            body.pos, body.quat = rel.translation, _wxyz(rel.rotation)
        if self.floating:
            roots = list(spec.worldbody.bodies)
            if len(roots) != 1:
                raise DefinitionError(f"{self.urdf.name}: {len(roots)} root links; a floating base needs one")
            free = roots[0].add_freejoint(name=model.names[1])
            free.align = mujoco.mjtAlignFree.mjALIGNFREE_FALSE
        for joint in spec.joints:
            joint.damping = np.zeros_like(joint.damping) if np.ndim(joint.damping) else 0.0
            joint.stiffness = np.zeros_like(joint.stiffness) if np.ndim(joint.stiffness) else 0.0
            joint.frictionloss = 0.0
            if joint.type != mujoco.mjtJoint.mjJNT_FREE:
                joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE if joint_limits else mujoco.mjtLimited.mjLIMITED_FALSE
                joint.armature = float(model.armature[model.idx_vs[model.getJointId(joint.name)]])
        if inertia == "model":
            for body in spec.bodies:
                if body.name == "world":
                    continue
                moving = [j.name for j in body.joints if j.name in names]
                body.explicitinertial = True
                if moving:
                    link = model.inertias[model.getJointId(moving[0])]
                    body.mass, body.ipos = float(link.mass), np.asarray(link.lever, dtype=float)
                    body.iquat = np.array([1.0, 0.0, 0.0, 0.0])
                    J = np.asarray(link.inertia)
                    body.fullinertia = [J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]]
                else:  # fused into its parent: Pinocchio's joint inertia holds it already
                    body.mass, body.ipos, body.inertia = 0.0, np.zeros(3), np.zeros(3)
        return spec

    def _joint_body(self, spec, frame: str):
        """The spec body moved by ``frame``'s parent joint, and the frame's placement in it."""
        fr = self.model.frames[self.frame_id(frame)]
        joint = self.model.names[fr.parentJoint]
        body = next((j.parent for j in spec.joints if j.name == joint), None)
        if body is None:
            raise DefinitionError(f"frame {frame!r}: its joint {joint!r} is not in the MuJoCo model")
        return body, fr.placement

    def _add_contacts(self, mujoco, spec, solref, solimp, margin: float) -> list[_Foot]:
        """A plane per surface the contacts touch and a box per sole (four corners of one frame on
        its z = 0) or a sphere per other contact point."""
        contacts = self.frictional_contacts
        planes: dict[tuple, float] = {}
        for c in contacts:
            key = tuple(np.round(np.concatenate([c.normal, [c.normal @ c.point]]), 12))
            planes[key] = max(planes.get(key, 0.0), c.mu)
        for k, (key, mu) in enumerate(planes.items()):
            n, offset = np.array(key[:3]), key[3]
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), n).matrix()
            spec.worldbody.add_geom(name=f"surface_{k}", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                                    pos=offset * n, quat=_wxyz(R), friction=[mu, 0.0, 0.0], condim=3,
                                    contype=0, conaffinity=1, solref=list(solref), solimp=list(solimp), margin=margin)
        groups: dict[str, list[int]] = {}
        for i, c in enumerate(contacts):
            groups.setdefault(f"{c.group or c.frame}@{c.frame}", []).append(i)
        feet: list[_Foot] = []
        radius = POINT_FEET[self.loaded_as][2] if self.loaded_as in POINT_FEET else FOOT_RADIUS
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, self.q_rest)
        for idx in groups.values():
            frame = contacts[idx[0]].frame
            body, placement = self._joint_body(spec, frame)
            offsets = np.array([contacts[i].offset for i in idx])
            half = np.abs(offsets[:, :2]).max(axis=0)
            corners = {(float(np.sign(o[0])) * half[0], float(np.sign(o[1])) * half[1]) for o in offsets}
            common = dict(friction=[contacts[idx[0]].mu, 0.0, 0.0], condim=3, contype=1, conaffinity=0,
                          solref=list(solref), solimp=list(solimp), margin=margin)
            rectangle = (len(idx) == 4 and np.all(half > 0) and np.allclose(offsets[:, 2], 0.0)
                         and np.allclose(np.abs(offsets[:, :2]), half) and len(corners) == 4)
            if rectangle:
                name = f"sole_{len(feet)}_{frame}"
                lift = 0.5 * SOLE_THICKNESS
                centre = placement.act(np.array([0.0, 0.0, lift]))
                body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[half[0], half[1], lift], pos=centre,
                              quat=_wxyz(placement.rotation), **common)
                feet.append(_Foot(name, idx, (float(half[0]), float(half[1]))))
                continue
            for i in idx:  # a sphere whose lowest point (towards its surface, at rest) is the contact point
                up = data.oMf[self.frame_id(frame)].rotation.T @ contacts[i].normal
                name = f"foot_{len(feet)}_{frame}"
                body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0.0, 0.0],
                              pos=placement.act(contacts[i].offset + radius * up), **common)
                feet.append(_Foot(name, [i]))
        return feet

    def _check_kinematics(self, mujoco) -> None:
        """Every Pinocchio joint frame where MuJoCo puts its body, at the rest posture and a random state."""
        rng = np.random.default_rng(0)
        model, data, mj_data = self.model, self.model.createData(), mujoco.MjData(self.mj_model)
        q_random = pin.integrate(model, self.q_rest, rng.uniform(-0.5, 0.5, model.nv))
        for q in (self.q_rest, q_random):
            mj_data.qpos[:], mj_data.qvel[:] = self.state_map.to_mujoco(q, np.zeros(model.nv))
            mujoco.mj_kinematics(self.mj_model, mj_data)
            pin.forwardKinematics(model, data, q)
            for j in range(1, model.njoints):
                b = self.state_map.body_of_joint[j]
                dp = np.abs(mj_data.xpos[b] - data.oMi[j].translation).max()
                dR = np.abs(mj_data.xmat[b].reshape(3, 3) - data.oMi[j].rotation).max()
                if max(dp, dR) > KINEMATICS_TOL:
                    raise DefinitionError(f"MuJoCo's {self.urdf.name} and the Pinocchio model of {self.name!r} differ at "
                                          f"joint {model.names[j]!r} (frame {dp:.3g} m, rotation {dR:.3g} apart): "
                                          "not the same robot")

    def copy(self) -> MujocoPlant:
        """An independent copy (its own Pinocchio model and data; the MuJoCo model shared, runs copy it)."""
        other = super().copy()
        assert isinstance(other, MujocoPlant)
        return other

    def mass_matrix_and_bias(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's ``M`` and ``h = C + G`` (``qfrc_bias``) at Pinocchio's ``(q, v)``, in Pinocchio's coordinates."""
        mujoco = import_mujoco()
        q, v = self.configuration(q), np.asarray(v, dtype=float)
        mj_data = mujoco.MjData(self.mj_model)
        mj_data.qpos[:], mj_data.qvel[:] = self.state_map.to_mujoco(q, v)
        mujoco.mj_forward(self.mj_model, mj_data)
        M = np.zeros((self.mj_model.nv, self.mj_model.nv))
        _full_inertia(mujoco, self.mj_model, mj_data, M)
        return self.state_map.dynamics_to_pinocchio(q, v, M, mj_data.qfrc_bias.copy())

    def dynamics(self, dt: float, integrator: str) -> MujocoDynamics:
        """What :func:`~gaussqp.simulate` steps: a fresh MuJoCo state with timestep ``dt`` and
        ``integrator`` (``simulate``'s, unless this plant names its own)."""
        return MujocoDynamics(self, dt, self.integrator or integrator)

    def __repr__(self) -> str:
        return f"MujocoPlant({self.name!r}, nq={self.nq}, nv={self.nv}, nu={self.nu}, contacts={len(self.frictional_contacts)})"


def _delete(spec, element) -> None:
    """Remove ``element`` from ``spec`` (``MjSpec.delete`` in MuJoCo 4, ``element.delete()`` in 3)."""
    if hasattr(spec, "delete"):
        spec.delete(element)
    else:
        element.delete()


def _full_inertia(mujoco, mj_model, mj_data, out: np.ndarray) -> None:
    """MuJoCo's dense ``M`` into ``out`` (``mj_fullM``'s arguments changed in MuJoCo 4)."""
    try:
        mujoco.mj_fullM(mj_model, mj_data, out)
    except TypeError:  # MuJoCo 3: mj_fullM(m, dst, M)
        mujoco.mj_fullM(mj_model, out, mj_data.qM)


class MujocoDynamics:
    """One run's MuJoCo state: ``step`` advances it by one ``dt`` under Pinocchio's generalised force ``τ``."""

    def __init__(self, plant: MujocoPlant, dt: float, integrator: str) -> None:
        self.mujoco = mujoco = import_mujoco()
        if integrator not in INTEGRATORS:
            raise DefinitionError(f"MuJoCo plant: unknown integrator {integrator!r}; choose one of {sorted(INTEGRATORS)}")
        self.plant, self.map = plant, plant.state_map
        self.m = copy.copy(plant.mj_model)
        self.m.opt.timestep = dt
        self.m.opt.integrator = getattr(mujoco.mjtIntegrator, INTEGRATORS[integrator])
        self.d = mujoco.MjData(self.m)
        self.contacts: list[FrictionalContact] = plant.frictional_contacts
        self._fids = [plant.frame_id(c.frame) for c in self.contacts]
        self._pin_data = plant.model.createData()
        self._foot_index = np.full(self.m.ngeom, -1)  # geom → index into plant._feet (−1: not a foot)
        for j, foot in enumerate(plant._feet):
            self._foot_index[foot.geom] = j
        self._corner_signs = [np.sign([self.contacts[i].offset[:2] for i in foot.contacts]) for foot in plant._feet]
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the (q, v) step returned last
        self._f6 = np.zeros(6)
        self.settings = dict(plant.settings, timestep=dt, integrator=integrator)
        #: an elliptic cone's contact rows hold the force in the contact frame as they are (normal,
        #: then the two tangents: what ``mj_contactForce`` copies); a pyramid's need converting
        self._elliptic = self.m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    @property
    def n_constraints(self) -> int:
        """Contacts the run logs (3 force components each)."""
        return len(self.contacts)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` after one MuJoCo step of ``h`` under ``tau`` (Pinocchio's coordinates)."""
        mujoco, m, d = self.mujoco, self.m, self.d
        if abs(h - m.opt.timestep) > 1e-12 * h:
            raise DefinitionError(f"MuJoCo plant: made for steps of {m.opt.timestep:g} s, asked for {h:g} s")
        if self._last is None or not (np.array_equal(q, self._last[0]) and np.array_equal(v, self._last[1])):
            d.qpos[:], d.qvel[:] = self.map.to_mujoco(q, v)  # (else MuJoCo's own state, unrounded, goes on)
        d.qfrc_applied[:] = self.map.force_to_mujoco(q, tau)
        mujoco.mj_step(m, d)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise PlantError(f"MuJoCo plant {self.plant.name!r}: the state became non-finite")
        q_next, v_next = self.map.from_mujoco(d.qpos, d.qvel)
        self._last = (q_next, v_next)
        return q_next, v_next

    def forces(self) -> np.ndarray:
        """Force of each contact on the robot (world axes) over the last step [N], from MuJoCo's contacts."""
        d = self.d
        forces = np.zeros((len(self.contacts), 3))
        n = d.ncon
        if n:
            on_second = self._foot_index[d.contact.geom2[:n]]
            foot = np.where(on_second >= 0, on_second, self._foot_index[d.contact.geom1[:n]])
            local = self._local_forces(n)
            world = np.einsum("kji,kj->ki", d.contact.frame[:n].reshape(n, 3, 3), local)
            world[on_second < 0] *= -1.0  # MuJoCo's force acts on geom2, along the normal geom1 → geom2 (row 0)
            positions = d.contact.pos[:n]
            for j, spec in enumerate(self.plant._feet):
                mine = foot == j
                if not mine.any():
                    continue
                if spec.half is None:
                    forces[spec.contacts[0]] += world[mine].sum(axis=0)
                    continue
                R = d.geom_xmat[spec.geom].reshape(3, 3)
                at = (positions[mine] - d.geom_xpos[spec.geom]) @ R  # in the sole's axes, from its centre
                x = np.clip(at[:, 0] / spec.half[0], -1.0, 1.0)
                y = np.clip(at[:, 1] / spec.half[1], -1.0, 1.0)
                signs = self._corner_signs[j]  # bilinear weights: net force and centre of pressure kept
                weights = 0.25 * (1.0 + signs[:, :1] * x) * (1.0 + signs[:, 1:] * y)  # corners × contacts
                forces[spec.contacts] += weights @ world[mine]
        return forces.reshape(-1)

    def _local_forces(self, n: int) -> np.ndarray:
        """The first ``n`` contacts' forces in their contact frames (n × 3): ``mj_contactForce``'s
        answer — read from the constraint rows at once for an elliptic cone (condim 3 here), a
        contact outside the constraint (``efc_address < 0``) exerting none."""
        mujoco, m, d = self.mujoco, self.m, self.d
        if self._elliptic:
            address = d.contact.efc_address[:n]
            local = d.efc_force[np.maximum(address, 0)[:, None] + np.arange(3)]
            local[address < 0] = 0.0
            return local
        local = np.empty((n, 3))
        for k in range(n):
            mujoco.mj_contactForce(m, d, k, self._f6)
            local[k] = self._f6[:3]
        return local

    def gaps(self, q: np.ndarray) -> np.ndarray:
        """Signed distance of each contact point above its surface [m] (Pinocchio's kinematics)."""
        pin.framesForwardKinematics(self.plant.model, self._pin_data, q)
        return np.array([float(c.normal @ (self._pin_data.oMf[fid].act(c.offset) - c.point))
                         for c, fid in zip(self.contacts, self._fids)])

"""Robots: a Pinocchio model with its actuation, limits and one ``update`` per control tick.

The dynamics are those of the paper's eq. (19), ``M(q) q̈ = D u + F(q, q̇)`` with
``F = −h = −(C + G)`` (Pinocchio's ``nonLinearEffects``) and ``D`` the ``n × m`` actuation
matrix (identity for a fully actuated arm, a selection for a floating base, muscle moment arms
for an overactuated arm).
"""

from __future__ import annotations

import copy
import difflib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import DefinitionError, NonFiniteError, ShapeError, UnknownFrameError, UnknownRobotError
from .linalg import SPDSolver, all_finite, as_matrix, as_real, as_scalar, as_vector

_HERE = Path(__file__).resolve().parent
#: Largest ``|‖quaternion‖ − 1|`` (or of a (cos, sin) pair) that :meth:`Robot.configuration`
#: renormalises; beyond it the configuration is refused.
UNIT_NORM_TOL = 1e-3
#: Folders searched for the robots gaussqp ships: inside the installed package (wheel), then
#: the repository's ``robots/`` (source checkout or editable install).
SHIPPED_ROBOT_DIRS = (_HERE / "robots", _HERE.parent / "robots")

#: example-robot-data robots with the frame used as their end effector and the joints to lock.
_ERD_ROBOTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "panda": ("panda_hand", ("panda_finger_joint1", "panda_finger_joint2")),
    "ur5": ("tool0", ()),
    "kinova": ("j2s6s200_end_effector", ()),
    "talos": ("gripper_left_base_link", ()),
    "g1": ("left_rubber_hand", ()),
    "double_pendulum": ("tip", ()),
}
#: Humanoids standing on rectangular soles: robot → (sole frames, sole length × width [m]), the
#: rectangle centred on each sole frame (x forward, z the sole's normal). Their reference posture
#: is lowered so that the lowest sole corner is at z = 0 (a flat floor).
#:
#: * Talos: ``talos_reduced.urdf``'s ``*_sole_link`` (0.107 m below the ankle-roll joint; the
#:   flat bottom of ``ankle_X_collision.stl`` is 0.4 mm lower and spans x ∈ [−0.108, 0.097],
#:   y ∈ ±0.062, its outline x ∈ [−0.116, 0.105], y ∈ ±0.067).
#: * g1: the URDF's only foot collision geometry is four spheres (r = 0.005) per ankle-roll link,
#:   centred at x = −0.05 (heel, y = ±0.025) and x = 0.12 (toe, y = ±0.03), z = −0.03; their lowest
#:   points span a trapezoid on z = −0.035. The rectangle is the largest one inside it with the
#:   heel's width: 0.17 × 0.05, centred 0.035 m forward of the ankle (the ``*_sole`` frames below).
FEET: dict[str, tuple[tuple[str, ...], tuple[float, float]]] = {
    "talos": (("left_sole_link", "right_sole_link"), (0.20, 0.13)),
    "g1": (("left_sole", "right_sole"), (0.17, 0.05)),
}
#: Quadrupeds standing on point feet: robot → (foot frames, centre of each foot's collision sphere
#: in its foot frame [m], the sphere's radius [m]). A frame ``<leg>_contact`` (``FL_contact`` for
#: ``FL_foot``) is added at the sphere's lowest point in the reference posture, world-aligned there
#: (fixed to the foot: the contact point of a :class:`~gaussqp.PointContact` and of the floor), and
#: the posture is lowered so that those points are at z = 0.
#:
#: * go2: ``go2.urdf``'s feet collide through ``foot_convex.stl``, a convex hull whose lower part is
#:   a sphere — a least-squares fit to its 223 vertices below z = −5 mm gives the centre
#:   (−0.002, 0, 0) in ``*_foot`` and r = 0.023 m, each vertex within 2.5 mm; its lowest vertex is
#:   at z = −0.0229 (Unitree's MuJoCo model puts a 0.022 m sphere at the same centre).
POINT_FEET: dict[str, tuple[tuple[str, ...], tuple[float, float, float], float]] = {
    "go2": (("FL_foot", "FR_foot", "RL_foot", "RR_foot"), (-0.002, 0.0, 0.0), 0.023),
}
#: Frames added at load time where the URDF has none: robot → (frame, parent joint, translation
#: from the joint [m] in its axes), each an ``OP_FRAME`` with the joint's orientation.
_ADDED_FRAMES: dict[str, tuple[tuple[str, str, tuple[float, float, float]], ...]] = {
    "g1": (("left_sole", "left_ankle_roll_joint", (0.035, 0.0, -0.035)),
           ("right_sole", "right_ankle_roll_joint", (0.035, 0.0, -0.035))),
    # the far end of link2's mesh (link2.stl spans z ∈ [−0.0105, 0.22] in the joint's axes)
    "double_pendulum": (("tip", "joint2", (0.0, 0.0, 0.22)),),
}
#: Reference postures (joint → angle [rad]; the others at zero) for example-robot-data robots
#: whose SRDF gives none. g1: Unitree's default standing angles for its legs (hip pitch −0.1, knee
#: 0.3, ankle pitch −0.2: knees bent away from the straight-leg singularity, and the soles
#: parallel to the pelvis since the three pitch axes are parallel and the angles sum to zero),
#: arms down by the sides as in MuJoCo Menagerie's g1 ``stand`` keyframe (shoulder pitch 0.2,
#: roll ±0.2, elbow 1.28). The CoM is then 0.69 m above the soles, 1.3 mm behind their centres.
_REFERENCE_POSTURES: dict[str, dict[str, float]] = {
    "g1": {f"{side}_{joint}_joint": angle * (sign if joint == "shoulder_roll" else 1.0)
           for side, sign in (("left", 1.0), ("right", -1.0))
           for joint, angle in (("hip_pitch", -0.1), ("knee", 0.3), ("ankle_pitch", -0.2),
                                ("shoulder_pitch", 0.2), ("shoulder_roll", 0.2), ("elbow", 1.28))},
}


@dataclass
class RobotState:
    """Everything one control tick needs, computed once by :meth:`Robot.update`."""

    q: np.ndarray
    v: np.ndarray
    M: np.ndarray  #: joint-space inertia, exactly symmetric
    h: np.ndarray  #: C(q, q̇) + G(q) = −F
    M_solver: SPDSolver  #: Cholesky factor of ``M`` (solves, never an inverse)
    robot: Robot
    #: Measured contact force ``F_C`` the robot exerts on its environment (eq. 32), if any.
    external_force: np.ndarray | None = None
    #: Its generalised force ``Jᵀ F_C`` (eq. 32: ``u = M q̈ + C + G + Jᵀ F_C``).
    tau_ext: np.ndarray | None = None
    #: Where each active contact's force sits in the stacked forces ``f``: ``id(contact) → (offset,
    #: n_forces)`` (set by the controller each tick), and the stack's size.
    contact_slices: dict = field(default_factory=dict)
    n_forces: int = 0

    @property
    def F(self) -> np.ndarray:
        """The paper's ``F = −(C + G)``, and ``− Jᵀ F_C`` with a measured contact force (eq. 32)."""
        return -self.h if self.tau_ext is None else -self.h - self.tau_ext


class Robot:
    """A Pinocchio model plus actuation matrix ``D``, actuator limits and a rest posture.

    Parameters
    ----------
    model:
        Pinocchio model (its ``armature`` is the rotor inertia used by ``crba`` and ``aba``).
    name:
        Human-readable name used in messages.
    q_rest:
        Reference (rest) configuration; defaults to ``pinocchio.neutral``.
    D:
        ``nv × nu`` actuation matrix. Defaults to the identity for a fixed base and to the
        selection of the non-floating joints for a free-flyer root.
    u_max:
        Actuator limits (size ``nu``); defaults to the model's effort limits.
    u_min:
        Lower actuator limits; defaults to ``−u_max`` (``0`` for muscles that only pull).
    end_effector:
        Default frame for task-space examples.
    """

    def __init__(
        self,
        model: pin.Model,
        name: str,
        q_rest: np.ndarray | None = None,
        D: np.ndarray | None = None,
        u_max: np.ndarray | None = None,
        u_min: np.ndarray | None = None,
        end_effector: str | None = None,
        visual_model: pin.GeometryModel | None = None,
        actuator_names: list[str] | None = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise DefinitionError(f"Robot needs a pinocchio.Model, got {type(model).__name__} (load_robot(name) makes one)")
        if not isinstance(name, str) or not name:
            raise DefinitionError(f"a robot's name must be a non-empty string, got {name!r:.80}")
        self.model = model
        self.data = model.createData()
        self.name = name
        self.visual_model = visual_model
        self.end_effector = end_effector
        self.q_rest = pin.neutral(model) if q_rest is None else as_vector(q_rest, model.nq, "q_rest")
        floating = model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
        if D is None:
            D = np.eye(model.nv)[:, 6:] if floating else np.eye(model.nv)
        self.D = as_matrix(D, (model.nv, None), f"robot {name!r}: D")
        if self.D.shape[1] == 0:
            raise ShapeError(f"robot {name!r}: D must have at least one column (actuator), got {self.D.shape}")
        self.fully_actuated = self.D.shape == (model.nv, model.nv) and np.array_equal(
            self.D, np.eye(model.nv)
        )
        #: Minimum-norm map from generalised forces to actuator commands (``D⁺``).
        self.D_pinv = np.linalg.pinv(self.D)
        if u_max is None:
            if self.fully_actuated:
                u_max = model.effortLimit
            elif floating and self.D.shape[1] == model.nv - 6:
                u_max = model.effortLimit[6:]
            else:  # a general actuation matrix: no limits unless the caller gives them
                u_max = np.full(self.nu, np.inf)
            # URDFs write effort="0" for "not specified": that is no limit, not a zero one
            u_max = np.where(np.asarray(u_max) > 0, u_max, np.inf)
        u_max = as_real(u_max, f"robot {name!r}: u_max")
        if u_max.shape != (self.nu,) or np.any(np.isnan(u_max)) or np.any(u_max <= 0):
            raise DefinitionError(f"robot {name!r}: u_max must be {self.nu} positive values, got {u_max}")
        #: Actuator limits ``|u_i| <= u_max_i`` (URDF effort limits by default; inf = none).
        self.u_max = np.where(u_max > 1e300, np.inf, u_max)
        if u_min is not None:
            u_min = as_real(u_min, f"robot {name!r}: u_min").reshape(-1)
            if u_min.size not in (1, self.nu):
                raise ShapeError(f"robot {name!r}: u_min must be one number or {self.nu}, got {u_min.size}")
        self.u_min = -self.u_max if u_min is None else np.broadcast_to(u_min, (self.nu,)).copy()
        if np.any(np.isnan(self.u_min)) or np.any(self.u_min >= self.u_max):
            raise DefinitionError(f"robot {name!r}: need u_min < u_max, got {self.u_min} and {self.u_max}")
        #: Names of the velocity degrees of freedom (one per column of M) and of the actuators.
        self.joint_names = [model.names[j] + (f"[{k}]" if model.nvs[j] > 1 else "")
                            for j in range(1, model.njoints) for k in range(model.nvs[j])]
        if self.fully_actuated:
            self.actuator_names = list(self.joint_names)
        elif floating and self.D.shape[1] == model.nv - 6:
            self.actuator_names = self.joint_names[6:]
        else:
            self.actuator_names = [f"actuator {i}" for i in range(self.nu)]
        if actuator_names is not None:
            if (isinstance(actuator_names, str) or not hasattr(actuator_names, "__len__")
                    or not all(isinstance(a, str) for a in actuator_names)):
                raise DefinitionError(f"robot {name!r}: actuator_names must be a list of {self.nu} names, "
                                      f"got {actuator_names!r:.80}")
            if len(actuator_names) != self.nu:
                raise DefinitionError(f"robot {name!r}: {len(actuator_names)} actuator names for {self.nu} actuators")
            self.actuator_names = list(actuator_names)
        #: For drawing muscles: name → (origin frame, origin xyz, insertion frame, insertion xyz).
        self.muscle_paths: dict[str, list] = {}
        #: Pairs of frames whose origins the mechanism keeps together (closed kinematic chains).
        self.loop_closures: list[tuple[str, str]] = []
        #: Nonholonomic constraints of the mechanism (:class:`~gaussqp.constraints.DifferentialDrive`):
        #: like a loop closure, rows ``a(q) q̈ = γ`` with reactions ``aᵀ λ``, always active.
        self.nonholonomic: list = []
        self._frame_ids: dict[str, int] = {}
        self._mirror_M = not _crba_fills_lower_triangle(model)
        self._unit_blocks = _unit_norm_blocks(model)
        self._fresh_data()

    def _fresh_data(self) -> None:
        """New Pinocchio data, filled at the rest posture at rest: what :meth:`com`,
        :meth:`frame_placement` … read before the first :meth:`update` (not uninitialised memory)."""
        self.data = self.model.createData()
        pin.computeAllTerms(self.model, self.data, self.q_rest, np.zeros(self.model.nv))
        pin.updateFramePlacements(self.model, self.data)
        self._com_drift = None
        self._qv = (self.q_rest, np.zeros(self.model.nv))  # the state of data: for centroidal_drift
        self._centroidal_drift: np.ndarray | None = None
        self._centroidal_data: pin.Data | None = None  # its own data, made at the first request

    # -- sizes ---------------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of a configuration ``q``."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of a velocity ``q̇`` (and of ``M``)."""
        return self.model.nv

    @property
    def nu(self) -> int:
        """Number of actuators (columns of ``D``)."""
        return self.D.shape[1]

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia added to the diagonal of ``M`` (``model.armature``)."""
        return self.model.armature.copy()

    def with_armature(self, armature: float | np.ndarray) -> Robot:
        """A copy whose model has rotor inertia ``armature`` (scalar or per joint) added to ``M``."""
        given = as_real(armature, f"robot {self.name!r}: armature [kg·m²]").reshape(-1)
        sizes = (1, self.nv) + ((self.nv - 6,) if self.floating else ())
        if given.size not in sizes:
            raise ShapeError(f"robot {self.name!r}: armature must be one number or one per joint "
                             f"({' or '.join(map(str, sizes[1:]))} values), got {given.size}: {armature!r:.80}")
        if np.any(given < 0) or not np.all(np.isfinite(given)):
            raise DefinitionError(f"robot {self.name!r}: armature must be finite and >= 0, got {armature}")
        other = self.copy()
        arm = np.zeros(self.nv)
        arm[self.nv - given.size if given.size > 1 else 0:] = given
        if self.floating:
            arm[:6] = 0.0
        other.model.armature = arm
        other._fresh_data()
        return other

    def with_actuated(self, joints) -> Robot:
        """A copy driven at ``joints`` only (names of the model's joints, in the order of ``u``):
        ``D`` is the matching columns of the identity (:func:`actuation`), every other joint is
        passive — e.g. ``["joint2"]`` on ``"double_pendulum"`` makes the acrobot (elbow only),
        ``["joint1"]`` the pendubot. The actuator limits are the URDF efforts (none where it gives
        none); muscles declared for this robot are replaced. Its loop closures and nonholonomic
        constraints are kept."""
        D, names, u_max = actuation(self.model, joints, self.name)
        other = Robot(pin.Model(self.model), self.name, self.q_rest, D, u_max, end_effector=self.end_effector,
                      visual_model=self.visual_model, actuator_names=names)
        other.loop_closures = list(self.loop_closures)
        other.nonholonomic = [copy.copy(c) for c in self.nonholonomic]
        return other

    def with_payload(self, mass: float, frame: str | None = None) -> Robot:
        """A copy carrying a point mass ``mass`` (kg) at ``frame`` (default: the end effector)."""
        mass = as_scalar(mass, f"robot {self.name!r}: payload mass [kg]", lo=0.0)
        if frame is not None and not isinstance(frame, str):
            raise DefinitionError(f"robot {self.name!r}: payload frame must be a frame name, got {frame!r:.80}")
        other = self.copy()
        fr = other.model.frames[other.frame_id(frame or self.end_effector or "")]
        point = pin.Inertia(mass, fr.placement.translation, np.zeros((3, 3)))
        other.model.inertias[fr.parentJoint] = other.model.inertias[fr.parentJoint] + point
        other._fresh_data()
        other.name = f"{self.name} + {mass:g} kg at {fr.name}"
        return other

    # -- frames --------------------------------------------------------------------------------
    def frame_id(self, frame: str) -> int:
        """Index of ``frame`` in the model, or :class:`UnknownFrameError` naming close matches."""
        fid = self._frame_ids.get(frame)
        if fid is None:
            if not isinstance(frame, str) or not self.model.existFrame(frame):
                names = [f.name for f in self.model.frames]
                hint = difflib.get_close_matches(str(frame), names, n=5, cutoff=0.5)
                raise UnknownFrameError(
                    f"robot {self.name!r} has no frame {frame!r}"
                    + (f"; did you mean {' or '.join(map(repr, hint))}?" if hint else
                       f"; it has {len(names)} frames, e.g. {sorted(names, key=len)[-5:]}")
                )
            fid = self.model.getFrameId(frame)
            self._frame_ids[frame] = fid
        return fid

    def configuration(self, q, name: str = "q") -> np.ndarray:
        """``q`` checked as a configuration of this robot: a finite real vector of size ``nq``
        whose unit-norm blocks (a free-flyer's or spherical joint's quaternion, a continuous or
        planar joint's (cos, sin)) have norm 1 within :data:`UNIT_NORM_TOL` — renormalised then
        (a copy), refused beyond it with a :class:`~gaussqp.DefinitionError` naming the joint."""
        q = as_vector(q, self.nq, name)
        if not self._unit_blocks:
            return q
        fixed = None
        for joint, lo, hi in self._unit_blocks:
            norm = math.sqrt(float(q[lo:hi] @ q[lo:hi]))
            if norm == 1.0:
                continue
            if abs(norm - 1.0) > UNIT_NORM_TOL:
                raise DefinitionError(f"{name}: the {'quaternion' if hi - lo == 4 else '(cos, sin) pair'} of joint "
                                      f"{joint!r} (entries {lo}:{hi}) has norm {norm:.6g}; it must be 1 "
                                      f"(renormalised within {UNIT_NORM_TOL:g}, refused beyond)")
            fixed = q.copy() if fixed is None else fixed
            fixed[lo:hi] /= norm
        return q if fixed is None else fixed

    @property
    def actuator_unit(self) -> str:
        """The unit of ``u``: N·m on revolute joints, N on prismatic ones or muscles (an actuator
        whose column of ``D`` drives more than one joint, or not one-to-one)."""
        D = np.eye(self.nv) if self.fully_actuated else self.D
        driven = []
        for column in D.T:
            nonzero = np.flatnonzero(column)
            if nonzero.size != 1 or abs(abs(column[nonzero[0]]) - 1.0) > 1e-12:
                return "N"  # a muscle: its force moves several joints through lever arms
            driven.append(int(nonzero[0]))
        by_index = {}
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            for i in range(joint.idx_v, joint.idx_v + joint.nv):
                by_index[i] = joint.shortname()
        kinds = {by_index[i] for i in driven}
        prismatic = any("JointModelP" in k for k in kinds)
        revolute = any("JointModelR" in k for k in kinds)
        return "N·m" if revolute and not prismatic else "N" if prismatic and not revolute else "N·m or N"

    @property
    def floating(self) -> bool:
        """Whether the root joint is a free-flyer (a floating base: ``D`` selects the actuated joints)."""
        return self.model.njoints > 1 and self.model.joints[1].shortname() == "JointModelFreeFlyer"

    def standing(self, q: np.ndarray, soles: tuple[str, ...], size: tuple[float, float]) -> np.ndarray:
        """``q`` with each sole levelled by its own (ankle) joint — Talos's ``half_sitting`` soles
        are rolled by 1.7 mrad, which would leave two corners of each foot in the air — then the
        free-flyer moved vertically so that the lowest corner of the rectangular ``soles``
        (``size`` = length × width, centred on each sole frame) is at z = 0."""
        if not self.floating:
            raise DefinitionError(f"robot {self.name!r} has no free-flyer root to lower onto the floor")
        q = self.configuration(q).copy()
        for _ in range(3):  # a few Newton steps on each sole's tilt about its parent joint's axis
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            for sole in soles:
                frame = self.model.frames[self.frame_id(sole)]
                R = self.data.oMf[self.frame_id(sole)].rotation
                tilt = np.cross(R[:, 2], [0.0, 0.0, 1.0])  # rotation vector that levels the sole
                J = pin.getJointJacobian(self.model, self.data, frame.parentJoint, pin.WORLD)[3:]
                col = self.model.idx_vs[frame.parentJoint]
                axis = J[:, col]
                if self.model.nvs[frame.parentJoint] == 1 and axis @ axis > 0.5:
                    q[self.model.idx_qs[frame.parentJoint]] += float(axis @ tilt) / float(axis @ axis)
        pin.framesForwardKinematics(self.model, self.data, q)
        half = 0.5 * as_vector(size, 2, f"robot {self.name!r}: sole size (length, width) [m]")
        corners = [self.data.oMf[self.frame_id(s)].act(np.array([sx * half[0], sy * half[1], 0.0]))
                   for s in soles for sx in (-1, 1) for sy in (-1, 1)]
        q[2] -= min(c[2] for c in corners)
        return q

    # -- one tick ------------------------------------------------------------------------------
    def update(self, q: np.ndarray, v: np.ndarray | None = None) -> RobotState:
        """Compute ``M`` (symmetrised), ``h = C + G``, joint Jacobians and frame placements
        (``v = None``: at rest).

        Uses one ``computeAllTerms`` pass; frame Jacobians and ``J̇q̇`` are then read from
        :meth:`frame_jacobian` and :meth:`frame_drift` at the cost of a lookup (its recursive
        Newton–Euler pass leaves every body's spatial acceleration at ``q̈ = 0`` in ``data.a``:
        no second kinematics pass is needed for the drifts).
        """
        model, data = self.model, self.data
        if type(q) is not np.ndarray or q.shape != (model.nq,) or q.dtype != np.float64:
            q = self.configuration(q)  # (a list, a wrong size: checked before it reaches Pinocchio)
        if v is None:
            v = np.zeros(model.nv)
        elif type(v) is not np.ndarray or v.shape != (model.nv,) or v.dtype != np.float64:
            v = as_vector(v, model.nv, "v")
        if not (all_finite(q) and all_finite(v)):
            raise NonFiniteError(f"robot {self.name!r}: the {'configuration q' if not all_finite(q) else 'velocity v'} "
                                 "contains NaN or inf")
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        # Pinocchio 4.1 fills M whole and exactly symmetric; older releases only the upper
        # triangle, which is then mirrored (decided once per model, see _crba_fills_lower_triangle).
        M = np.triu(data.M) + np.triu(data.M, 1).T if self._mirror_M else data.M.copy()
        self._com_drift = self._centroidal_drift = None
        self._qv = (q, v)
        return RobotState(q=q, v=v, M=M, h=data.nle.copy(), M_solver=SPDSolver(M, f"M of {self.name}"), robot=self)

    def frame_placement(self, fid: int) -> pin.SE3:
        """World placement of frame ``fid`` (an index from :meth:`frame_id`) at the last :meth:`update`."""
        try:
            return self.data.oMf[fid]
        except (IndexError, TypeError, OverflowError, ValueError):
            raise self._bad_fid(fid) from None

    def frame_jacobian(self, fid: int) -> np.ndarray:
        """6 × nv Jacobian of frame ``fid`` (linear; angular), world-aligned at the frame origin."""
        try:
            return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
        except (IndexError, TypeError, OverflowError, ValueError):
            raise self._bad_fid(fid) from None

    def frame_drift(self, fid: int) -> np.ndarray:
        """``J̇ q̇`` of frame ``fid`` (6, world-aligned): its classical acceleration at ``q̈ = 0``."""
        try:
            return pin.getFrameClassicalAcceleration(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        except (IndexError, TypeError, OverflowError, ValueError):
            raise self._bad_fid(fid) from None

    def _bad_fid(self, fid) -> UnknownFrameError:
        return UnknownFrameError(f"robot {self.name!r}: {fid!r:.40} is not a frame index (0 … {self.model.nframes - 1}); "
                                 "get one with robot.frame_id(name)")

    def com(self) -> np.ndarray:
        """Centre of mass (world, m) at the last :meth:`update` (the rest posture before the first);
        a copy — a view into Pinocchio's data would change with the next update, and outlive it."""
        return self.data.com[0].copy()

    def com_jacobian(self) -> np.ndarray:
        """``J_com`` (3 × nv) at the last :meth:`update` (``computeAllTerms`` computes it); a copy,
        so that a task equation holding it is not changed by the next update."""
        return self.data.Jcom.copy()

    def com_drift(self) -> np.ndarray:
        """``J̇_com q̇``: the centre of mass's acceleration at ``q̈ = 0``."""
        if self._com_drift is None:
            pin.centerOfMass(self.model, self.data, pin.KinematicLevel.ACCELERATION, False)
            self._com_drift = self.data.acom[0].copy()
        return self._com_drift  # type: ignore[return-value]  # set just above

    def centroidal_map(self) -> np.ndarray:
        """The centroidal momentum matrix ``A_g`` (6 × nv) at the last :meth:`update`: ``h_g = A_g q̇``
        is the robot's momentum at its centre of mass in world axes, linear (``m ċ``, kg·m/s) then
        angular (kg·m²/s) — Orin, Goswami & Lee, "Centroidal dynamics of a humanoid robot",
        Autonomous Robots 2013. ``computeAllTerms`` (its ``ccrba``) fills it at no extra cost; a copy."""
        return self.data.Ag.copy()

    def centroidal_drift(self) -> np.ndarray:
        """``Ȧ_g q̇`` (6, linear then angular, world axes): the rate of the centroidal momentum at
        ``q̈ = 0``, without gravity, at the last :meth:`update`. Computed at the first request after
        an update (one ``computeCentroidalMomentumTimeVariation`` with ``q̈ = 0`` on a Pinocchio data
        of its own, which leaves the tick's data untouched), then cached until the next update; a
        tick that does not ask costs nothing."""
        if self._centroidal_drift is None:
            if self._centroidal_data is None:
                self._centroidal_data = self.model.createData()
            q, v = self._qv
            pin.computeCentroidalMomentumTimeVariation(self.model, self._centroidal_data, q, v, np.zeros(self.model.nv))
            self._centroidal_drift = self._centroidal_data.dhg.vector.copy()
        return self._centroidal_drift

    # -- model error ---------------------------------------------------------------------------
    def perturbed(self, seed: int, mass: float = 0.0, com: float = 0.0, inertia: float = 0.0) -> Robot:
        """A copy with wrong inertial parameters, reproducible from ``seed``.

        Each link's mass is scaled by ``s_m = 1 + mass·U(−1, 1)``, its centre of mass moved by
        ``com·U(−1, 1)`` metres along each axis, and its rotational inertia (about the centre of
        mass) scaled by ``s_m · (1 + inertia·U(−1, 1))`` — the mass's scale and, on top of it,
        the inertia's own, so the radius of gyration changes only by the ``inertia`` fraction
        (fractions: ``mass=0.2`` means ±20 %).
        """
        if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise DefinitionError(f"perturbed(): seed must be a whole number >= 0, got {seed!r:.80}")
        mass = as_scalar(mass, "perturbed(): mass (a fraction)", lo=0.0)
        inertia = as_scalar(inertia, "perturbed(): inertia (a fraction)", lo=0.0)
        com = as_scalar(com, "perturbed(): com [m]", lo=0.0)
        for name, val in (("mass", mass), ("inertia", inertia)):
            if not 0.0 <= val < 1.0:
                raise DefinitionError(f"perturbed(): {name} must be a fraction in [0, 1), got {val}")
        rng = np.random.default_rng(seed)
        other = self.copy()
        for i in range(1, other.model.njoints):
            old = other.model.inertias[i]
            scale_m = 1.0 + mass * rng.uniform(-1.0, 1.0)
            lever = old.lever + com * rng.uniform(-1.0, 1.0, 3)
            scale_i = 1.0 + inertia * rng.uniform(-1.0, 1.0)
            other.model.inertias[i] = pin.Inertia(old.mass * scale_m, lever, old.inertia * scale_i * scale_m)
        other._fresh_data()
        other.name = f"{self.name} (perturbed, seed {seed})"
        return other

    def copy(self) -> Robot:
        """An independent copy (its own Pinocchio model and data)."""
        other = copy.copy(self)
        other.model = pin.Model(self.model)
        other._frame_ids = dict(self._frame_ids)
        other.q_rest = self.q_rest.copy()
        other._fresh_data()
        other.loop_closures = list(self.loop_closures)
        other.nonholonomic = [copy.copy(c) for c in self.nonholonomic]  # (their own, bound alike)
        return other

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, nu={self.nu})"


def _unit_norm_blocks(model: pin.Model) -> list[tuple[str, int, int]]:
    """``(joint, start, end)`` of every configuration block that must have unit norm."""
    blocks = []
    for j in range(1, model.njoints):
        kind, lo = model.joints[j].shortname(), model.idx_qs[j]
        if kind == "JointModelFreeFlyer":
            blocks.append((model.names[j], lo + 3, lo + 7))
        elif kind == "JointModelSpherical":
            blocks.append((model.names[j], lo, lo + 4))
        elif kind == "JointModelPlanar":
            blocks.append((model.names[j], lo + 2, lo + 4))
        elif kind.startswith("JointModelRUB"):
            blocks.append((model.names[j], lo, lo + 2))
    return blocks


def _crba_fills_lower_triangle(model: pin.Model) -> bool:
    """Whether this Pinocchio's ``crba`` returns an exactly symmetric M (true from 4.1 on)."""
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) if model.nq else pin.neutral(model)
    M = pin.crba(model, data, q)
    return bool(np.array_equal(M, M.T))


#: example-robot-data robots already parsed in this process (parsing a URDF with its meshes takes
#: ~1 s): :func:`load_robot` hands out independent copies.
_ERD_LOADED: dict[str, Robot] = {}


def _load_erd(name: str) -> Robot:
    if name not in _ERD_LOADED:
        _ERD_LOADED[name] = _parse_erd(name)
    return _ERD_LOADED[name].copy()


def _parse_erd(name: str) -> Robot:
    import example_robot_data

    frame, locked = _ERD_ROBOTS.get(name, (None, ()))
    wrapper = example_robot_data.load(name)
    model, visual, q0 = wrapper.model, wrapper.visual_model, np.array(wrapper.q0, dtype=float)
    if name in _REFERENCE_POSTURES and not any(True for _ in model.referenceConfigurations):
        for joint, angle in _REFERENCE_POSTURES[name].items():  # (an SRDF posture, when there is one, wins)
            q0[model.idx_qs[model.getJointId(joint)]] = angle
    for added, joint, xyz in _ADDED_FRAMES.get(name, ()):
        jid = model.getJointId(joint)
        model.addFrame(pin.Frame(added, jid, model.getFrameId(joint), pin.SE3(np.eye(3), np.array(xyz)),
                                 pin.FrameType.OP_FRAME), False)
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model, visual = pin.buildReducedModel(model, visual, ids, q0)
        keep = [i for i in range(wrapper.model.nq) if not any(
            wrapper.model.idx_qs[j] <= i < wrapper.model.idx_qs[j] + wrapper.model.nqs[j] for j in ids)]
        q0 = q0[keep]
    contacts = _add_point_feet(model, q0, *POINT_FEET[name]) if name in POINT_FEET else []
    robot = Robot(model, name, q_rest=q0, end_effector=frame, visual_model=visual)
    if name in FEET:
        robot.q_rest = robot.standing(robot.q_rest, *FEET[name])
    if contacts:  # the point feet on z = 0
        pin.framesForwardKinematics(model, robot.data, robot.q_rest)
        robot.q_rest[2] -= min(robot.data.oMf[model.getFrameId(c)].translation[2] for c in contacts)
        robot._fresh_data()
    return robot


def _add_point_feet(model: pin.Model, q0: np.ndarray, feet: tuple[str, ...], centre, radius: float) -> list[str]:
    """Add a frame ``<leg>_contact`` at the lowest point, at ``q0``, of each foot's sphere
    (:data:`POINT_FEET`), world-aligned at ``q0``; returns their names."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    added = []
    for foot in feet:
        fid = model.getFrameId(foot)
        R = data.oMf[fid].rotation
        lowest = np.asarray(centre, dtype=float) - radius * R.T[:, 2]  # −r·(world z) in the foot's axes
        name = f"{foot.removesuffix('_foot')}_contact"
        model.addFrame(pin.Frame(name, model.frames[fid].parentJoint, fid,
                                 model.frames[fid].placement * pin.SE3(R.T, lowest), pin.FrameType.OP_FRAME), False)
        added.append(name)
    return added


def joint_velocities(model: pin.Model, joints, where: str, what: str = "actuated") -> tuple[list[int], list[str]]:
    """The velocity indices of ``joints`` (joint names, each once, at least one; ``what`` names the
    list in messages, ``where`` its owner) and their names (a joint of several velocities gives
    ``name[k]`` per velocity). An unknown name is refused naming the close matches
    (:class:`~gaussqp.UnknownFrameError`), anything else misfit with a :class:`~gaussqp.DefinitionError`."""
    if isinstance(joints, (str, bytes)) or not hasattr(joints, "__iter__"):
        raise DefinitionError(f"{where}: {what} must be a list of joint names, got {joints!r:.80}")
    joints = list(joints)
    known = [model.names[j] for j in range(1, model.njoints)]
    if not joints:
        raise DefinitionError(f"{where}: {what} is empty — name at least one joint (the joints: {known})")
    for joint in joints:
        if not isinstance(joint, str) or joint not in known:
            hint = difflib.get_close_matches(str(joint), known, n=3, cutoff=0.5)
            raise UnknownFrameError(f"{where}: no joint {joint!r:.80} ({what})"
                                    + (f"; did you mean {' or '.join(map(repr, hint))}?" if hint else
                                       f"; the joints are {known if len(known) <= 12 else known[:12] + ['…']}"))
    twice = sorted({j for j in joints if joints.count(j) > 1})
    if twice:
        raise DefinitionError(f"{where}: joint(s) {twice} listed more than once in {what}")
    idx: list[int] = []
    names: list[str] = []
    for joint in joints:
        j = model.getJointId(joint)
        idx += range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])
        names += [joint] if model.nvs[j] == 1 else [f"{joint}[{k}]" for k in range(model.nvs[j])]
    return idx, names


def actuation(model: pin.Model, joints, robot: str) -> tuple[np.ndarray, list[str], np.ndarray]:
    """``(D, actuator names, u_max)`` for a robot driven at ``joints`` (:func:`joint_velocities`):
    ``D`` the ``nv × m`` columns of the identity of their velocities (one actuator per velocity),
    ``u_max`` their URDF efforts (``inf`` where it writes none, ``effort="0"``)."""
    idx, names = joint_velocities(model, joints, f"robot {robot!r}")
    effort = np.asarray(model.effortLimit, dtype=float)[idx]
    return np.eye(model.nv)[:, np.array(idx, dtype=int)], names, np.where(effort > 0, effort, np.inf)


def muscle_matrix(moment_arms) -> np.ndarray:
    """The paper's eq. (20) for ``k`` joints: one antagonistic pair per joint,
    ``D[j, 2j] = −l_j`` (extensor) and ``D[j, 2j + 1] = +l_j`` (flexor); ``D`` is ``k × 2k``."""
    arms = as_real(moment_arms, "moment arms").reshape(-1)
    if np.any(arms <= 0) or not np.all(np.isfinite(arms)):
        raise DefinitionError(f"moment arms must be finite and > 0, got {arms}")
    D = np.zeros((arms.size, 2 * arms.size))
    for j, arm in enumerate(arms):
        D[j, 2 * j], D[j, 2 * j + 1] = -arm, arm
    return D


def shipped_robot_path(name: str) -> Path | None:
    """Path of the URDF of a robot shipped in ``robots/``, or ``None``."""
    for folder in SHIPPED_ROBOT_DIRS:
        path = folder / f"{name}.urdf"
        if path.is_file():
            return path
    return None


def _load_urdf(path: Path, name: str, floating_base: bool = False) -> Robot:
    """A URDF, with the actuation and loop closures of a ``<name>.json`` beside it when there is one.

    Sidecar keys: ``moment_arms``, ``muscles``, ``force_min``, ``force_max`` (muscle pairs, eq. 20);
    ``actuated`` (joint names: ``D`` selects them), ``loop_closures`` (pairs of frames whose
    origins coincide), ``q_rest``, ``end_effector``.
    """
    try:
        model = (pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()) if floating_base
                 else pin.buildModelFromUrdf(str(path)))
    except Exception as exc:  # pinocchio raises bare RuntimeError/ValueError
        raise UnknownRobotError(f"cannot read URDF {path}: {exc}") from exc
    end_effector = model.frames[model.nframes - 1].name if model.nframes > 1 else None
    sidecar = path.with_suffix(".json")
    spec = json.loads(sidecar.read_text()) if sidecar.is_file() else {}
    kw: dict = {"end_effector": spec.get("end_effector", end_effector), "q_rest": spec.get("q_rest")}
    if floating_base and ("moment_arms" in spec or "actuated" in spec):
        raise DefinitionError(f"robot {name!r}: floating_base=True cannot be combined with the actuation in {sidecar.name}")
    if "moment_arms" in spec:
        D = muscle_matrix(spec["moment_arms"])
        kw.update(D=D, u_min=spec["force_min"], u_max=np.full(D.shape[1], float(spec["force_max"])),
                  actuator_names=spec["muscles"])
    elif "actuated" in spec:
        D, names, u_max = actuation(model, spec["actuated"], name)
        kw.update(D=D, u_max=u_max, actuator_names=names)
    try:
        visual = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL)
    except Exception:  # meshes the URDF names but that are not on this machine: no visuals
        visual = None
    robot = Robot(model, name, visual_model=visual, **kw)
    attachments = spec.get("attachments", {})
    robot.muscle_paths = {m: attachments[m] for m in kw.get("actuator_names", []) if m in attachments}
    for a, b in spec.get("loop_closures", []):
        robot.frame_id(a), robot.frame_id(b)
        robot.loop_closures.append((a, b))
    return robot


def load_robot(name: str | Path, armature: float | np.ndarray | None = None, *,
               floating_base: bool = False, actuated: list[str] | None = None) -> Robot:
    """Load a robot by name or URDF path.

    Resolution order: a robot shipped in ``robots/`` (``"prismatic2"``, the paper's Example 1;
    ``"muscle_arm"``, a planar two-joint arm driven by four muscles, eq. 20; ``"five_bar"``, a
    planar closed chain with two actuated joints),
    an example-robot-data robot (``"panda"`` as a 7-DOF arm with the fingers locked, ``"ur5"``,
    ``"kinova"``, ``"talos"`` and the rest of its catalogue), then a path to a ``.urdf`` file.
    ``armature`` (kg·m², scalar or per joint) adds rotor inertia to the model.
    ``floating_base=True`` gives a URDF a free-flyer root (example-robot-data's legged robots,
    ``"talos"`` among them, have one already): ``D`` then selects the actuated joints and the
    configuration's quaternion stays on the Lie group (``pinocchio.integrate``/``difference``).
    ``"talos"`` is ``talos_reduced.urdf`` on a free-flyer (nq 39, nv 38, 32 actuators), standing
    in its SRDF ``half_sitting`` posture lowered so that its soles' lowest corner is at z = 0.
    ``"g1"`` is Unitree's g1 (``g1_29dof_rev_1_0.urdf``, 33.3 kg; nq 36, nv 35, 29 actuators) with
    sole frames ``left_sole`` / ``right_sole`` added at the bottom of its feet (0.17 × 0.05 m, see
    :data:`FEET`), standing knees bent (:data:`_REFERENCE_POSTURES`) with its soles on z = 0.
    ``"go2"`` is Unitree's go2 quadruped (16.1 kg; nq 19, nv 18, 12 actuators) in its SRDF
    ``standing`` posture, with point-foot frames ``FL_contact``, ``FR_contact``, ``RL_contact``,
    ``RR_contact`` at the bottom of its foot spheres, on z = 0 (:data:`POINT_FEET`).
    ``"double_pendulum"`` (two revolute joints about x, upright at ``q = 0``) has a ``tip`` frame
    added at the end of its second link.
    ``"panda_diff_drive"`` is the Panda on a differential-drive base (nq = nv = 12, 9 actuators:
    two wheels and the arm; the wheels roll without slipping, a nonholonomic constraint), and
    ``"panda_omni"`` the same on a holonomic base (nq = nv = 10, all actuated): :mod:`gaussqp.mobile`.
    ``actuated`` (joint names) declares which joints have motors, for any robot
    (:meth:`Robot.with_actuated`): ``load_robot("double_pendulum", actuated=["joint2"])`` is the
    acrobot, ``["joint1"]`` the pendubot.
    """
    if not isinstance(name, (str, Path)):
        raise UnknownRobotError(f"a robot is a name or a path to a .urdf file, got {name!r:.80} ({type(name).__name__})")
    if not isinstance(floating_base, (bool, np.bool_)):
        raise DefinitionError(f"load_robot({name!r}): floating_base must be True or False, got {floating_base!r:.80}")
    from .mobile import MOBILE_ROBOTS, mobile_panda

    text = str(name)
    shipped = shipped_robot_path(text)
    if shipped is not None:
        robot = _load_urdf(shipped, text, floating_base)
    elif text in MOBILE_ROBOTS:
        if floating_base:
            raise DefinitionError(f"load_robot({text!r}, floating_base=True): a mobile manipulator's base is "
                                  "planar (its own joints), not a free-flyer")
        robot = mobile_panda(text)
    elif text.endswith(".urdf"):
        path = Path(text)
        if not path.is_file():
            raise UnknownRobotError(f"URDF file {path} does not exist")
        robot = _load_urdf(path, path.stem, floating_base)
    else:
        import example_robot_data

        if text not in example_robot_data.ROBOTS:
            ships = sorted(p.stem for d in SHIPPED_ROBOT_DIRS if d.is_dir() for p in d.glob("*.urdf"))
            close = difflib.get_close_matches(text, ships + sorted(MOBILE_ROBOTS) + sorted(example_robot_data.ROBOTS),
                                              n=3, cutoff=0.6)
            hint = f" — did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise UnknownRobotError(
                f"unknown robot {text!r}{hint}: not shipped by gaussqp ({ships}), not in example-robot-data "
                f"(e.g. {sorted(_ERD_ROBOTS)}), and not a path to a .urdf file"
            )
        robot = _load_erd(text)
        if floating_base and not robot.floating:
            raise DefinitionError(f"load_robot({text!r}, floating_base=True): floating_base applies to URDF files; "
                                  f"example-robot-data's {text!r} comes with its own (fixed) base")
    robot = robot if actuated is None else robot.with_actuated(actuated)
    return robot if armature is None else robot.with_armature(armature)

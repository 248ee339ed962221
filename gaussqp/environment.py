"""Things the simulated robot touches: rigid planes (a wall or a table).

Two models, both inside Pinocchio's constraint dynamics (no penalty):

* :class:`Table` — a unilateral point contact with Coulomb friction (Pinocchio's
  ``PointContactConstraintModel`` with a friction coefficient, solved at velocity level by its
  ADMM constraint solver every step): the hand presses, sticks, slides once the tangential force
  reaches ``μ f_n``, and lifts off.
* :class:`Surface` — a bilateral, frictionless plane for hybrid force/position control, where the
  hand must slide freely while pressing.

The :class:`Surface` is modelled inside Pinocchio's constraint dynamics, not with a penalty: the plant
model gets a light carriage that slides on the plane (two prismatic joints along the plane's
tangents), and the hand's contact point is closed onto the carriage by a point constraint. The
hand can therefore slide freely along the plane while the plane holds it in the normal
direction, and the constraint force is the contact force. Limits: the contact is bilateral
(it would also pull; the tests check that the normal force stays pressing) and frictionless,
and the carriage's 2 mg feel gravity (≈ 2e-5 N on the hand).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .errors import DefinitionError
from .linalg import as_scalar, as_vector
from .robot import Robot


def _named(name, kind: str) -> str:
    if not isinstance(name, str) or not name:
        raise DefinitionError(f"a {kind}'s name must be a non-empty string, got {name!r:.80}")
    return name


class Plant(Robot):
    """The robot as the simulator sees it: its model plus what it touches — frictional point
    contacts (:class:`Table`, :class:`Floor`) and, with a :class:`Surface`, the carriage's extra
    joints after the robot's (``robot_part`` is then the robot alone, whose state is the first
    ``nq`` / ``nv`` entries of the plant's). Made by the environments' ``attach``; a plain
    :class:`~gaussqp.Robot` is a plant that touches nothing."""

    frictional_contacts: list[FrictionalContact]
    robot_part: Robot | None

    @classmethod
    def around(cls, robot: Robot, contacts=(), robot_part: Robot | None = None) -> Plant:
        """A copy of ``robot`` (a plant already: its contacts kept) that also touches ``contacts``."""
        copied = robot.copy()
        copied.__class__ = cls  # the same attributes, plus the environment's
        plant: Plant = copied  # type: ignore[assignment]  # (its class is Plant now)
        plant.frictional_contacts = contacts_of(robot) + list(contacts)
        plant.robot_part = robot_part if robot_part is not None else (
            robot.robot_part if isinstance(robot, Plant) else None)
        return plant

    def copy(self) -> Plant:
        """An independent copy (its own Pinocchio model and data, its own contact list)."""
        other = super().copy()
        assert isinstance(other, Plant)
        other.frictional_contacts = list(self.frictional_contacts)
        return other


def contacts_of(plant: Robot) -> list[FrictionalContact]:
    """The frictional contacts a plant simulates (none for a plain robot)."""
    return plant.frictional_contacts if isinstance(plant, Plant) else []


def body_of(plant: Robot) -> Robot:
    """The robot part of a plant (the plant itself unless a :class:`Surface` added joints)."""
    return plant.robot_part if isinstance(plant, Plant) and plant.robot_part is not None else plant


#: Mass of each of the two sliding carriage bodies [kg]: negligible against the arm (its
#: accelerations are set by the closure, so the tiny mass does not make the dynamics stiff).
CARRIAGE_MASS = 1e-6


class Surface:
    """The plane through ``point`` with unit ``normal`` pointing towards the robot's side."""

    def __init__(self, point, normal, name: str = "surface") -> None:
        name = _named(name, "surface")
        self.point = as_vector(point, 3, "surface point")
        n = as_vector(normal, 3, "surface normal")
        if np.linalg.norm(n) < 1e-9:
            raise DefinitionError("surface normal must be non-zero")
        self.normal = n / np.linalg.norm(n)
        t1 = np.cross(self.normal, [1.0, 0.0, 0.0])
        if np.linalg.norm(t1) < 1e-6:
            t1 = np.cross(self.normal, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        self.tangents = (t1, np.cross(self.normal, t1))
        self.name = name

    def signed_distance(self, p: np.ndarray) -> float:
        """Signed distance [m] from the surface to point ``p`` (positive on the free side)."""
        return float(self.normal @ (p - self.point))

    def attach(self, robot: Robot, frame: str, q0) -> tuple[Plant, np.ndarray]:
        """The plant: ``robot`` plus the surface's carriage, with ``frame`` closed onto it.

        ``q0`` (the robot's configuration) must put ``frame`` on the surface; returns the plant
        and its initial configuration (``q0`` followed by the carriage coordinates).
        """
        if not isinstance(robot, Robot):
            raise DefinitionError(f"{self.name}: attach() needs a gaussqp.Robot, got {type(robot).__name__}")
        if not isinstance(frame, str):
            raise DefinitionError(f"{self.name}: the frame on it must be a frame name, got {frame!r:.80}")
        q0 = robot.configuration(q0, "q0")
        robot.update(q0, np.zeros(robot.nv))
        p = robot.frame_placement(robot.frame_id(frame)).translation.copy()
        if abs(self.signed_distance(p)) > 1e-6:
            raise DefinitionError(f"frame {frame!r} is {self.signed_distance(p):.4g} m from {self.name}; "
                                "a contact must start on the surface")
        model = pin.Model(robot.model)
        j1 = model.addJoint(0, pin.JointModelPrismaticUnaligned(self.tangents[0]), pin.SE3(np.eye(3), self.point),
                            f"{self.name}_t1")
        model.appendBodyToJoint(j1, pin.Inertia.FromSphere(CARRIAGE_MASS, 0.01), pin.SE3.Identity())
        j2 = model.addJoint(j1, pin.JointModelPrismaticUnaligned(self.tangents[1]), pin.SE3.Identity(),
                            f"{self.name}_t2")
        model.appendBodyToJoint(j2, pin.Inertia.FromSphere(CARRIAGE_MASS, 0.01), pin.SE3.Identity())
        carriage = f"{self.name}_carriage"
        model.addFrame(pin.Frame(carriage, j2, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        model.armature = np.concatenate([robot.model.armature, np.zeros(2)])
        D = np.vstack([robot.D, np.zeros((2, robot.nu))])
        s = np.array([t @ (p - self.point) for t in self.tangents])
        joined = Robot(model, f"{robot.name} on {self.name}", q_rest=np.concatenate([q0, s]), D=D,
                       u_max=robot.u_max, u_min=robot.u_min, end_effector=robot.end_effector,
                       visual_model=robot.visual_model, actuator_names=robot.actuator_names)
        joined.loop_closures = list(robot.loop_closures) + [(frame, carriage)]
        plant = Plant.around(joined, contacts_of(robot), robot_part=robot)
        return plant, plant.q_rest.copy()


@dataclass
class FrictionalContact:
    """A unilateral point contact of a point of ``frame`` (``offset`` in the frame, default its
    origin) with the plane through ``point`` with normal ``normal``."""

    frame: str
    point: np.ndarray
    normal: np.ndarray
    mu: float
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    group: str = ""  #: what the point belongs to (a sole), for reports


class Floor:
    """A flat floor at height ``height`` (normal +z) the robot stands on: each rectangular sole
    touches it at its four corners, each point foot at its one contact point, each point a
    unilateral contact with Coulomb friction ``mu`` (as :class:`Table`) — so a foot can lift, tilt
    and slip."""

    def __init__(self, height: float = 0.0, mu: float = 0.3, name: str = "floor") -> None:
        name = _named(name, "floor")
        self.height = as_scalar(height, "floor height [m]")
        self.mu = as_scalar(mu, "floor friction mu", lo=0.0)
        self.name = name

    def attach(self, robot: Robot, soles: Mapping[str, tuple[float, float]] | None = None,
               points: Mapping[str, object] | Sequence[str] | None = None) -> Plant:
        """A copy of ``robot`` (the plant) whose ``soles`` (frame → length × width [m], the rectangle
        centred on the frame) and point feet ``points`` rest on this floor.

        A point foot touches the floor at one point fixed to its frame: ``points`` maps each foot
        frame to that point's offset from the frame origin in the frame's axes (3 numbers [m]; e.g.
        a foot sphere's lowest point, ``R_footᵀ (−r e_z)`` from its centre in the standing pose), or
        is a list of frames that sit at their contact points (offset 0 — go2's ``FL_contact`` …,
        :data:`gaussqp.robot.POINT_FEET`). Raises :class:`~gaussqp.DefinitionError` naming the
        sole or foot at fault.
        """
        if not isinstance(robot, Robot):
            raise DefinitionError(f"{self.name}: attach() needs a gaussqp.Robot, got {type(robot).__name__}")
        feet = self._point_feet(points)
        if soles is None and feet:
            soles = {}
        if not isinstance(soles, Mapping) or not (soles or feet):
            raise DefinitionError(f"{self.name}: soles must be a non-empty mapping sole frame → (length, width) [m], "
                                  f"e.g. {{'left_sole_link': (0.20, 0.13)}} (or give point feet: points=[frame, …]), "
                                  f"got {soles!r:.80}")
        if not robot.floating:
            raise DefinitionError(f"{self.name}: robot {robot.name!r} has no free-flyer root, so it cannot stand on its "
                                  f"{'soles' if soles else 'feet'} {sorted(map(str, soles or feet))}; a floor is for a "
                                  "floating base (an arm's hand on a plane: environment.Table)")
        contacts = []
        for frame, size in soles.items():
            self._foot_frame(robot, frame, "sole")
            dims = as_vector(size, 2, f"{self.name}: sole {frame!r} size (length, width) [m]")
            if np.any(dims <= 0):
                raise DefinitionError(f"{self.name}: sole {frame!r}: length and width must be > 0 m, got {size!r}")
            length, width = float(dims[0]), float(dims[1])
            for sx in (1, -1):
                for sy in (1, -1):
                    contacts.append(self._contact(frame, np.array([0.5 * sx * length, 0.5 * sy * width, 0.0])))
        for frame, offset in feet.items():
            if frame in soles:
                raise DefinitionError(f"{self.name}: frame {frame!r} is given both as a sole and as a point foot")
            self._foot_frame(robot, frame, "point foot")
            contacts.append(self._contact(frame, offset))
        plant = Plant.around(robot, contacts)
        plant.name = f"{robot.name} on {self.name}"
        return plant

    def _point_feet(self, points) -> dict[str, np.ndarray]:
        """``points`` as frame → offset [m] (in the frame's axes), checked."""
        if points is None:
            return {}
        if isinstance(points, Mapping):
            items = list(points.items())
        elif isinstance(points, (str, bytes)) or not hasattr(points, "__iter__"):
            raise DefinitionError(f"{self.name}: points must be a list of foot frames or a mapping foot frame → offset "
                                  f"(3 numbers [m] in the frame), got {points!r:.80}")
        else:
            items = [(frame, (0.0, 0.0, 0.0)) for frame in points]
        feet: dict[str, np.ndarray] = {}
        for frame, offset in items:
            if not isinstance(frame, str):
                raise DefinitionError(f"{self.name}: a point foot is a frame name, got {frame!r:.80}")
            if frame in feet:
                raise DefinitionError(f"{self.name}: point foot {frame!r} is given twice")
            feet[frame] = as_vector(offset, 3, f"{self.name}: point foot {frame!r} offset (in the frame) [m]")
        return feet

    def _foot_frame(self, robot: Robot, frame, what: str) -> None:
        """A frame of ``robot`` that a joint moves, else a :class:`~gaussqp.DefinitionError`."""
        if not isinstance(frame, str):
            raise DefinitionError(f"{self.name}: a {what} is a frame name, got {frame!r:.80}")
        if robot.model.frames[robot.frame_id(frame)].parentJoint == 0:
            raise DefinitionError(f"{self.name}: {what} frame {frame!r} is fixed to the world, not a foot")

    def _contact(self, frame: str, offset: np.ndarray) -> FrictionalContact:
        """The frictional contact of the point ``offset`` (in ``frame``) with this floor."""
        return FrictionalContact(frame, np.array([0.0, 0.0, self.height]), np.array([0.0, 0.0, 1.0]), self.mu,
                                 offset, frame)


class Table:
    """A plane the robot's frame presses on, lifts off and slides over with friction ``mu``."""

    def __init__(self, point, normal=(0.0, 0.0, 1.0), mu: float = 0.5, name: str = "table") -> None:
        name = _named(name, "table")
        self.point = as_vector(point, 3, "table point")
        n = as_vector(normal, 3, "table normal")
        mu = as_scalar(mu, f"{name}: friction mu", lo=0.0)
        if np.linalg.norm(n) < 1e-9:
            raise DefinitionError(f"{name}: need a non-zero normal, got {normal}")
        self.normal, self.mu, self.name = n / np.linalg.norm(n), mu, name

    def attach(self, robot: Robot, frame: str) -> Plant:
        """A copy of ``robot`` (the plant) whose ``frame`` touches this table."""
        if not isinstance(robot, Robot):
            raise DefinitionError(f"{self.name}: attach() needs a gaussqp.Robot, got {type(robot).__name__}")
        if not isinstance(frame, str):
            raise DefinitionError(f"{self.name}: the frame touching it must be a frame name, got {frame!r:.80}")
        robot.frame_id(frame)
        plant = Plant.around(robot, [FrictionalContact(frame, self.point, self.normal, self.mu)])
        plant.name = f"{robot.name} on {self.name}"
        return plant

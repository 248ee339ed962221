"""A frame's orientation (a torso or a base upright), the angular part of eq. (25) on SO(3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError, ShapeError
from ..linalg import as_matrix
from ..robot import Robot, RobotState
from ..trajectories import FixedRotation, Orientation, Sample
from .base import Task, TaskEquation, frame_name, named


def as_rotation(rotation, name: str) -> np.ndarray:
    """A 3 × 3 rotation matrix (or the rotation of a ``pinocchio.SE3``), checked orthonormal, det +1."""
    if isinstance(rotation, pin.SE3):
        rotation = rotation.rotation
    R = as_matrix(rotation, (3, 3), name)
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-8) or np.linalg.det(R) < 0:
        raise ShapeError(f"{name} is not a rotation matrix")
    return R


def as_orientation(target, name: str) -> Orientation:
    """A desired orientation: an :class:`~gaussqp.trajectories.Orientation` (any object with a
    ``rotation(t) -> (R, ω, ω̇)`` method) as it is, or a fixed rotation (:func:`as_rotation`)."""
    if callable(getattr(target, "rotation", None)):
        return target
    return FixedRotation(as_rotation(target, name))


def rotation_error(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The world-frame rotation error ``e_R = log₃(R_d Rᵀ)`` (rad): the rotation vector from ``R`` to ``R_d``."""
    return pin.log3(R_d @ R.T)


class OrientationTask(Task):
    """Hold a frame at orientation ``rotation`` (world axes; a fixed 3 × 3, or an
    :class:`~gaussqp.trajectories.Orientation` ``R_d(t)`` with ``ω_d``, ``ω̇_d``): 3 angular rows,
    ``A = J_ω``, ``b = ω̇_d + K_D (ω_d − ω) + K_P e_R − J̇_ω q̇`` with ``e_R = log₃(R_d Rᵀ)``.

    Logged position and target are rotation vectors ``log₃(R)`` and ``log₃(R_d)`` (rad).
    """

    unit = "rad"  #: of its logged position and error

    def __init__(self, frame: str, rotation=None, kp=100.0, kd=None, name: str | None = None,
                 weight: float | None = None, priority: int | None = None) -> None:
        frame = frame_name(frame, "OrientationTask")
        super().__init__(named(name, f"{frame} orientation"), 3, kp, kd, weight, priority)
        self.frame = frame
        self._given = None if rotation is None else as_orientation(rotation, f"task {self.name!r} rotation")

    @property
    def rotation(self) -> np.ndarray:
        """The desired rotation (a fixed one's matrix; an orientation trajectory's at ``t = 0``);
        without one given, the frame's at the rest posture, known once bound."""
        if self._given is None:
            raise DefinitionError(f"task {self.name!r}: no rotation was given, and it takes the frame's at the rest "
                                  "posture when a controller binds it")
        return self._given.rotation(0.0)[0]

    def bind(self, robot: Robot) -> None:
        """Resolve the frame; without a ``rotation``, hold the frame's orientation at the rest posture."""
        self._fid = robot.frame_id(self.frame)
        if self._given is None:
            robot.update(robot.q_rest, np.zeros(robot.nv))
            self._given = FixedRotation(robot.frame_placement(self._fid).rotation.copy())
        self.orientation: Orientation = self._given

    def set_target(self, target) -> None:
        """A new desired orientation: a rotation ``R_d`` (3 × 3, or a ``pinocchio.SE3``'s, checked
        orthonormal now) or an :class:`~gaussqp.trajectories.Orientation`."""
        self.orientation = self._given = as_orientation(target, f"task {self.name!r} rotation")

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A`` = the angular rows of ``J``, ``b = ω̇_d + K_D (ω_d − ω) + K_P log(R_d Rᵀ) − J̇_ω q̇``."""
        robot, fid = state.robot, self._fid
        J = robot.frame_jacobian(fid)[3:]
        R = robot.frame_placement(fid).rotation
        R_d, w_d, dw_d = self.orientation.rotation(t)
        error = rotation_error(R_d, R)
        b = self.attractor(Sample(error, w_d, dw_d), error, J @ state.v, robot.frame_drift(fid)[3:])  # (pos unread)
        return TaskEquation(J, b, pin.log3(R), pin.log3(R_d), error, w_d)

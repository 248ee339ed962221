"""Joint-space trajectory tracking (eqs. 15–17)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError
from ..linalg import as_vector
from ..robot import Robot, RobotState
from ..trajectories import Constant, Trajectory
from .base import Task, TaskEquation, as_trajectory


class JointTrajectoryTask(Task):
    """Track ``q_d(t)`` on all joints (``A = I``, eq. 16) with

    ``b = q̈_d + K_D (q̇_d − q̇) + K_P (q_d − q)`` — eq. (17) with its ``K_P`` sign corrected
    (the paper prints ``− K_P(q_d − q)``, which is unstable). Configurations are compared with
    ``pinocchio.difference``.
    """

    unit = "rad or m"  #: of its logged position and error

    def __init__(self, target, kp=100.0, kd=None, name: str = "joints", weight: float | None = None,
                 priority: int | None = None) -> None:
        if not isinstance(target, Trajectory):
            target = Constant(as_vector(target, None, f"task {name!r}: target"))
        trajectory = as_trajectory(target, target.dim, name)
        super().__init__(name, trajectory.dim, kp, kd, weight, priority)
        self.trajectory = trajectory

    def bind(self, robot: Robot) -> None:
        """Check the target's size against the robot (``nq = nv`` joints)."""
        if robot.nq != robot.nv:
            raise DefinitionError(f"task {self.name!r}: robot {robot.name!r} has nq = {robot.nq} ≠ nv = {robot.nv} "
                                "(continuous joints or a floating base); joint tracking needs nq = nv")
        if self.dim != robot.nv:
            raise DefinitionError(f"task {self.name!r}: target has {self.dim} joints, robot {robot.name!r} has {robot.nv}")
        self._A = np.eye(robot.nv)
        self._model = robot.model

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = I``, ``b = q̈_d + K_D (q̇_d − q̇) + K_P (q_d ⊖ q)``."""
        sample = self.trajectory(t)
        error = pin.difference(self._model, state.q, sample.pos)
        return TaskEquation(self._A, self.attractor(sample, error, state.v), state.q, sample.pos, error, sample.vel)

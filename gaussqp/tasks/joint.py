"""Joint-space trajectory tracking (eqs. 15–17)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError
from ..linalg import as_vector
from ..robot import Robot, RobotState, joint_velocities
from ..trajectories import Constant, Trajectory
from .base import Task, TaskEquation, as_trajectory


class JointTrajectoryTask(Task):
    """Track ``q_d(t)`` on all joints (``A = I``, eq. 16), or on ``joints`` only (``A = S``, their
    rows of the identity; one-velocity joints, ``q_d`` one number each — a mobile base's heading) with

    ``b = q̈_d + K_D (q̇_d − q̇) + K_P (q_d − q)`` — eq. (17) with its ``K_P`` sign corrected
    (the paper prints ``− K_P(q_d − q)``, which is unstable). Configurations are compared with
    ``pinocchio.difference``.
    """

    unit = "rad or m"  #: of its logged position and error

    def __init__(self, target, kp=100.0, kd=None, name: str = "joints", weight: float | None = None,
                 priority: int | None = None, joints: list[str] | None = None) -> None:
        if joints is not None and (isinstance(joints, str) or not hasattr(joints, "__iter__")):
            raise DefinitionError(f"task {name!r}: joints must be a list of joint names, got {joints!r:.80}")
        self.joints = None if joints is None else list(joints)
        if not isinstance(target, Trajectory):
            target = Constant(as_vector(target, None, f"task {name!r}: target"))
        trajectory = as_trajectory(target, target.dim, name)
        super().__init__(name, trajectory.dim, kp, kd, weight, priority)
        self.trajectory = trajectory

    def bind(self, robot: Robot) -> None:
        """Check the target's size against the robot (``nq = nv`` joints) or the task's joints."""
        self._model = robot.model
        self._rows: np.ndarray | None = None  # (all joints)
        self._iq: np.ndarray | None = None
        if self.joints is not None:
            rows, names = joint_velocities(robot.model, self.joints, f"task {self.name!r}", "joints")
            model = robot.model
            several = [j for j in self.joints if model.nqs[model.getJointId(j)] != 1 or model.nvs[model.getJointId(j)] != 1]
            if several:
                raise DefinitionError(f"task {self.name!r}: joints {several} are not one-coordinate joints "
                                      "(nq = nv = 1): a free-flyer's pose is a frame or orientation task's, a "
                                      "continuous joint's angle is not tracked by this task")
            if self.dim != len(rows):
                raise DefinitionError(f"task {self.name!r}: target has {self.dim} values for joints {names}")
            self._rows = np.array(rows)
            self._iq = np.array([model.idx_qs[model.getJointId(j)] for j in self.joints])
            self._A = np.eye(robot.nv)[self._rows]
            kinds = {model.joints[model.getJointId(j)].shortname()[len("JointModel"):][0] for j in self.joints}
            self.unit = {"R": "rad", "P": "m"}.get(kinds.pop(), self.unit) if len(kinds) == 1 else self.unit
            return
        if robot.nq != robot.nv:
            raise DefinitionError(f"task {self.name!r}: robot {robot.name!r} has nq = {robot.nq} ≠ nv = {robot.nv} "
                                "(continuous joints or a floating base); joint tracking needs nq = nv")
        if self.dim != robot.nv:
            raise DefinitionError(f"task {self.name!r}: target has {self.dim} joints, robot {robot.name!r} has {robot.nv}")
        self._A = np.eye(robot.nv)

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = I``, ``b = q̈_d + K_D (q̇_d − q̇) + K_P (q_d ⊖ q)``."""
        sample = self.trajectory(t)
        if self._rows is not None:  # one-coordinate joints: q_d − q, their rows
            position = state.q[self._iq]
            error = sample.pos - position
            return TaskEquation(self._A, self.attractor(sample, error, state.v[self._rows]), position, sample.pos,
                                error, sample.vel)
        error = pin.difference(self._model, state.q, sample.pos)
        return TaskEquation(self._A, self.attractor(sample, error, state.v), state.q, sample.pos, error, sample.vel)

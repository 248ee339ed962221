"""A posture on the actuated joints (the usual last-but-one level of a whole-body stack)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import DefinitionError, NonFiniteError
from ..linalg import as_real, as_vector
from ..robot import Robot, RobotState, joint_velocities
from .base import Task, TaskEquation, gain_matrix


class PostureTask(Task):
    """Hold the joints at ``target`` (a configuration, default the robot's reference posture):
    ``A = S`` (the rows of the joints: ``joints`` when given — e.g. a mobile manipulator's arm,
    leaving its base free — else all of them on a fixed base, all but the free-flyer's six on a
    floating base), ``b = K_D (0 − S q̇) + K_P S (q_d ⊖ q)`` with ``⊖`` Pinocchio's
    ``difference`` (the free-flyer is never asked to move by this task)."""

    unit = "rad"  #: of its logged position and error

    def __init__(self, target=None, kp=10.0, kd=None, name: str = "posture", weight: float | None = None,
                 priority: int | None = None, joints: list[str] | None = None) -> None:
        super().__init__(name, 1, 0.0, 0.0, weight, priority)  # gains sized at bind time
        if joints is not None and (isinstance(joints, str) or not hasattr(joints, "__iter__")):
            raise DefinitionError(f"task {name!r}: joints must be a list of joint names, got {joints!r:.80}")
        self.joints = None if joints is None else list(joints)
        for gain, what in ((kp, "kp"), (kd, "kd")):
            if gain is not None:  # refuse text, NaN, a negative or ragged gain now, not at bind
                g = as_real(gain, f"task {name!r} {what}")
                if g.ndim == 0:
                    gain_matrix(g, 1, f"task {name!r} {what}")
                elif not np.all(np.isfinite(g)):
                    raise NonFiniteError(f"task {name!r} {what} contains NaN or inf")
        if target is not None:
            as_vector(target, None, f"task {name!r} target")  # its size is checked at bind
        self._target, self._kp, self._kd = target, kp, kd

    def bind(self, robot: Robot) -> None:
        """Size the task on the robot's joints and check its target configuration."""
        first = 6 if robot.floating else 0
        rows = list(range(first, robot.nv)) if self.joints is None else \
            joint_velocities(robot.model, self.joints, f"task {self.name!r}", "joints")[0]
        if min(rows) < first:
            raise DefinitionError(f"task {self.name!r}: joints name the free-flyer {robot.model.names[1]!r}; a posture "
                                  "never moves the floating base (a CoM, frame or orientation task does)")
        self.dim = len(rows)
        self.Kp = gain_matrix(self._kp, self.dim, f"task {self.name!r} kp")
        self.Kd = gain_matrix(2.0 * np.sqrt(np.diag(self.Kp)) if self._kd is None else self._kd, self.dim,
                              f"task {self.name!r} kd")
        self.q_target = robot.q_rest.copy() if self._target is None else robot.configuration(
            self._target, f"task {self.name!r} target")
        self._rows = np.array(rows)
        self._configuration = robot.configuration
        self._A = np.eye(robot.nv)[self._rows]
        self._model = robot.model
        self._zero = np.zeros(self.dim)

    def set_target(self, target) -> None:
        """A new target configuration (``nq`` numbers; a base quaternion is normalised), checked
        against the robot the task is bound to; before ``bind``, kept for it."""
        if hasattr(self, "_configuration"):
            self.q_target = self._configuration(target, f"task {self.name!r} target")
        else:
            as_vector(target, None, f"task {self.name!r} target")
        self._target = target

    def set_gains(self, kp, kd=None) -> None:
        """New gains (a number or one per actuated joint; ``kd=None``: critical damping), checked
        against the robot the task is bound to; before ``bind``, kept for it."""
        if hasattr(self, "_configuration"):
            super().set_gains(kp, kd)
        self._kp, self._kd = kp, kd

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A`` selects the task's joints, ``b = K_P (q_d ⊖ q) − K_D q̇``."""
        error = pin.difference(self._model, state.q, self.q_target)[self._rows]
        v = state.v[self._rows]
        b = self.Kp @ error - self.Kd @ v
        return TaskEquation(self._A, b, -error, self._zero, error, self._zero)

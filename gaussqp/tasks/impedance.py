"""Impedance control (eqs. 33–34, corrected): the hand behaves like a mass–spring–damper.

Desired behaviour (33): ``M_d (ẍ_d − ẍ) + D_d (ẋ_d − ẋ) + P_d (x_d − x) = F_C`` with ``F_C`` the
measured contact force the robot exerts. As a task (34, corrected — the paper prints both signs
of ``F_C`` and ``M_d ẍ_d`` flipped): ``A = M_d J``,
``b = M_d ẍ_d + D_d (ẋ_d − J q̇) + P_d (x_d − f(q)) − F_C − M_d J̇ q̇``.
With ``N = M⁻²`` and ``N = M⁻¹`` this gives the paper's laws (35)/(36) and (37)/(38) as corrected
in docs/derivations.md; the controller must know ``F_C`` (``Controller(force_frame=...)``).
"""

from __future__ import annotations

import numpy as np

from ..errors import DefinitionError
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory, frame_name, gain_matrix, named


class ImpedanceTask(Task):
    """3-D translational impedance of a frame's origin about ``target(t)`` (eqs. 33–34)."""

    unit = "m"  #: of its logged position and error

    def __init__(self, frame: str, target, mass=1.0, damping=40.0, stiffness=400.0,
                 name: str | None = None) -> None:
        frame = frame_name(frame, "ImpedanceTask")
        super().__init__(named(name, f"{frame} impedance"), 3, stiffness, damping,
                         gain_names=("stiffness (P_d)", "damping (D_d)"))
        self.frame = frame
        self.trajectory = as_trajectory(target, 3, self.name)
        self.Md = gain_matrix(mass, 3, f"task {self.name!r} mass")
        if np.any(np.linalg.eigvalsh(0.5 * (self.Md + self.Md.T)) <= 0):
            raise DefinitionError(f"task {self.name!r}: the desired mass must be positive definite")

    def bind(self, robot: Robot) -> None:
        """Resolve the frame."""
        self._fid = robot.frame_id(self.frame)

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A = J`` and the impedance law's ``b`` with the measured force (the corrected eq. 38)."""
        robot, fid = state.robot, self._fid
        s = self.trajectory(t)
        J = robot.frame_jacobian(fid)[:3]
        x = robot.frame_placement(fid).translation.copy()
        F_C = np.zeros(3) if state.external_force is None else state.external_force
        Md = self.Md
        b = (Md @ s.acc + self.Kd @ (s.vel - J @ state.v) + self.Kp @ (s.pos - x) - F_C
             - Md @ robot.frame_drift(fid)[:3])
        return TaskEquation(Md @ J, b, x, s.pos, s.pos - x, s.vel)

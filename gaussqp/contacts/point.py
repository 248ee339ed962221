"""A point contact: the frame's origin does not move, its force stays in a friction pyramid."""

from __future__ import annotations

import numpy as np

from ..constraints.closure import ClosureEquation
from ..robot import RobotState
from .base import Contact


class PointContact(Contact):
    """``p̈ = 0`` for the frame origin (3 rows, contact axes); ``λ = (f_t1, f_t2, f_n)`` with the
    friction pyramid ``|f_t1| ≤ μ f_n``, ``|f_t2| ≤ μ f_n`` (a hand on a table)."""

    n_forces = 3

    def equation(self, state: RobotState) -> ClosureEquation:
        """``J q̈ = −J̇ q̇`` for the point (3 rows, in the contact's axes ``axes``, normal last)."""
        robot = state.robot
        Rt = self.axes.T
        J = Rt @ robot.frame_jacobian(self._fid)[:3]
        return ClosureEquation(J, -(Rt @ robot.frame_drift(self._fid)[:3]), self.name)

    def cone(self):
        """The friction pyramid: four faces ``|λ_t| ≤ μ λ_n`` (μ as given)."""
        mu = self.mu
        K = np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu]])
        return K, np.zeros(4), [f"friction pyramid of contact {self.name!r} (μ = {mu:g}) [N]"] * 4

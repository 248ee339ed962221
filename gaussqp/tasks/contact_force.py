"""A desired contact force as a task (hybrid control): ``f_n = F_d(t)`` on a contact's force.

The paper's hybrid law (41) adds ``J_φᵀ F_d`` to ``u1``, which Theorem 3 then projects out of
every direction the constraint blocks: on a rigid surface it exerts no force at all. Here the
force is an unknown of the problem (``M q̈ = D u + F + J_cᵀ f``, ``J_c q̈ = −J̇_c q̇``) and
``f_n = F_d`` is a hard row on it.
"""

from __future__ import annotations

import numpy as np

from ..contacts.surface import SurfaceContact
from ..errors import DefinitionError
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, as_trajectory, named


class ContactForceTask(Task):
    """Press with normal force ``force(t)`` [N] at ``contact`` (a :class:`SurfaceContact`)."""

    unit = "N"  #: of its logged position and error


    def __init__(self, contact: SurfaceContact, force, name: str | None = None, weight: float | None = None,
                 priority: int | None = None) -> None:
        if not isinstance(contact, SurfaceContact):
            raise DefinitionError(f"ContactForceTask needs a SurfaceContact, got {type(contact).__name__}")
        super().__init__(named(name, f"{contact.name} force"), 1, 0.0, 0.0, weight, priority)
        self.contact = contact
        self.trajectory = as_trajectory(force, 1, self.name)

    def bind(self, robot: Robot) -> None:
        """Checked by the controller, which places the contact in its stack of forces."""

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """One row on the stacked forces: this contact's normal force ``= force(t)``."""
        if id(self.contact) not in state.contact_slices:
            raise DefinitionError(f"task {self.name!r}: its contact {self.contact.name!r} is not among the "
                                "controller's contacts")
        offset, n_forces = state.contact_slices[id(self.contact)]
        A = np.zeros((1, n_forces))
        if self.contact.sliding:
            A[0, offset] = 1.0
        else:
            A[0, offset:offset + 3] = self.contact.normal
        s = self.trajectory(t)
        measured = np.full(1, np.nan) if state.external_force is None else \
            np.array([-self.contact.normal @ state.external_force])
        # the plane pushes with f_n along n, the robot presses with F_C = −f_n n: f_n = −n · F_C
        return TaskEquation(A, s.pos, measured, s.pos, s.pos - measured, s.vel, on_forces=True)

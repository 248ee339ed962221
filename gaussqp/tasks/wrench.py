"""A contact's wrench (or force) as a task: regularisation towards a reference, or a desired force."""

from __future__ import annotations

import numpy as np

from ..contacts.base import Contact
from ..errors import DefinitionError
from ..linalg import as_vector
from ..robot import Robot, RobotState
from .base import Task, TaskEquation, named


class ContactWrenchTask(Task):
    """``λ_c = λ_ref`` on contact ``contact``'s wrench (its ``size`` components in the contact axes:
    force, then torque for a sole). Soft (``weight``, e.g. 1e-3) it regularises the distribution of
    forces between contacts (TSID's force regularisation); hard or at a level it asks for a force.
    ``reference`` defaults to zero (no preferred wrench: the least one)."""

    unit = "N and N·m"  #: of its logged position and error

    def __init__(self, contact: Contact, reference=None, name: str | None = None, weight: float | None = 1e-3,
                 priority: int | None = None) -> None:
        if not isinstance(contact, Contact):
            raise DefinitionError(f"ContactWrenchTask needs a gaussqp.contacts.Contact, got {type(contact).__name__}")
        super().__init__(named(name, f"{contact.name} wrench"), contact.n_forces, 0.0, 0.0, weight, priority)
        self.contact = contact
        self.reference = np.zeros(contact.size) if reference is None else as_vector(
            reference, contact.n_forces, f"task {self.name!r} reference")

    def bind(self, robot: Robot) -> None:
        """The controller checks that the contact is among its contacts."""

    def set_target(self, target) -> None:
        """A new reference wrench (the contact's ``size`` numbers, in its axes), checked now."""
        self.reference = as_vector(target, self.dim, f"task {self.name!r} reference")

    def evaluate(self, state: RobotState, t: float) -> TaskEquation:
        """``A`` picks the contact's force block of ``f``, ``b`` = the desired wrench (``A f = b``)."""
        offset, n_forces = state.contact_slices.get(id(self.contact), (None, state.n_forces))
        A = np.zeros((self.dim, n_forces))
        if offset is not None:  # an inactive contact exerts nothing: the rows are empty
            A[:, offset:offset + self.dim] = np.eye(self.dim)
        return TaskEquation(A, self.reference, np.full(self.dim, np.nan), self.reference, np.zeros(self.dim),
                            on_forces=True)

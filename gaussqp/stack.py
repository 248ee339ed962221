"""The active contact set, changed between ticks: made and broken with the force ramped.

The controller's equalities with reaction forces are the robot's loop closures, then its
contacts (:mod:`gaussqp.contacts`, or the arm's :class:`~gaussqp.contacts.SurfaceContact`);
their forces are stacked in that order into ``f``. :meth:`ContactSet.remove` ramps a contact's
normal-force bounds ``[f_min, f_max]`` linearly to zero over ``duration`` seconds — through its
cone the whole wrench follows — and drops it at the end; :meth:`ContactSet.add` makes a contact
with the bounds ramped up from zero the same way. So the wrench, and with it the torques, change
no faster than the ramp implies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .constraints import LoopClosure
from .contacts import Contact, SurfaceContact
from .errors import DefinitionError
from .linalg import SPDSolver, as_scalar
from .robot import Robot

_NONE: tuple = ([], [], [])  # (never mutated by the callers)


@dataclass
class _Ramp:
    start: float  #: simulated time the ramp starts [s]
    duration: float  #: [s]
    rising: bool  #: True: being made (0 → 1); False: being removed (1 → 0)

    def activity(self, t: float) -> float:
        s = 1.0 if self.duration <= 0 else min(max((t - self.start) / self.duration, 0.0), 1.0)
        return s if self.rising else 1.0 - s


class ContactSet:
    """Loop closures and nonholonomic constraints (always active) and contacts (each active, being made, or being removed)."""

    def __init__(self, robot: Robot, contacts: list) -> None:
        self.robot = robot
        for item in robot.nonholonomic:
            if not all(hasattr(item, attr) for attr in ("bind", "equation", "n_forces", "name", "wrench")):
                raise DefinitionError(f"robot {robot.name!r}: nonholonomic holds {item!r:.80}, not a constraint "
                                      "(gaussqp.DifferentialDrive)")
        self.closures = [LoopClosure(a, b) for a, b in robot.loop_closures] + list(robot.nonholonomic)
        for closure in self.closures:
            closure.bind(robot)
        self.contacts: list = []
        self._ramps: dict[int, _Ramp] = {}
        self._placed: set[int] = set()  # contacts placed (Contact.place) at the first tick they were active
        for contact in contacts:
            self._check(contact)
            contact.bind(robot)
            self.contacts.append(contact)
        self._version = 0

    def _check(self, contact) -> None:
        if not isinstance(contact, (Contact, SurfaceContact)):
            raise DefinitionError(f"a contact must be a gaussqp contact (SoleContact, PointContact, SurfaceContact), "
                                  f"got {type(contact).__name__}")
        if any(c is contact or c.name == contact.name for c in getattr(self, "contacts", [])):
            raise DefinitionError(f"contact {contact.name!r} is already in the contact set")

    def find(self, name: str):
        """The contact called ``name`` (a :class:`DefinitionError` listing the names otherwise)."""
        if not isinstance(name, str):
            raise DefinitionError(f"a contact is named by a string, got {name!r:.80}; the contacts are "
                                  f"{[c.name for c in self.contacts]}")
        for contact in self.contacts:
            if contact.name == name:
                return contact
        raise DefinitionError(f"no contact {name!r}; the active contacts are {[c.name for c in self.contacts]}")

    def remove(self, name: str, t: float, duration: float = 0.1) -> None:
        """Break contact ``name``: its force ramps to zero from ``t`` over ``duration`` [s], then it goes."""
        contact = self.find(name)
        duration = as_scalar(duration, "contact removal duration [s]", lo=0.0)
        if not isinstance(contact, Contact):
            raise DefinitionError(f"contact {name!r} ({type(contact).__name__}) has no force bounds to ramp")
        self._ramps[id(contact)] = _Ramp(as_scalar(t, f"contact {name!r}: removal time t [s]", lo=0.0), duration,
                                         rising=False)

    def add(self, contact, t: float, duration: float = 0.1) -> None:
        """Make ``contact`` (its frame should be on the surface, at rest): its force bounds ramp up
        from zero at ``t`` over ``duration`` [s]."""
        self._check(contact)
        from .controller import claim  # (the controller imports this module)

        claim(self.robot, [contact])  # (not one bound to another robot)
        ramp = _Ramp(as_scalar(t, f"contact {contact.name!r}: time t [s] it is made", lo=0.0),
                     as_scalar(duration, f"contact {contact.name!r}: ramp duration [s]", lo=0.0), rising=True)
        contact.bind(self.robot)
        claim(self.robot, [contact], mark=True)
        self.contacts.append(contact)
        self._ramps[id(contact)] = ramp
        self._version += 1

    def update(self, t: float, commit: bool = True) -> list[tuple[Any, float]]:
        """The equalities active at ``t`` with their activity: closures first (activity 1), then
        contacts; a contact whose removal ramp has ended is dropped here (between ticks) —
        only left out of the answer, the set unchanged, with ``commit=False``."""
        done = [c for c in self.contacts if id(c) in self._ramps and not self._ramps[id(c)].rising
                and self._ramps[id(c)].activity(t) <= 0.0]
        if commit:
            for contact in done:
                self.contacts.remove(contact)
                del self._ramps[id(contact)]
                self._placed.discard(id(contact))
                self._version += 1
        out: list[tuple[object, float]] = [(c, 1.0) for c in self.closures]
        for contact in self.contacts:
            if not commit and any(contact is c for c in done):
                continue
            ramp = self._ramps.get(id(contact))
            out.append((contact, 1.0 if ramp is None else ramp.activity(t)))
        return out

    def equations(self, state, t: float, commit: bool = True):
        """The equalities active at ``t``: their closure equations (``J_c q̈ = γ``), their force rows
        (cones and bounds scaled by each contact's activity) and the activities; records in
        ``state`` where each one's force sits in the stacked ``f`` (``state.contact_slices``).
        ``commit=False`` leaves the set as it is (a look at ``t``, :meth:`Controller.problem`)."""
        if not self.closures and not self.contacts:  # an arm in free space: nothing to do per tick
            return _NONE
        active = self.update(t, commit)
        if commit:  # a contact made since the last tick takes the pose it is made in (SoleContact's axes)
            for item, _ in active:
                if isinstance(item, Contact) and id(item) not in self._placed:
                    item.place(state)
                    self._placed.add(id(item))
        n_forces = sum(item.n_forces for item, _ in active)
        offset = 0
        for item, _ in active:
            state.contact_slices[id(item)] = (offset, n_forces)
            offset += item.n_forces
        state.n_forces = n_forces
        closures = [item.equation(state) for item, _ in active]
        rows = [item.force_rows(state.contact_slices[id(item)][0], n_forces, activity)
                for item, activity in active if hasattr(item, "force_rows")]
        return closures, rows, [activity for _, activity in active]

    def layout(self, state) -> list[tuple[Any, int]]:
        """The closures and contacts of the tick ``state`` was made for, each with the offset of its
        force in the stacked ``f`` (``state.contact_slices``): what :attr:`Command.wrenches` reads."""
        slices = state.contact_slices
        return [(item, slices[id(item)][0]) for item in self.closures + self.contacts if id(item) in slices]

    def snapshot(self) -> tuple:
        """The set as it is (its contacts, their ramps, which are placed), for :meth:`restore`."""
        return list(self.contacts), dict(self._ramps), set(self._placed)

    def restore(self, snapshot: tuple) -> None:
        """The set as it was at :meth:`snapshot` (a scenario run again starts from its own start)."""
        contacts, ramps, placed = snapshot
        self.contacts, self._ramps, self._placed = list(contacts), dict(ramps), set(placed)
        self._version += 1

    @property
    def version(self) -> int:
        """Changes whenever the set of equalities changes (offsets into ``f`` move then)."""
        return self._version


def to_actuators(tau: np.ndarray, robot: Robot, closures: list, activities: list[float]) -> np.ndarray:
    """Generalised forces ``τ`` as actuator commands. With ``D = I``, ``τ``; without contacts,
    ``D⁺ τ``; with contacts, the actuator part of the least-norm ``(u, λ)`` with
    ``D u + J_cᵀ λ = τ``, each contact's rows scaled by its activity:
    ``u = Dᵀ (D Dᵀ + Σ a_i² J_iᵀ J_i)⁻¹ τ``. The contact wrenches carry what the actuators cannot
    (a floating base's weight), so gravity compensation maps to the static command that holds
    the robot still (``q̈0 = 0`` at rest) — not to the actuated part of ``C + G`` alone, which lets
    the robot fall; and a contact being removed hands its share back smoothly."""
    if robot.fully_actuated:
        return tau
    if not closures:
        return robot.D_pinv @ tau
    Jc = np.vstack([a * c.J for c, a in zip(closures, activities)])
    D = robot.D
    K = SPDSolver(D @ D.T + Jc.T @ Jc, "contact-consistent actuation [D, J_cᵀ][D, J_cᵀ]ᵀ")
    return D.T @ K.solve(tau)

"""The constraint interface: two-sided rows on accelerations and motor commands."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..errors import DefinitionError
from ..robot import Robot, RobotState


@dataclass
class Rows:
    """``lo ≤ G_q q̈ + G_u u + G_f f ≤ hi``; a ``None`` matrix means the term is absent, and
    ``"identity"`` that it is the identity (a box on q̈ or u — the common, cheap case). ``f`` is
    the stack of contact / closure forces (see :mod:`gaussqp.contacts.surface`)."""

    G_q: np.ndarray | str | None
    G_u: np.ndarray | str | None
    lo: np.ndarray
    hi: np.ndarray
    labels: list[str]  #: one human-readable name per row ("torque at 'panda_joint2' [N·m]")
    G_f: np.ndarray | None = None

    def evaluate(self, qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None) -> np.ndarray:
        """``G_q q̈ + G_u u + G_f f`` at a candidate answer."""
        terms = [x if isinstance(G, str) else G @ x
                 for G, x in ((self.G_q, qdd), (self.G_u, u), (self.G_f, f)) if G is not None and x is not None]
        out: np.ndarray = terms[0]
        for term in terms[1:]:
            out = out + term
        return out

    def magnitude(self, qdd: np.ndarray, u: np.ndarray, f: np.ndarray | None = None) -> np.ndarray:
        """``|G_q| |q̈| + |G_u| |u| + |G_f| |f|``: the size of what each row sums (its rounding's scale)."""
        out = np.zeros(self.lo.size)
        for G, x in ((self.G_q, qdd), (self.G_u, u), (self.G_f, f)):
            if G is not None and x is not None:
                out = out + (np.abs(x) if isinstance(G, str) else np.abs(G) @ np.abs(x))
        return out


class Constraint(ABC):
    """Base class: ``bind(robot)`` once, then ``rows(state)`` every tick.

    ``priority`` — ``None`` (the default): the rows are hard, above every level. An integer ``k``
    puts them at level ``k`` of a strict hierarchy (:mod:`gaussqp.hierarchy`): their violation is
    minimised there (each row's violation in units of its norm), after the levels above and before
    those below (a slack per row in that level's least squares, :mod:`gaussqp.active_set`). Set it
    with :meth:`at_level`.
    """

    name = "constraint"
    priority: int | None = None

    def at_level(self, priority: int) -> Constraint:
        """These rows at priority level ``priority`` (an integer ≥ 0) instead of hard; returns self."""
        if isinstance(priority, bool) or not isinstance(priority, int) or priority < 0:
            raise DefinitionError(f"{self.name}: priority must be an integer level >= 0, got {priority!r}")
        self.priority = priority
        return self

    def bind(self, robot: Robot) -> None:
        """Check sizes and names against ``robot`` once, before the first tick (a
        :class:`~gaussqp.GaussQPError` naming the misfit)."""

    @abstractmethod
    def rows(self, state: RobotState) -> Rows:
        """The two-sided rows ``lo ≤ G_q q̈ + G_u u + G_f f ≤ hi`` at ``state``: ``G_q`` is
        ``k × nv``, ``G_u`` ``k × nu``, ``G_f`` ``k × n_forces`` (or ``None`` / ``"identity"``),
        ``lo``/``hi`` of size ``k`` in the rows' units (N·m, rad/s², N), ``-inf``/``inf`` where
        open, one label per row. Finite where bounded; may raise a :class:`~gaussqp.GaussQPError`."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

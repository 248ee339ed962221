"""The contact interface: motion rows, force size, cone rows scaled by the contact's activity."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..constraints.base import Rows
from ..constraints.closure import ClosureEquation
from ..deprecation import renamed
from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector
from ..robot import Robot, RobotState


def contact_axes(normal: np.ndarray, forward: np.ndarray | None = None) -> np.ndarray:
    """Rotation whose columns are the contact axes ``(t1, t2, n)`` in world coordinates: ``n`` the
    unit normal, ``t1`` the projection of ``forward`` (default world x, or y if x is normal) on the
    contact plane."""
    n = normal / np.linalg.norm(normal)
    f = np.array([1.0, 0.0, 0.0]) if forward is None else forward
    t1 = f - (f @ n) * n
    if np.linalg.norm(t1) < 1e-6:
        t1 = np.array([0.0, 1.0, 0.0]) - n[1] * n
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(n, t1), n])


class Contact(ABC):
    """A frame held in contact: ``J_c q̈ = −J̇_c q̇`` in the contact axes, reaction ``J_cᵀ λ``.

    ``λ`` (``n_forces`` components, in the contact axes ``(t1, t2, n)`` at the frame origin — a force
    for a point, force then torque for a surface) is kept in the contact's cone by
    :meth:`force_rows`, with the normal force in ``[activity · f_min, activity · f_max]``: the
    activity ramps from 1 to 0 while the contact is being removed (and up while being made), so
    the whole wrench — bounded by the normal force through the cone — goes smoothly to zero.

    Parameters (for every contact): ``frame`` (the robot's frame in contact), ``normal`` (the
    surface normal pointing towards the robot, world axes), ``mu`` (Coulomb friction, ≥ 0),
    ``f_min``/``f_max`` [N] (bounds on the normal force, ``0 ≤ f_min ≤ f_max``), ``name``.
    """

    n_forces: int  #: components of λ
    size = renamed("n_forces")  #: (0.2: renamed ``n_forces``; read here, a DeprecationWarning)

    def __init__(self, frame: str, normal=(0.0, 0.0, 1.0), mu: float = 0.5, f_min: float = 0.0,
                 f_max: float = np.inf, name: str | None = None) -> None:
        if not isinstance(frame, str):
            raise DefinitionError(f"a contact's frame must be a frame name, got {frame!r}")
        n = as_vector(normal, 3, f"contact {frame!r}: normal")
        if np.linalg.norm(n) < 1e-9:
            raise DefinitionError(f"contact {frame!r}: the normal must be non-zero")
        if name is not None and (not isinstance(name, str) or not name):
            raise DefinitionError(f"contact {frame!r}: name must be a non-empty string (or None), got {name!r:.80}")
        self.frame = frame
        self.name = name or frame
        self.normal = n / np.linalg.norm(n)
        self.mu = as_scalar(mu, f"contact {self.name!r}: mu", lo=0.0)
        self.f_min = as_scalar(f_min, f"contact {self.name!r}: f_min [N]", lo=0.0)
        self.f_max = as_scalar(f_max, f"contact {self.name!r}: f_max [N]", lo=0.0, finite=False)
        if self.f_min > self.f_max:
            raise DefinitionError(f"contact {self.name!r}: f_min = {self.f_min:g} N > f_max = {self.f_max:g} N")
        self.axes = contact_axes(self.normal)

    def bind(self, robot: Robot) -> None:
        """Resolve the frame (an :class:`~gaussqp.UnknownFrameError` with close names if absent)."""
        if not isinstance(robot, Robot):
            raise DefinitionError(f"contact {self.name!r}: bind() needs a gaussqp.Robot, got {type(robot).__name__}")
        self._fid = robot.frame_id(self.frame)
        if robot.model.frames[self._fid].parentJoint == 0:
            raise DefinitionError(f"contact {self.name!r}: frame {self.frame!r} of robot {robot.name!r} is fixed to "
                                  "the world (no joint moves it): it cannot make or break a contact")

    def place(self, state: RobotState) -> None:
        """Fix what the contact takes from the pose it is made in (called by the contact set once,
        at the first tick the contact is active). Here nothing: the axes come from the normal."""

    @abstractmethod
    def equation(self, state: RobotState) -> ClosureEquation:
        """``J_c q̈ = γ`` (``γ = −J̇_c q̇``), rows in the contact axes (``size × nv``)."""

    def wrench(self, lam: np.ndarray) -> np.ndarray:
        """The wrench the surface exerts on the robot at the frame origin, world axes, force first
        (6): ``λ``'s components in the contact axes rotated to the world's (no torque from a point)."""
        w = np.zeros(6)
        w[:3] = self.axes @ lam[:3]
        if lam.size == 6:
            w[3:] = self.axes @ lam[3:]
        return w

    @abstractmethod
    def cone(self) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The cone ``K λ ≤ 0`` (rows ``K``, zeros) without the normal-force bounds, and a label per row."""

    def force_rows(self, offset: int, n_forces: int, activity: float = 1.0) -> Rows:
        """The cone and ``activity · f_min ≤ λ_n ≤ activity · f_max`` on this contact's block of the
        stacked forces (``offset`` … ``offset + size``)."""
        G, labels, lo, hi = self._rows_cached(offset, n_forces)
        lo, hi = lo.copy(), hi.copy()
        lo[0], hi[0] = activity * self.f_min, activity * self.f_max
        return Rows(None, None, lo, hi, labels, G_f=G)

    def _rows_cached(self, offset: int, n_forces: int):
        """The constant part of :meth:`force_rows` for this place in the stacked forces (``G`` is
        shared between ticks: nothing downstream writes into it)."""
        key = (offset, n_forces)
        if getattr(self, "_rows_key", None) != key:
            K, labels = self._cone_cached()
            G = np.zeros((K.shape[0] + 1, n_forces))
            G[0, offset + 2] = 1.0  # the normal force, third component of λ
            G[1:, offset:offset + self.n_forces] = K
            lo = np.concatenate([[0.0], np.full(K.shape[0], -np.inf)])
            hi = np.concatenate([[0.0], np.zeros(K.shape[0])])
            self._rows_key = key
            self._rows = (G, [f"normal force of contact {self.name!r} [N]"] + labels, lo, hi)
        return self._rows

    def _cone_cached(self):
        if not hasattr(self, "_cone"):
            K, _, labels = self.cone()
            self._cone = (K, labels)
        return self._cone

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

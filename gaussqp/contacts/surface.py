"""Contacts with a rigid surface whose force is an unknown of the problem (hybrid control).

The robot's frame touches the plane with unit normal ``n`` (pointing towards the robot). Sliding
(frictionless): one row ``nᵀ J q̈ = −nᵀ J̇ q̇`` and a normal force ``f_n`` (the plane pushes the
frame along ``n`` with ``f_n``; the robot presses with ``f_n``). Sticking: three rows (the point
does not move) and a force ``f`` in world axes, kept in the friction pyramid
``|t_i · f| ≤ μ n · f`` and ``n · f ≥ f_min`` by :meth:`SurfaceContact.rows`.
"""

from __future__ import annotations

import numpy as np

from ..constraints.base import Rows
from ..constraints.closure import ClosureEquation
from ..deprecation import renamed
from ..errors import DefinitionError
from ..linalg import as_scalar, as_vector
from ..robot import Robot, RobotState


class SurfaceContact:
    """A point contact of ``frame`` with a plane of normal ``normal`` (sliding or sticking).

    Not an inequality on its own: an equality ``J_c q̈ = γ`` (:meth:`equation`) whose reaction
    force is an unknown of the problem, bounded by :meth:`force_rows` — the same interface as
    :class:`gaussqp.contacts.Contact`; give it to ``Controller(contacts=...)``."""

    n_forces: int  #: components of its force: 1 sliding (the normal force), 3 sticking
    size = renamed("n_forces")  #: (0.2: renamed ``n_forces``; read here, a DeprecationWarning)

    def __init__(self, frame: str, normal, sliding: bool = True, mu: float | None = None,
                 min_normal_force: float = 0.0, name: str | None = None) -> None:
        if not isinstance(frame, str) or not frame:
            raise DefinitionError(f"SurfaceContact: the frame must be a frame name, got {frame!r:.80}")
        if not isinstance(sliding, (bool, np.bool_)):
            raise DefinitionError(f"contact {frame!r}: sliding must be True or False, got {sliding!r:.80}")
        if name is not None and (not isinstance(name, str) or not name):
            raise DefinitionError(f"contact {frame!r}: name must be a non-empty string (or None), got {name!r:.80}")
        n = as_vector(normal, 3, "contact normal")
        if np.linalg.norm(n) < 1e-9:
            raise DefinitionError("contact normal must be non-zero")
        self.normal = n / np.linalg.norm(n)
        if not sliding and mu is None:
            raise DefinitionError("a sticking contact needs a friction coefficient mu >= 0")
        mu = None if mu is None else as_scalar(mu, f"contact {frame!r}: friction coefficient mu", lo=0.0)
        f_min = as_scalar(min_normal_force, f"contact {frame!r}: min_normal_force [N]", lo=0.0)
        self.frame, self.sliding, self.mu, self.f_min = frame, bool(sliding), mu, f_min
        self.name = name or f"contact {frame}"
        t1 = np.cross(self.normal, [1.0, 0.0, 0.0])
        if np.linalg.norm(t1) < 1e-6:
            t1 = np.cross(self.normal, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        self.tangents = (t1, np.cross(self.normal, t1))
        self.n_forces = 1 if sliding else 3

    def bind(self, robot: Robot) -> None:
        """Resolve the frame (an :class:`~gaussqp.UnknownFrameError` with close names if absent)."""
        self._fid = robot.frame_id(self.frame)
        if robot.model.frames[self._fid].parentJoint == 0:
            raise DefinitionError(f"{self.name}: frame {self.frame!r} of robot {robot.name!r} is fixed to the world "
                                "(no joint moves it): it cannot touch a surface")

    def equation(self, state: RobotState) -> ClosureEquation:
        """The normal row ``nᵀ J q̈ = −nᵀ J̇ q̇`` (sliding), or all three (sticking), world axes."""
        robot = state.robot
        J = robot.frame_jacobian(self._fid)[:3]
        drift = robot.frame_drift(self._fid)[:3]
        if self.sliding:
            return ClosureEquation(self.normal[None, :] @ J, -np.array([self.normal @ drift]), self.name)
        return ClosureEquation(J, -drift, self.name)

    def wrench(self, lam: np.ndarray) -> np.ndarray:
        """The surface's force on the hand, world axes, as a wrench (force first, no torque): ``λ``
        itself (sticking), or ``λ n`` (sliding: the normal force alone)."""
        w = np.zeros(6)
        w[:3] = self.normal * lam[0] if self.sliding else lam
        return w

    def force_rows(self, offset: int, n_forces: int, activity: float = 1.0) -> Rows:
        """Friction pyramid and minimum normal force on this contact's block of the stacked forces
        (``activity`` is accepted for the contact-set interface; a surface contact is never ramped)."""
        n, (t1, t2) = self.normal, self.tangents
        if self.sliding:
            G = np.zeros((1, n_forces))
            G[0, offset] = 1.0
            return Rows(None, None, np.array([self.f_min]), np.array([np.inf]), [f"normal force of {self.name} [N]"],
                        G_f=G)
        mu = self.mu
        blocks = [n] + [t - mu * n for t in (t1, t2)] + [-t - mu * n for t in (t1, t2)]
        G = np.zeros((5, n_forces))
        G[:, offset:offset + 3] = np.array(blocks)
        lo = np.array([self.f_min, -np.inf, -np.inf, -np.inf, -np.inf])
        hi = np.array([np.inf, 0.0, 0.0, 0.0, 0.0])
        labels = [f"normal force of {self.name} [N]"] + [f"friction pyramid of {self.name} (μ = {mu:g}) [N]"] * 4
        return Rows(None, None, lo, hi, labels, G_f=G)

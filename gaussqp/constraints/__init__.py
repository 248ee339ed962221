"""Constraints: inequalities on ``x = (q̈, u)`` (actuator bounds, joint-limit acceleration bounds,
user rows) and equalities with reaction forces (loop closures).

Each constraint yields :class:`Rows` ``lo ≤ G_q q̈ + G_u u ≤ hi`` from the robot state; the QP
(:mod:`gaussqp.qp`) maps them onto its variables, and names a violated row in the user's terms.
"""

from .base import Constraint, Rows
from .closure import ClosureEquation, LoopClosure
from .contact import SurfaceContact
from .joint_limits import JointLimits
from .linear import LinearInequality
from .torque_bounds import TorqueBounds

__all__ = ["Constraint", "Rows", "TorqueBounds", "JointLimits", "LinearInequality", "ClosureEquation", "LoopClosure",
           "SurfaceContact"]

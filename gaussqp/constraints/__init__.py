"""Constraints: inequalities on ``x = (q̈, u)`` (actuator bounds, joint-limit acceleration bounds,
user rows) and equalities with reaction forces (loop closures; a differential drive's rolling
without slipping, nonholonomic).

Each constraint yields :class:`Rows` ``lo ≤ G_q q̈ + G_u u ≤ hi`` from the robot state; the QP
(:mod:`gaussqp.qp`) maps them onto its variables, and names a violated row in the user's terms.
"""

from ..deprecation import moved
from .base import Constraint, Rows
from .closure import ClosureEquation, LoopClosure
from .joint_limits import JointLimits
from .linear import LinearInequality
from .rolling import DifferentialDrive
from .torque_bounds import TorqueBounds

__all__ = ["Constraint", "Rows", "TorqueBounds", "JointLimits", "LinearInequality", "ClosureEquation", "LoopClosure",
           "DifferentialDrive"]
#: ``SurfaceContact`` moved to :mod:`gaussqp.contacts` in 0.2 (read here: a DeprecationWarning)
__getattr__ = moved(__name__, {"SurfaceContact": "gaussqp.contacts"})

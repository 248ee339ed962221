"""Tasks ``A(q, q̇, t) q̈ = b(q, q̇, t)`` (eq. 3), made attractors through eq. (9). One per module.

Motion tasks act on ``q̈``; force tasks (:class:`ContactForceTask`, :class:`ContactWrenchTask`) on
the stacked contact forces. Each is hard (the default), soft (``weight``) or at a strict priority
level (``priority``).
"""

from .base import Task, TaskEquation
from .com import CoMTask
from .contact_force import ContactForceTask
from .frame_pose import FramePoseTask
from .frame_position import FramePositionTask
from .impedance import ImpedanceTask
from .joint import JointTrajectoryTask
from .momentum import AngularMomentumTask
from .orientation import OrientationTask
from .posture import PostureTask
from .wrench import ContactWrenchTask

__all__ = ["Task", "TaskEquation", "JointTrajectoryTask", "FramePositionTask", "FramePoseTask", "ImpedanceTask",
           "ContactForceTask", "CoMTask", "OrientationTask", "PostureTask", "ContactWrenchTask",
           "AngularMomentumTask"]

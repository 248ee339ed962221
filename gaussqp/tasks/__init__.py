"""Tasks ``A(q, q̇, t) q̈ = b(q, q̇, t)`` (eq. 3), made attractors through eq. (9). One per module."""

from .base import Task, TaskEquation
from .contact_force import ContactForceTask
from .frame_pose import FramePoseTask
from .frame_position import FramePositionTask
from .impedance import ImpedanceTask
from .joint import JointTrajectoryTask

__all__ = ["Task", "TaskEquation", "JointTrajectoryTask", "FramePositionTask", "FramePoseTask", "ImpedanceTask", "ContactForceTask"]

"""Walking: footstep plans, a DCM walking pattern (CoM, ZMP, DCM) and swing-foot trajectories.

Plan the footsteps (:class:`FootstepPlan`), turn them into a timed pattern (:class:`WalkPattern`),
and feed its CoM (:meth:`WalkPattern.com_trajectory`) and feet (:meth:`WalkPattern.foot`) to the
controller's tasks, its :attr:`~WalkPattern.events` to the contact set — :class:`Walk` does
both, and reports what a run achieved. Importing it has no side effects. Derivation:
``docs/derivations.md``, "Walking: footsteps, DCM and swing feet".
"""

from .footsteps import FEET, SOLE, Footstep, FootstepPlan, StepLimits, wrap_angle
from .gait import Gait, GaitCoM, GaitWalk, RollPitchYaw
from .pattern import CoMTrajectory, WalkPattern
from .swing import FootTrajectory, SwingTrajectory, yaw_rotation
from .walk import Heading, Walk, start_footsteps

__all__ = ["FEET", "SOLE", "Footstep", "FootstepPlan", "StepLimits", "WalkPattern", "CoMTrajectory",
           "SwingTrajectory", "FootTrajectory", "wrap_angle", "yaw_rotation", "Walk", "Heading", "start_footsteps",
           "Gait", "GaitWalk", "GaitCoM", "RollPitchYaw"]

"""gaussqp — every robot controller as "meet the task exactly with the least motor effort under a metric N".

Peters, Mistry, Udwadia, Cory, Nakanishi & Schaal, *A unifying methodology for the control of
robotic systems* (2005): ``u = u1 + L (A M⁻¹ D L)⁺ (b − A M⁻¹ (F + D u1))`` with ``L Lᵀ = N⁻¹``.
"""

from .apps.scenario import load_scenario
from .closed_form import Solution, TaskResidualWarning, closed_form
from .constraints import JointLimits, LinearInequality, LoopClosure, SurfaceContact, TorqueBounds
from .contacts import PointContact, SoleContact
from .controller import Command, Controller
from .environment import Floor, Surface, Table
from .errors import (
    DefinitionError,
    GaussQPError,
    InfeasibleProblemError,
    InfeasibleTaskError,
    MetricError,
    ModelError,
    NonFiniteError,
    PlantError,
    ScenarioError,
    ShapeError,
    SolverError,
    UnknownFrameError,
    UnknownRobotError,
)
from .joint_laws import GravityCompensation, JointLaw, RestPosture, paper_joint_law
from .metrics import Metric, as_metric, torque_limited
from .robot import Robot, RobotState, load_robot
from .sim import SimulationResult, simulate
from .tasks import (
    CoMTask,
    ContactForceTask,
    FramePoseTask,
    FramePositionTask,
    ImpedanceTask,
    JointTrajectoryTask,
    OrientationTask,
    PostureTask,
    Task,
)
from .trajectories import Constant, FigureEight, MinimumJerk, Sinusoid, Trajectory, Waypoints, figure_eight

__version__ = "0.1.0"

__all__ = [
    "closed_form", "Solution", "TaskResidualWarning",
    "Controller", "Command",
    "TorqueBounds", "JointLimits", "LinearInequality", "LoopClosure", "SurfaceContact", "Surface", "Table", "Floor",
    "InfeasibleProblemError", "load_scenario",
    "GaussQPError", "DefinitionError", "SolverError", "InfeasibleTaskError", "MetricError", "ModelError",
    "PlantError", "NonFiniteError",
    "ScenarioError", "ShapeError",
    "UnknownFrameError", "UnknownRobotError",
    "JointLaw", "GravityCompensation", "RestPosture", "paper_joint_law",
    "Metric", "as_metric", "torque_limited",
    "Robot", "RobotState", "load_robot",
    "simulate", "SimulationResult",
    "Task", "JointTrajectoryTask", "FramePositionTask", "FramePoseTask", "ImpedanceTask", "ContactForceTask",
    "CoMTask", "PostureTask", "OrientationTask", "SoleContact", "PointContact",
    "Trajectory", "Constant", "Sinusoid", "MinimumJerk", "FigureEight", "Waypoints", "figure_eight",
]

"""The public names of :mod:`gaussqp`, loaded on first use (``lazy_loader.attach_stub`` reads this
stub at import; type checkers read it as the package's interface)."""

from .apps.scenario import load_scenario
from .closed_form import Solution, TaskResidualWarning, closed_form
from .constraints import DifferentialDrive, JointLimits, LinearInequality, LoopClosure, TorqueBounds
from .contacts import PointContact, SoleContact, SurfaceContact
from .controller import Command, Controller, SolverOptions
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
    StorageError,
    UnknownEntryError,
    UnknownFrameError,
    UnknownRobotError,
)
from .joint_laws import GravityCompensation, JointLaw, RestPosture, paper_joint_law
from .log import Log, load_log
from .metrics import Metric, as_metric, torque_limited
from .mujoco_plant import MujocoPlant
from .robot import Robot, RobotState, load_robot
from .sim import SimulationResult, simulate
from .tasks import (
    AngularMomentumTask,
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

__version__: str

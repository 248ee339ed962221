"""The visual examples: each simulates a scene and draws it in Meshcat (``gaussqp view NAME``;
the names and what each shows: :data:`gaussqp.apps.names.VIEWS`).

* ``figure_eight`` — the Panda's hand on the paper's figure-eight (``N = M⁻¹``), target path drawn;
* ``muscle_arm`` — four muscles that only pull move a two-joint arm; colour shows activation;
* ``five_bar`` — the closed chain tracing a circle (``tasks/five_bar_circle.toml``);
* ``acrobot`` — the double pendulum with an elbow motor only, swung up by energy pumping and
  balanced upright (``tasks/acrobot_swing_up.toml``), the tip's path drawn;
* ``diff_drive`` — the Panda on a differential-drive base (``tasks/diff_drive_reach.toml``)
  reaching out of its arm's reach: the wheels drive and turn, never sideways; the hand's path drawn;
* ``wall`` — hybrid control: the hand slides along a wall pressing 10 N, contact force as an arrow;
* ``talos_sway``, ``talos_step``, ``talos_reach``, ``talos_push`` — the humanoid scenarios;
* ``talos_walk`` — the walk (``tasks/talos_walk.toml``) with its plan on the floor: the footsteps,
  the planned ZMP and CoM paths, and the measured centre of pressure and CoM as they go;
* ``go2_trot`` — the quadruped's trot (``tasks/go2_trot.toml``) on four point feet: each foot's
  force as an arrow, the CoM's ground projection, the feet's support polygon at the start and the
  gait's planned footholds.

Each view runs on its own plant or, with ``plant="mujoco"`` (``gaussqp view NAME --plant mujoco``),
the same robot, floor and soles stepped by MuJoCo (:mod:`gaussqp.apps.plants`) and drawn from the
same log; a view MuJoCo cannot simulate (the five-bar's loop closure, the wall's Surface, the
diff-drive's rolling constraint) is refused before it runs, with the reason.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..constraints import TorqueBounds
from ..contacts import SurfaceContact
from ..controller import Controller
from ..environment import Surface, contacts_of
from ..joint_laws import GravityCompensation, paper_joint_law
from ..robot import Robot, load_robot
from ..sim import SimulationResult, simulate
from ..tasks import ContactForceTask, FramePositionTask
from ..trajectories import MinimumJerk, Sinusoid
from ..walking.gait import GaitWalk
from ..walking.walk import Walk
from .names import view_name
from .plants import robot_on, scenario_on
from .viz import MeshcatScene

#: The walk's drawings: planned footsteps by foot; planned ZMP and CoM paths (dark); the measured
#: CoP and CoM (bright, the same hues; the CoM's is the humanoid scenes' marker colour).
FOOTSTEP_COLOURS = {"left": 0x2060d0, "right": 0xd07010}
PLANNED_ZMP, PLANNED_COM, MEASURED_COP, MEASURED_COM = 0x801080, 0x0a5a0a, 0xff40ff, 0x10a010
FLOOR_LIFT = 0.002  # [m] the floor drawings sit this high (above meshcat's grid)
PLAN_SAMPLE = 0.02  # [s] the planned paths' sampling
COP_MIN_FORCE = 1.0  # [N] the least total normal force with a centre of pressure
#: A point-footed gait's planned footholds, one colour per foot (in the gait's foot order: go2's
#: front left, front right, rear left, rear right).
FOOTHOLD_COLOURS = [0x2060d0, 0xd07010, 0x40b0e0, 0xe0c020]


def figure_eight(scene_vis=None, duration: float = 4.0, plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
    """The Panda's hand on the paper's figure-eight (``N = M⁻¹``), with the path drawn; ``plant``:
    ``"scenario"`` (the own plant) or ``"mujoco"``."""
    from .evaluation import ARMATURE, run_figure_eight

    robot = load_robot("panda", armature=ARMATURE)
    res = run_figure_eight(robot_on(robot, plant, "view 'figure_eight'"), robot, "M^-1", 4.0, cycles=duration / 4.0)
    scene = MeshcatScene(robot, scene_vis)
    scene.path(res.task_target["hand"])
    scene.animate(res)
    scene.camera([1.6, -0.9, 0.9])
    return scene, res


def muscle_arm(scene_vis=None, duration: float = 4.0, plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
    """The planar muscle arm, its four muscles coloured by activation (``plant``: as :func:`figure_eight`)."""
    from .bench import MUSCLE_START, muscle_arm_circle

    arm = load_robot("muscle_arm")
    circle, v0 = muscle_arm_circle(arm)
    task = FramePositionTask("hand", circle, kp=100, axes="xz", name="hand")
    ctrl = Controller(arm, [task], metric="I", joint_law=GravityCompensation(), constraints=[TorqueBounds()])
    res = simulate(ctrl, duration, plant=robot_on(arm, plant, "view 'muscle_arm'"), q0=MUSCLE_START, v0=v0)
    scene = MeshcatScene(arm, scene_vis)
    scene.muscles(res.u, float(arm.u_max.max()) / 4.0)
    target = res.task_target["hand"]
    scene.path(np.column_stack([target[:, 0], np.zeros(len(target)), target[:, 1]]))
    scene.animate(res)
    scene.camera([0.25, -0.8, 0.05])
    return scene, res


def arm_scenario(scenario_name: str, path: Callable[[Robot, SimulationResult], np.ndarray], camera: list[float],
                 doc: str, name: str = "target") -> Callable:
    """A fixed-base scenario (``tasks/<scenario_name>.toml``) simulated and drawn with one static
    path (``path(plant, result)``: world points, n × 3; overlay ``name``), seen from ``camera``;
    ``doc`` is the view's docstring; the view's ``plant``: as :func:`figure_eight`."""

    def build(scene_vis=None, duration: float | None = 4.0, plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
        from .scenario import load_scenario

        scenario = scenario_on(load_scenario(scenario_name), plant)
        res = scenario.run(duration=duration)
        scene = MeshcatScene(scenario.plant, scene_vis)
        scene.path(path(scenario.plant, res), name=name)
        scene.animate(res)
        scene.camera(camera)
        return scene, res

    build.__doc__ = doc
    return build


def frame_track(robot: Robot, q: np.ndarray, frame: str) -> np.ndarray:
    """World positions (n × 3) of ``frame``'s origin at the configurations ``q`` (n × nq)."""
    data, fid = robot.model.createData(), robot.frame_id(frame)
    track = []
    for qk in q:
        pin.framesForwardKinematics(robot.model, data, qk)
        track.append(data.oMf[fid].translation.copy())
    return np.array(track)


five_bar = arm_scenario("five_bar_circle", lambda plant, res: np.column_stack(
    [res.task_target["tip"], np.zeros(len(res.t))]), [0.0, -0.25, 1.1],
    "The five-bar closed chain tracing a circle (its target drawn, in the plane z = 0).")
acrobot = arm_scenario("acrobot_swing_up", lambda plant, res: frame_track(plant, res.q, "tip"), [0.75, -0.25, 0.2],
                       "The acrobot swung up and balanced (the path its tip took drawn; it turns in the y–z plane).",
                       name="tip path")
diff_drive = arm_scenario("diff_drive_reach", lambda plant, res: frame_track(plant, res.q, "panda_hand"),
                          [1.8, -1.6, 1.6], "The Panda on a differential-drive base reaching 1.5 m to its left: "
                          "the wheels roll, turn and never slip sideways (the hand's path drawn).", name="hand path")


def wall(scene_vis=None, duration: float = 4.0, plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
    """The hand sliding along a wall while pressing on it (hybrid force/position control); on
    ``plant="mujoco"`` refused (the wall is a :class:`~gaussqp.environment.Surface`)."""
    import meshcat.geometry as g
    import meshcat.transformations as tf

    from .evaluation import ARMATURE

    robot = load_robot("panda", armature=ARMATURE)
    robot.update(robot.q_rest, np.zeros(robot.nv))
    hand = robot.frame_placement(robot.frame_id("panda_hand")).translation.copy()
    normal = np.array([-1.0, 0.0, 0.0])
    on_wall, q0 = Surface(hand, normal, "wall").attach(robot, "panda_hand", robot.q_rest)
    stepped = robot_on(on_wall, plant, "view 'wall'")  # (MuJoCo refuses the Surface)
    contact = SurfaceContact("panda_hand", normal)
    slide = FramePositionTask("panda_hand", Sinusoid(hand[1:], [0.08, 0.0], period=4.0), kp=100, axes="yz",
                              name="slide")
    press = ContactForceTask(contact, MinimumJerk([0.0], [10.0], 1.0), name="press")
    ctrl = Controller(robot, [slide, press], metric="M^-1", joint_law=paper_joint_law(), contacts=[contact],
                      constraints=[TorqueBounds()])
    res = simulate(ctrl, duration, plant=stepped, q0=q0)
    scene = MeshcatScene(robot, scene_vis)
    scene.vis["overlays/wall"].set_object(g.Box([0.004, 0.5, 0.4]), g.MeshLambertMaterial(color=0x909090, opacity=0.5))
    scene.vis["overlays/wall"].set_transform(tf.translation_matrix(hand + [0.004, 0.0, 0.0]))
    target = res.task_target["slide"]
    scene.path(np.column_stack([np.full(len(target), hand[0]), target]))
    assert res.constraint_forces is not None  # the wall is a closure of the plant
    scene.arrow("panda_hand", -res.constraint_forces[:, -3:], scale=0.01)  # 1 cm per newton, the hand's push
    scene.animate(res)
    scene.camera([1.2, -1.2, 0.8])
    return scene, res


def legged(scenario_name: str, camera: list[float] | None = None) -> Callable:
    """A floating-base scenario on a floor (``tasks/<scenario_name>.toml``) drawn with each foot's
    contact force (``force <frame>``: the sum over the foot's contact points — a sole's four
    corners, a point foot's one — 1 mm per newton, world axes), the CoM's ground projection
    (green) and the support polygon at the start: each sole's outline through its contact
    points, or, for point feet, the outline through the feet (``support``). A scenario with a
    ``[walk]`` adds its plan and tracks (:func:`walk_overlays`), one with a point-footed
    ``[gait]`` its planned footholds (:func:`foothold_overlays`). ``camera``: where the camera
    stands (default: one for a humanoid standing, or walking 2 m along +x). The view's ``plant``:
    as :func:`figure_eight` (on MuJoCo the forces are MuJoCo's, read back per contact point)."""

    def build(scene_vis=None, duration: float | None = None, plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
        from ..sim import contact_report
        from .scenario import load_scenario

        scenario = scenario_on(load_scenario(scenario_name), plant)
        res = scenario.run(duration=duration)
        stepped = scenario.plant  # the own floor or MuJoCo
        scene = MeshcatScene(stepped, scene_vis)
        contacts = contacts_of(stepped)
        assert res.constraint_forces is not None  # a floor plant reports its contact forces
        forces = res.constraint_forces.reshape(len(res.t), len(contacts), 3)
        data = stepped.model.createData()
        pin.framesForwardKinematics(stepped.model, data, res.q[0])
        start = [data.oMf[stepped.frame_id(c.frame)].act(c.offset) for c in contacts]  # world contact points
        feet = []  # the start points of the one-point feet: together, their support polygon
        for foot in dict.fromkeys(c.group or c.frame for c in contacts):
            idx = [i for i, c in enumerate(contacts) if (c.group or c.frame) == foot]
            scene.arrow(foot, forces[:, idx].sum(axis=1), scale=0.001, name=f"force {foot}")
            if len(idx) >= 3:
                scene.path(_outline([start[i] for i in idx]), name=f"sole {foot}")
            else:
                feet += [start[i] for i in idx]
        if len(feet) >= 3:
            scene.path(_outline(feet), name="support")
        com = res.task_position["com"] if "com" in res.task_position and res.task_position["com"].shape[1] == 3 \
            else _com_track(stepped, res)
        ground = np.column_stack([com[:, 0], com[:, 1], np.zeros(len(com))])
        scene.marker(ground, name="com on the ground", colour=MEASURED_COM)
        if isinstance(scenario.walk, Walk):  # a footstep plan to draw
            walk_overlays(scene, scenario.walk, res, contacts, forces, ground)
        elif isinstance(scenario.walk, GaitWalk):  # a point-footed gait: its touch-down points
            foothold_overlays(scene, scenario.walk)
        scene.animate(res)
        scene.camera(camera or ([2.2, -2.2, 1.4] if scenario.walk is None else [1.0, -2.6, 2.8]))
        contact_report(res, stepped)  # the page shows what the report says: a run that stood
        return scene, res

    return build


def _outline(points: list) -> np.ndarray:
    """The closed outline (n + 1 × 3) through world ``points`` (a convex set, e.g. a sole's
    corners or the feet on the floor) in turn around their centroid, seen from above."""
    pts = np.array(points, dtype=float)
    d = pts[:, :2] - pts[:, :2].mean(axis=0)
    order = np.argsort(np.arctan2(d[:, 1], d[:, 0]))
    return pts[[*order, order[0]]]


def foothold_overlays(scene: MeshcatScene, gait: GaitWalk) -> None:
    """A :class:`~gaussqp.walking.gait.GaitWalk`'s planned footholds, each foot's touch-down
    points in its colour of :data:`FOOTHOLD_COLOURS` (in the gait's foot order): a small sphere
    ``footholds/<foot> <k>`` at the ``k``-th (the whole plan, whatever the run's length)."""
    for n, (foot, landings) in enumerate(gait.footholds.items()):
        for k, point in enumerate(landings):
            scene.dot(point, name=f"footholds/{foot} {k}", colour=FOOTHOLD_COLOURS[n % len(FOOTHOLD_COLOURS)],
                      radius=0.008)


def walk_overlays(scene: MeshcatScene, walk: Walk, res: SimulationResult, contacts: list, forces: np.ndarray,
                  com_ground: np.ndarray) -> None:
    """A :class:`~gaussqp.walking.walk.Walk`'s plan on the floor of ``scene`` — each planned
    footstep's sole outline (``footsteps/<i> <foot>``, plan order, left and right in
    :data:`FOOTSTEP_COLOURS`), the planned ZMP and CoM paths over the whole plan (``planned zmp``,
    ``planned com``) — and what the run ``res`` did: the measured centre of pressure
    (:func:`centre_of_pressure` of the floor's corner ``forces``, ticks × corners × 3) as the
    marker ``cop``, and it and the CoM's ground projection ``com_ground`` (ticks × 3) as trails
    (``cop track``, ``com track``) that grow as the animation plays."""
    pattern = walk.pattern
    for i, step in enumerate(pattern.plan.steps):
        sole = walk.soles[step.foot]
        outline = step.corners(sole.length, sole.width)[[0, 1, 2, 3, 0]]
        scene.path(_on_floor(outline), name=f"footsteps/{i} {step.foot}", colour=FOOTSTEP_COLOURS[step.foot])
    times = np.linspace(0.0, pattern.duration, int(np.ceil(pattern.duration / PLAN_SAMPLE)) + 1)
    scene.path(_on_floor(np.array([pattern.zmp(t) for t in times])), name="planned zmp", colour=PLANNED_ZMP)
    scene.path(_on_floor(np.array([pattern.com(t).pos[:2] for t in times])), name="planned com", colour=PLANNED_COM)
    cop = centre_of_pressure(scene.robot, res.q, contacts, forces, com_ground)
    scene.marker(cop, name="cop", colour=MEASURED_COP, radius=0.015)
    scene.trail(_on_floor(cop), name="cop track", colour=MEASURED_COP)
    scene.trail(_on_floor(com_ground), name="com track", colour=MEASURED_COM)


def centre_of_pressure(plant, q: np.ndarray, contacts: list, forces: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """The floor's centre of pressure at each tick (ticks × 3, world): the mean of the contact
    points ``contacts`` (of :func:`~gaussqp.environment.contacts_of`, at configurations ``q``)
    weighted by their normal forces (``forces``: ticks × contacts × 3, world; the floor's normal
    is +z); ``fallback`` (ticks × 3) where they carry less than :data:`COP_MIN_FORCE` in all."""
    data = plant.model.createData()
    frames = [plant.frame_id(c.frame) for c in contacts]
    normal = np.clip(forces[:, :, 2], 0.0, None)
    total = normal.sum(axis=1)
    cop = np.array(fallback, dtype=float)
    for k in np.flatnonzero(total > COP_MIN_FORCE):
        pin.framesForwardKinematics(plant.model, data, q[k])
        points = np.array([data.oMf[f].act(c.offset) for f, c in zip(frames, contacts)])
        cop[k] = normal[k] @ points / total[k]
    return cop


def _on_floor(xy: np.ndarray) -> np.ndarray:
    """Ground points ``(x, y)`` (n × 2 or more columns) at :data:`FLOOR_LIFT`."""
    return np.column_stack([xy[:, 0], xy[:, 1], np.full(len(xy), FLOOR_LIFT)])


def _com_track(robot, res: SimulationResult) -> np.ndarray:
    data = robot.model.createData()
    return np.array([pin.centerOfMass(robot.model, data, q).copy() for q in res.q])


humanoid = legged  # (its name before the quadruped's view)
GO2_CAMERA = [0.9, -1.1, 0.65]  # [m] go2 is 0.3 m tall and trots 0.76 m along +x

#: Every view of :data:`gaussqp.apps.names.VIEWS`, by name, and the function that builds it.
DEMOS: dict[str, Callable] = {"figure_eight": figure_eight, "muscle_arm": muscle_arm, "five_bar": five_bar,
                              "acrobot": acrobot, "diff_drive": diff_drive,
                              "wall": wall, "talos_sway": legged("talos_com_sway"),
                              "talos_step": legged("talos_shift_and_step"),
                              "talos_reach": legged("talos_reach_priorities"), "talos_push": legged("talos_push"),
                              "talos_walk": legged("talos_walk"), "go2_trot": legged("go2_trot", GO2_CAMERA)}


def build(name: str, vis=None, duration: float | None = None,
          plant: str = "scenario") -> tuple[MeshcatScene, SimulationResult]:
    """Simulate and draw the view ``name`` (``figure_eight`` or ``figure-eight``; ``duration`` None:
    the scene's own, 4 s for the arms; the acrobot's scenario's own, 10 s: swing-up and hold; the
    legged robots' their scenario's own: go2_trot's gait, 4.55 s) on ``plant``: ``"scenario"`` (its
    own) or ``"mujoco"`` (:mod:`gaussqp.apps.plants`; the five-bar, the wall and the diff-drive
    refused with the reason, a :class:`~gaussqp.ScenarioError`)."""
    name = view_name(name)
    if duration is None and not name.startswith(("talos", "acrobot", "go2", "diff_drive")):
        duration = 4.0
    return DEMOS[name](vis, duration, plant=plant)

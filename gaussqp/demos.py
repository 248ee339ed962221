"""The visual examples: each simulates a scene and draws it in Meshcat (``gaussqp view NAME``).

* ``figure-eight`` — the Panda's hand on the paper's figure-eight (``N = M⁻¹``), target path drawn;
* ``muscle-arm`` — four muscles that only pull move a two-joint arm; colour shows activation;
* ``five-bar`` — the closed chain tracing a circle (``tasks/five_bar_circle.toml``);
* ``wall`` — hybrid control: the hand slides along a wall pressing 10 N, contact force as an arrow.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .constraints import SurfaceContact, TorqueBounds
from .controller import Controller
from .environment import Surface
from .errors import ScenarioError
from .joint_laws import GravityCompensation, paper_joint_law
from .robot import load_robot
from .sim import SimulationResult, simulate
from .tasks import ContactForceTask, FramePositionTask
from .trajectories import MinimumJerk, Sinusoid
from .viz import MeshcatScene


def figure_eight(scene_vis=None, duration: float = 4.0) -> tuple[MeshcatScene, SimulationResult]:
    from .evaluation import ARMATURE, run_figure_eight

    robot = load_robot("panda", armature=ARMATURE)
    res = run_figure_eight(robot, robot, "M^-1", 4.0, cycles=duration / 4.0)
    scene = MeshcatScene(robot, scene_vis)
    scene.path(res.task_target["hand"])
    scene.animate(res)
    scene.camera([1.6, -0.9, 0.9])
    return scene, res


def muscle_arm(scene_vis=None, duration: float = 4.0) -> tuple[MeshcatScene, SimulationResult]:
    from .bench import MUSCLE_START, muscle_arm_circle

    arm = load_robot("muscle_arm")
    circle, v0 = muscle_arm_circle(arm)
    task = FramePositionTask("hand", circle, kp=100, axes="xz", name="hand")
    ctrl = Controller(arm, [task], metric="I", joint_law=GravityCompensation(), constraints=[TorqueBounds()])
    res = simulate(ctrl, duration, q0=MUSCLE_START, v0=v0)
    scene = MeshcatScene(arm, scene_vis)
    scene.muscles(res.u, float(arm.u_max.max()) / 4.0)
    target = res.task_target["hand"]
    scene.path(np.column_stack([target[:, 0], np.zeros(len(target)), target[:, 1]]))
    scene.animate(res)
    scene.camera([0.25, -0.8, 0.05])
    return scene, res


def five_bar(scene_vis=None, duration: float = 4.0) -> tuple[MeshcatScene, SimulationResult]:
    from .scenario import load_scenario, scenario_files

    path = next(p for p in scenario_files() if p.stem == "five_bar_circle")
    scenario = load_scenario(path)
    res = scenario.run(duration=duration)
    scene = MeshcatScene(scenario.plant, scene_vis)
    target = res.task_target["tip"]
    scene.path(np.column_stack([target, np.zeros(len(target))]))
    scene.animate(res)
    scene.camera([0.0, -0.25, 1.1])
    return scene, res


def wall(scene_vis=None, duration: float = 4.0) -> tuple[MeshcatScene, SimulationResult]:
    import meshcat.geometry as g
    import meshcat.transformations as tf

    from .evaluation import ARMATURE

    robot = load_robot("panda", armature=ARMATURE)
    robot.update(robot.q_rest, np.zeros(robot.nv))
    hand = robot.frame_placement(robot.frame_id("panda_hand")).translation.copy()
    normal = np.array([-1.0, 0.0, 0.0])
    plant, q0 = Surface(hand, normal, "wall").attach(robot, "panda_hand", robot.q_rest)
    contact = SurfaceContact("panda_hand", normal)
    slide = FramePositionTask("panda_hand", Sinusoid(hand[1:], [0.08, 0.0], period=4.0), kp=100, axes="yz",
                              name="slide")
    press = ContactForceTask(contact, MinimumJerk([0.0], [10.0], 1.0), name="press")
    ctrl = Controller(robot, [slide, press], metric="M^-1", joint_law=paper_joint_law(), contacts=[contact],
                      constraints=[TorqueBounds()])
    res = simulate(ctrl, duration, plant=plant, q0=q0)
    scene = MeshcatScene(robot, scene_vis)
    scene.vis["overlays/wall"].set_object(g.Box([0.004, 0.5, 0.4]), g.MeshLambertMaterial(color=0x909090, opacity=0.5))
    scene.vis["overlays/wall"].set_transform(tf.translation_matrix(hand + [0.004, 0.0, 0.0]))
    target = res.task_target["slide"]
    scene.path(np.column_stack([np.full(len(target), hand[0]), target]))
    scene.arrow("panda_hand", -res.constraint_forces[:, -3:], scale=0.01)  # 1 cm per newton, the hand's push
    scene.animate(res)
    scene.camera([1.2, -1.2, 0.8])
    return scene, res


DEMOS: dict[str, Callable] = {"figure-eight": figure_eight, "muscle-arm": muscle_arm, "five-bar": five_bar,
                              "wall": wall}


def build(name: str, vis=None, duration: float = 4.0) -> tuple[MeshcatScene, SimulationResult]:
    """Simulate and draw the demo ``name``."""
    if name not in DEMOS:
        raise ScenarioError(f"unknown view {name!r}; choose one of {sorted(DEMOS)}")
    return DEMOS[name](vis, duration)

"""Which plant a scenario or a view runs on: its own (``"scenario"``) or MuJoCo (``"mujoco"``).

One place for ``gaussqp run NAME --plant``, ``gaussqp view NAME --plant`` and ``gaussqp bench
plants``: the same robot, floor, soles and tables handed to :class:`~gaussqp.mujoco_plant.MujocoPlant`,
or a :class:`~gaussqp.ScenarioError` before anything runs naming what MuJoCo cannot simulate (a
loop closure, a :class:`~gaussqp.environment.Surface`: :func:`gaussqp.mujoco_plant.unsupported`).
"""

from __future__ import annotations

import dataclasses

from ..errors import DefinitionError, ScenarioError
from ..robot import Robot

#: The plants a run can choose: the scenario's (or view's) own, or MuJoCo.
PLANTS = ("scenario", "mujoco")


def _check(plant: str) -> None:
    if plant not in PLANTS:
        raise ScenarioError(f"unknown plant {plant!r:.80}; choose one of {', '.join(PLANTS)}")


def robot_on(robot: Robot, plant: str, what: str) -> Robot:
    """The plant that simulates ``robot`` (a Robot, or a Floor / Table / Surface plant): itself for
    ``"scenario"``, its :class:`~gaussqp.mujoco_plant.MujocoPlant` for ``"mujoco"``; a
    :class:`~gaussqp.ScenarioError` naming ``what`` (the scenario or view) and the reason when
    MuJoCo cannot simulate it. MuJoCo missing: :class:`~gaussqp.mujoco_plant.MujocoMissingError`."""
    _check(plant)
    if plant == "scenario":
        return robot
    from ..mujoco_plant import MujocoPlant, import_mujoco, unsupported

    import_mujoco()
    if isinstance(robot, MujocoPlant):
        return robot
    refused = unsupported(robot)
    if refused:
        raise ScenarioError(f"{what} cannot run on MuJoCo (--plant mujoco): {refused}")
    try:
        return MujocoPlant(robot)
    except DefinitionError as exc:
        raise ScenarioError(f"{what} cannot run on MuJoCo (--plant mujoco): {exc}") from None


def scenario_on(scenario, plant: str):
    """``scenario`` (a :class:`~gaussqp.apps.scenario.Scenario`) on ``plant`` (:data:`PLANTS`): the
    same scenario for ``"scenario"``, a copy whose plant is MuJoCo for ``"mujoco"`` (one whose file
    says ``[environment] type = "mujoco"`` already is), refused as :func:`robot_on` says."""
    on = robot_on(scenario.plant, plant, f"scenario {scenario.name!r}")
    return scenario if on is scenario.plant else dataclasses.replace(scenario, plant=on)

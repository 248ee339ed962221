"""MuJoCo as a plant (gaussqp.mujoco_plant): the state mapping, the same controller on MuJoCo and on
gaussqp's own plants, the scenario and command-line hooks, and the error when MuJoCo is missing.

Measured (MuJoCo 4.1, 1 ms steps): M and h equal Pinocchio's to ~1e-15 relative on random states
(panda, Talos; either inertia source); the panda's figure eight on MuJoCo's RK4 equals the own RK4
plant to 4e-16 rad over 8 s, on MuJoCo's Euler the own Euler (hand RMS 0.0702 mm against 0.0147 mm
with RK4); Talos's CoM sway: CoM RMS 1.035 mm on both floors, slip 0.063 mm (own 0.067 mm), smallest
sole force 404 N (own 411 N), penetration 0.0065 mm, mean total normal force = m g.
"""

import dataclasses
import importlib.util
import json
import sys

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.apps.cli import main
from gaussqp.apps.scenario import load_scenario, read_scenario, scenario_from_data
from gaussqp.environment import Floor, Table
from gaussqp.sim import contact_report

needs_mujoco = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None,
                                  reason='MuJoCo is not installed (pip install "gaussqp[mujoco]")')
TALOS_SOLES = {"left_sole_link": (0.20, 0.13), "right_sole_link": (0.20, 0.13)}
#: Largest relative difference of M and h, MuJoCo against Pinocchio, on random states. Measured:
#: 2e-15 with MuJoCo 4.1; 3e-8 (panda), 2e-10 (Talos) with MuJoCo 3.3, whose compiler diagonalises
#: a body's inertia less precisely (4.6e-7 kg·m² on the panda's first link).
MH_TOL = 1e-7


@pytest.fixture(scope="module")
def talos_on_floor():
    return Floor(mu=0.3).attach(gaussqp.load_robot("talos"), TALOS_SOLES)


def _random_states(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield pin.integrate(robot.model, robot.q_rest, rng.uniform(-1.0, 1.0, robot.nv)), rng.uniform(-2.0, 2.0, robot.nv)


@needs_mujoco
@pytest.mark.parametrize("inertia", ["model", "urdf"])
@pytest.mark.parametrize("name", ["panda", "talos"])
def test_mass_matrix_and_bias_forces_equal_pinocchio(name, inertia, panda, talos_on_floor):
    """Joint order by name, the free-flyer's quaternion and velocity frames: M and h agree (measured 2e-15)."""
    from gaussqp.mujoco_plant import MujocoPlant

    robot = panda if name == "panda" else talos_on_floor
    plant = MujocoPlant(robot, inertia=inertia)
    worst_M = worst_h = 0.0
    for q, v in _random_states(robot, 10):
        M, h = plant.mass_matrix_and_bias(q, v)
        state = robot.update(q, v)
        worst_M = max(worst_M, np.abs(M - state.M).max() / np.abs(state.M).max())
        worst_h = max(worst_h, np.abs(h - state.h).max() / np.abs(state.h).max())
    assert worst_M < MH_TOL and worst_h < MH_TOL, (worst_M, worst_h)


@needs_mujoco
def test_state_and_force_mapping_round_trip(talos_on_floor):
    from gaussqp.mujoco_plant import MujocoPlant

    plant = MujocoPlant(talos_on_floor)
    smap = plant.state_map
    for q, v in _random_states(talos_on_floor, 3, seed=1):
        qpos, qvel = smap.to_mujoco(q, v)
        assert qpos[3:7] == pytest.approx([q[6], q[3], q[4], q[5]])  # w x y z against x y z w
        assert qvel[:3] == pytest.approx(pin.Quaternion(q[6], *q[3:6]).matrix() @ v[:3])  # world axes
        back_q, back_v = smap.from_mujoco(qpos, qvel)
        assert np.abs(back_q - q).max() < 1e-14 and np.abs(back_v - v).max() < 1e-14
        tau = np.random.default_rng(2).normal(size=plant.nv)  # the same power in both coordinates
        assert smap.force_to_mujoco(q, tau) @ qvel == pytest.approx(tau @ v, rel=1e-13)
    assert plant.mj_model.ngeom == 3  # the floor and two sole boxes, no meshes
    assert {plant.model.names[1], "leg_left_1_joint"} <= {plant.mj_model.joint(i).name for i in range(plant.mj_model.njnt)}


@needs_mujoco
def test_inertias_come_from_the_pinocchio_model(panda):
    """A payload is simulated (inertia="model") — MuJoCo's own reading of the URDF does not have it."""
    from gaussqp.mujoco_plant import MujocoPlant

    loaded = panda.with_payload(3.0)
    q, v = next(_random_states(loaded, 1, seed=3))
    M_model, _ = MujocoPlant(loaded).mass_matrix_and_bias(q, v)
    M_urdf, _ = MujocoPlant(loaded, inertia="urdf").mass_matrix_and_bias(q, v)
    M = loaded.update(q, v).M
    assert np.abs(M_model - M).max() < MH_TOL * np.abs(M).max() and np.abs(M_urdf - M).max() > 1e-2


@needs_mujoco
def test_misfit_robot_and_urdf_are_refused(panda):
    from gaussqp.mujoco_plant import MujocoPlant, urdf_path

    with pytest.raises(gaussqp.DefinitionError, match="'shoulder_pan_joint' of ur5_robot.urdf is not in the Pinocchio"):
        MujocoPlant(panda, urdf=urdf_path("ur5"))
    moved = panda.copy()  # the same joints, one placed 1 cm off: the kinematics check refuses it
    placement = moved.model.jointPlacements[4]
    placement.translation = placement.translation + np.array([0.01, 0.0, 0.0])
    moved.model.jointPlacements[4] = placement
    with pytest.raises(gaussqp.DefinitionError, match="differ at joint 'panda_joint4'"):
        MujocoPlant(moved)
    with pytest.raises(gaussqp.DefinitionError, match="inertia must be"):
        MujocoPlant(panda, inertia="cad")


@needs_mujoco
def test_figure_eight_on_mujoco_matches_the_rk4_plant():
    """The same controller: MuJoCo's RK4 follows the own RK4 plant to rounding (measured 4e-16 rad over
    8 s with MuJoCo 4.1), MuJoCo's semi-implicit Euler gives the hand's error of the own Euler plant (0.070 mm RMS
    against 0.0147 mm with RK4, over 8 s; here 2 s)."""
    from gaussqp.mujoco_plant import MujocoPlant

    runs = {}
    for plant, integrator in (("own", "rk4"), ("mujoco", "rk4"), ("mujoco", "euler")):
        scenario = load_scenario("figure_eight")
        if plant == "mujoco":
            scenario = dataclasses.replace(scenario, plant=MujocoPlant(scenario.plant))
        scenario.sim_options["integrator"] = integrator
        runs[plant, integrator] = scenario.run(duration=2.0)
    ref, mj, mj_euler = runs["own", "rk4"], runs["mujoco", "rk4"], runs["mujoco", "euler"]
    assert np.abs(mj.q - ref.q).max() < 1e-7  # [rad] (measured 4e-16 with MuJoCo 4.1, 4e-9 with 3.3)
    assert mj.rms_errors["hand"] == pytest.approx(ref.rms_errors["hand"], rel=1e-6)
    assert abs(mj_euler.rms_errors["hand"] - ref.rms_errors["hand"]) < 1e-4  # [m]: the integrators' difference
    assert mj.meta["mujoco"]["integrator"] == "rk4" and mj.constraint_forces is None


@needs_mujoco
def test_talos_sways_on_mujoco_as_on_the_own_floor():
    """talos_com_sway (2 s): stands, the soles carry the weight, slip below 0.5 mm (measured 0.063 mm;
    own floor 0.067 mm), CoM RMS as on the own floor (1.035 mm both)."""
    from gaussqp.mujoco_plant import MujocoPlant

    own_scenario = load_scenario("talos_com_sway")
    own = own_scenario.run()
    scenario = load_scenario("talos_com_sway")
    scenario = dataclasses.replace(scenario, plant=MujocoPlant(scenario.plant))
    result = scenario.run()
    report = contact_report(result, scenario.plant)
    assert not report["fell"] and report["min_base_height_m"] > 1.0
    weight = sum(inertia.mass for inertia in scenario.plant.model.inertias) * 9.81
    total = result.constraint_forces.reshape(len(result.t), -1, 3).sum(axis=1)
    assert total[:, 2].mean() == pytest.approx(weight, rel=0.01)
    for sole in report["soles"].values():
        assert sole["loaded_share"] == 1.0 and sole["min_normal_force_n"] > 300.0
        assert sole["max_slip_m"] < 5e-4 and sole["min_cop_margin_m"] > 0.0
    assert abs(result.rms_errors["com"] - own.rms_errors["com"]) < 5e-5
    assert result.closure_gap.min() > -2e-4  # [m] the soft contacts' penetration (measured 0.0065 mm)


@needs_mujoco
def test_contact_forces_read_at_once_are_mujocos(talos_on_floor):
    """The elliptic cone's contact forces read from the constraint rows at once equal
    ``mj_contactForce``'s, contact by contact, on Talos standing (and a contact outside the
    constraint exerts none)."""
    import mujoco

    from gaussqp.mujoco_plant import MujocoPlant

    dynamics = MujocoPlant(talos_on_floor).dynamics(1e-3, "euler")
    q, v = talos_on_floor.q_rest.copy(), np.zeros(talos_on_floor.nv)
    state = talos_on_floor.update(q, v)
    tau = np.concatenate([np.zeros(6), state.h[6:]])  # the joints hold the posture; the floor the weight
    for _ in range(50):
        q, v = dynamics.step(q, v, tau, 1e-3)
    n = dynamics.d.ncon
    assert n >= 4  # (box–plane: the soles touch at their corners)
    f6 = np.zeros(6)
    expected = []
    for k in range(n):
        mujoco.mj_contactForce(dynamics.m, dynamics.d, k, f6)
        expected.append(f6[:3].copy())
    np.testing.assert_array_equal(dynamics._local_forces(n), np.array(expected))
    assert np.all(np.array(expected)[:, 0] > 1.0)  # loaded contacts (85 N in all, 50 ms after the drop)


@needs_mujoco
def test_scenario_environment_mujoco(tmp_path):
    """``[environment] type = "mujoco"``: on a floor with the soles for Talos, without one for an arm."""
    from gaussqp.mujoco_plant import MujocoPlant

    path, data = read_scenario("talos_com_sway")
    data["environment"]["type"] = "mujoco"
    data["simulation"]["duration"] = 0.05
    talos = scenario_from_data(path, data)
    assert isinstance(talos.plant, MujocoPlant) and len(talos.plant.frictional_contacts) == 8 and talos.legged
    assert talos.run().constraint_forces.shape == (50, 24)
    path, data = read_scenario("figure_eight")
    data["environment"] = {"type": "mujoco"}
    arm = scenario_from_data(path, data)
    assert isinstance(arm.plant, MujocoPlant) and not arm.legged and arm.plant.mj_model.ngeom == 0


@needs_mujoco
def test_cli_run_with_the_mujoco_plant(tmp_path, capsys):
    out = tmp_path / "sway.json"
    assert main(["run", "talos_com_sway", "--plant", "mujoco", "--duration", "0.2", "--no-progress",
                 "--json", str(out)]) == 0
    assert "in MuJoCo" in capsys.readouterr().out
    report = json.loads(out.read_text())
    assert report["contacts"]["fell"] is False and report["realtime_factor"] > 0
    assert set(report["rms_errors"]) == {"com", "posture"} and report["mujoco"]["cone"] == "elliptic"
    assert main(["run", "figure_eight", "--plant", "mujoco", "--duration", "0.1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["mujoco"]["solref"] == [0.002, 1.0]


@needs_mujoco
@pytest.mark.parametrize("push,expect", [([2.0, 0.0, -10.0], "stick"), ([8.0, 0.0, -10.0], "slide")])
def test_hand_on_a_table(panda, push, expect):
    """A Table's contact in MuJoCo (a sphere on the hand) against the own Table plant (ADMM):
    sticks below μ f_n (the table's force balances the push; measured creep 1.8 µm in 0.3 s, own
    1.4 nm), slides above it the same distance (measured 17.44 mm in 0.3 s, own 17.57 mm). Not
    the same: on MuJoCo the sliding hand hops (touching on 7 % of the ticks, up to 0.67 mm above
    the table; mean normal force 9.05 N, own 9.50 N, in contact throughout)."""
    from gaussqp.mujoco_plant import MujocoPlant

    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    own = Table(hand, (0.0, 0.0, 1.0), mu=0.5).attach(panda, "panda_hand")
    fid = panda.frame_id("panda_hand")

    class Push(gaussqp.JointLaw):
        def torque(self, state):
            return state.h + state.robot.frame_jacobian(fid)[:3].T @ np.asarray(push)

    moved = {}
    for name, plant in (("own", own), ("mujoco", MujocoPlant(own))):
        hold = gaussqp.FramePositionTask("panda_hand", [0.0, 0.0, 0.0], kp=0.0, kd=0.0, name="hand", weight=1e-12)
        result = gaussqp.simulate(gaussqp.Controller(panda, [hold], metric="I", joint_law=Push(),
                                                     solver="closed-form"), 0.3, plant=plant)
        moved[name] = np.linalg.norm(result.task_position["hand"][-1] - result.task_position["hand"][0])
    f = result.constraint_forces  # MuJoCo's
    touching = f[:, 2] > 1.0
    assert np.all(np.linalg.norm(f[touching, :2], axis=1) <= 0.5 * f[touching, 2] * (1 + 1e-6))  # in the cone
    if expect == "stick":
        assert f[-1] == pytest.approx([-2.0, 0.0, 10.0], abs=1e-3) and moved["mujoco"] < 1e-5
    else:
        assert moved["mujoco"] > 5e-3
        assert abs(moved["mujoco"] - moved["own"]) < 5e-4  # [m] (measured 0.13 mm)


@needs_mujoco
def test_what_mujoco_cannot_simulate_is_refused_up_front_with_the_reason(panda):
    """A closed chain, a Surface (its carriage) and a nonholonomic base: a DefinitionError from
    MujocoPlant, a ScenarioError naming the scenario from apps.plants — before anything runs."""
    from gaussqp.apps.plants import scenario_on
    from gaussqp.environment import Surface
    from gaussqp.mujoco_plant import MujocoPlant, unsupported

    with pytest.raises(gaussqp.ScenarioError, match=r"^scenario 'five_bar_circle' cannot run on MuJoCo \(--plant "
                       r"mujoco\): robot 'five_bar' is a closed chain \(loop closure 'left_tip' = 'right_tip'"):
        scenario_on(load_scenario("five_bar_circle"), "mujoco")
    with pytest.raises(gaussqp.DefinitionError, match="closed chain"):
        MujocoPlant(gaussqp.load_robot("five_bar"))
    panda.update(panda.q_rest, np.zeros(7))
    hand = panda.frame_placement(panda.frame_id("panda_hand")).translation.copy()
    on_wall, _ = Surface(hand, (-1.0, 0.0, 0.0), "wall").attach(panda, "panda_hand", panda.q_rest)
    with pytest.raises(gaussqp.DefinitionError, match="touches the Surface 'wall' at 'panda_hand' through a carriage"):
        MujocoPlant(on_wall)
    with pytest.raises(gaussqp.ScenarioError, match=r"nonholonomic constraints \(DifferentialDrive"):
        scenario_on(load_scenario("diff_drive_reach"), "mujoco")
    assert unsupported(panda) is None
    with pytest.raises(gaussqp.ScenarioError, match="unknown plant 'bullet'"):
        scenario_on(load_scenario("figure_eight"), "bullet")


@needs_mujoco
def test_cli_refuses_a_closed_chain_on_mujoco_in_one_line():
    """`gaussqp run five_bar_circle --plant mujoco`: exit 2, the reason on one line, no traceback, nothing run."""
    import subprocess
    from pathlib import Path

    script = Path(sys.executable).with_name("gaussqp")
    argv = [str(script)] if script.exists() else [sys.executable, "-m", "gaussqp.apps.cli"]
    out = subprocess.run(argv + ["run", "five_bar_circle", "--plant", "mujoco", "--no-progress"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stdout == "" and "Traceback" not in out.stderr, out.stderr
    # (on a fresh install the kernels' first compile announces itself on the line before)
    lines = [line for line in out.stderr.splitlines() if not line.startswith("gaussqp: compiling the control kernels")]
    assert len(lines) == 1 and lines[0].startswith("gaussqp: error: scenario 'five_bar_circle' cannot run on MuJoCo")
    assert "closed chain" in lines[0]


@needs_mujoco
def test_a_start_a_fraction_of_a_micrometre_up_stands_on_mujoco():
    """g1_walk's q0 (6 decimals) puts the soles 0.23 µm above the floor. With MuJoCo's contacts acting
    from MARGIN (1 µm) the first tick carries the weight and the start is the own floor's: measured
    (0.3 s) first-tick normal force 312.5 N (own 324.1 N), smallest sole forces 146.8 and 156.3 N
    (own 146.8 and 162.1 N), CoP margins 22.05 and 23.66 mm (own 22.0 and 23.7 mm); with margin 0
    the robot dropped for one step (no force: "fell"), and the landing put the CoP on a sole's edge."""
    from gaussqp.apps.plants import scenario_on

    runs = {}
    for plant in ("scenario", "mujoco"):
        scenario = scenario_on(load_scenario("g1_walk"), plant)
        result = scenario.run(duration=0.3)
        runs[plant] = result, contact_report(result, scenario.plant)
    (own, own_report), (mj, mj_report) = runs["scenario"], runs["mujoco"]
    assert not own_report["fell"] and not mj_report["fell"]
    first = [r.constraint_forces[0].reshape(-1, 3)[:, 2].sum() for r in (own, mj)]
    assert first[1] == pytest.approx(first[0], rel=0.05)
    for sole, r in mj_report["soles"].items():
        assert r["min_cop_margin_m"] > 0.015 and r["loaded_share"] == 1.0
        assert r["min_normal_force_n"] == pytest.approx(own_report["soles"][sole]["min_normal_force_n"], rel=0.05)


def test_missing_mujoco_is_one_clear_error(monkeypatch, panda, capsys):
    import types

    from gaussqp.mujoco_plant import MujocoMissingError, MujocoPlant

    monkeypatch.setitem(sys.modules, "mujoco", types.SimpleNamespace(__version__="3.1.0"))
    with pytest.raises(MujocoMissingError, match=r"needs MuJoCo >= 3.3 .*found 3.1.0"):
        MujocoPlant(panda)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(MujocoMissingError, match=r'pip install "gaussqp\[mujoco\]"'):
        MujocoPlant(panda)
    assert main(["run", "figure_eight", "--plant", "mujoco", "--duration", "0.01"]) == 2
    assert 'gaussqp: error: the MuJoCo plant needs MuJoCo' in capsys.readouterr().err

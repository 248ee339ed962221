"""A quadruped from the same controller (issue 19 §3): Unitree go2 on four point feet — standing
(the forces carry the weight inside their pyramids), its base swept in roll, pitch and yaw, a
short trot (gaussqp.walking.GaitWalk) that moves forward without falling, and gaits refused
with the name of what is wrong."""

import json

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.apps.scenario import read_scenario, scenario_from_data
from gaussqp.environment import contacts_of
from gaussqp.robot import POINT_FEET
from gaussqp.sim import contact_report
from gaussqp.trajectories import Sinusoid
from gaussqp.walking import Gait, GaitWalk, RollPitchYaw

LEGS = ("FL", "FR", "RL", "RR")
MU = 0.4  # the controller's pyramid; the floor's cone is 0.6


@pytest.fixture(scope="module")
def go2():
    return gaussqp.load_robot("go2")


def point_feet(mu=MU):
    return {leg: gaussqp.PointContact(f"{leg}_contact", mu=mu, f_min=2.0, f_max=300.0, name=leg) for leg in LEGS}


def test_contact_frames_sit_at_the_bottom_of_the_foot_spheres(go2):
    """``FL_contact`` … (added at load time, robot.POINT_FEET): the lowest point of each foot's
    collision sphere in the standing posture, on z = 0, world-aligned there."""
    feet, centre, radius = POINT_FEET["go2"]
    go2.update(go2.q_rest)
    for foot in feet:
        sphere = go2.frame_placement(go2.frame_id(foot)).act(np.array(centre))
        contact = go2.frame_placement(go2.frame_id(foot.replace("_foot", "_contact")))
        np.testing.assert_allclose(contact.translation, sphere - [0.0, 0.0, radius], atol=1e-12)
        assert abs(contact.translation[2]) < 1e-12
        np.testing.assert_allclose(contact.rotation, np.eye(3), atol=1e-12)


def test_go2_stands_on_four_point_feet(go2):
    """Four PointContacts on the floor plant's point feet, 0.5 s: the plant's normal forces sum to
    the weight (measured: to 1e-9 of m g = 157.8 N), each force in the controller's pyramid
    (|f_x|, |f_y| ≤ 0.4 f_z), the feet do not slip and the base holds its pose."""
    contacts = point_feet()
    go2.update(go2.q_rest)
    tasks = [gaussqp.CoMTask(go2.com(), kp=100, kd=20, priority=0),
             gaussqp.OrientationTask("base", np.eye(3), kp=100, kd=20, priority=1),
             gaussqp.PostureTask(kp=10, priority=2)]
    ctrl = gaussqp.Controller(go2, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=list(contacts.values()), constraints=[gaussqp.TorqueBounds()])
    plant = gaussqp.Floor(mu=0.6).attach(go2, points=[c.frame for c in contacts.values()])
    assert len(contacts_of(plant)) == 4
    result = gaussqp.simulate(ctrl, 0.5, plant=plant)
    forces = result.constraint_forces.reshape(len(result.t), 4, 3)
    weight = pin.computeTotalMass(go2.model) * 9.81
    np.testing.assert_allclose(forces[-100:, :, 2].sum(axis=1), weight, rtol=1e-6)
    assert np.all(forces[:, :, 2] > 20.0)  # every foot carries its share (measured ≥ 35 N)
    assert np.all(np.abs(forces[:, :, :2]) <= MU * forces[:, :, 2:] + 1e-6)
    report = contact_report(result, plant)
    assert not report["fell"]
    assert max(r["max_slip_m"] for r in report["soles"].values()) < 1e-5
    np.testing.assert_allclose(result.q[-1, :7], go2.q_rest[:7], atol=1e-4)


def test_the_base_sweeps_in_roll_on_its_feet():
    """``go2_stand``'s first 1.6 s: the base rolls to +0.2 rad and to −0.2 rad (a roll-pitch-yaw
    waypoint trajectory) over a CoM held still, nothing slipping. Measured: roll within 0.2 mrad,
    CoM 2e-5 m RMS, slip 0.1 mm."""
    path, data = read_scenario("go2_stand")
    scenario = scenario_from_data(path, data)
    result = scenario.run(duration=1.6)
    roll = np.array([pin.rpy.matrixToRpy(pin.Quaternion(q[3:7]).matrix())[0] for q in result.q])
    assert roll.max() == pytest.approx(0.2, abs=2e-3) and roll.min() == pytest.approx(-0.2, abs=2e-3)
    assert result.rms_errors["com"] < 1e-3 and result.rms_errors["base"] < 5e-3
    report = contact_report(result, scenario.plant)
    assert not report["fell"] and max(r["max_slip_m"] for r in report["soles"].values()) < 1e-3


@pytest.fixture(scope="module")
def trot():
    path, data = read_scenario("go2_trot")
    data["gait"]["cycles"] = 3
    scenario = scenario_from_data(path, data)
    return scenario, scenario.run()


def test_go2_trots_forward_without_falling(trot):
    """``go2_trot`` cut to 3 cycles (12 touch-downs, 0.2 m/s): every foot lands where planned, the
    feet travel the reference's distance, the CoM holds the speed while it is not ramped, nothing
    slips or falls. Measured: 12 of 12 touch-downs, the feet's centroid 0.231 m (planned 0.23 m),
    cruise 0.212 m/s, slip ≤ 0.32 mm per stance, ≥ 10 N in full stance, CoM 4.5 mm RMS, base
    0.2 mrad RMS, torque steps ≤ 0.035 N·m away from contact changes."""
    scenario, result = trot
    walk = scenario.walk.report(result, scenario.plant)
    assert walk["steps_planned"] == walk["steps_completed"] == 12
    assert walk["distance_m"] == pytest.approx(scenario.walk.travel.distance, abs=0.02)
    assert walk["cruise_speed_mps"] == pytest.approx(0.2, rel=0.15)
    assert not walk["fell"]
    assert max(walk["max_slip_m"].values()) < 1.5e-3
    assert min(walk["min_normal_force_n"].values()) > 3.0
    assert walk["com_rms_m"] < 0.012 and walk["max_torque_jump"] < 0.5
    assert result.rms_errors["base"] < 0.01  # the base stays level
    reference = scenario.walk.com_trajectory  # (it first moves the CoM 21 mm back, over the feet's centroid)
    moved = reference(result.t[-1]).pos - reference(0.0).pos
    np.testing.assert_allclose(result.q[-1, :3] - result.q[0, :3], moved, atol=0.01)
    np.testing.assert_allclose(result.q[-1, 3:6], 0.0, atol=0.01)


def test_the_gait_report_in_the_cli_json(tmp_path):
    """``gaussqp run go2_trot --json`` carries ``walk`` (with ``distance_m``) and ``contacts.fell``."""
    from gaussqp.apps.cli import main

    out = tmp_path / "trot.json"
    assert main(["run", "go2_trot", "--duration", "0.6", "--no-progress", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    assert {"steps_planned", "steps_completed", "distance_m", "max_slip_m", "min_normal_force_n"} <= set(payload["walk"])
    assert payload["walk"]["steps_planned"] == 24 and payload["contacts"]["fell"] is False


def test_the_trot_schedule():
    """Diagonal pairs in turn, each swing followed by a four-foot support; lift-offs and
    touch-downs in time order."""
    gait = Gait.trot(swing=0.25, support=0.05, cycles=2, initial=0.5, final=0.5)
    assert gait.phases == [("FL", "RR"), ("FR", "RL")] and gait.period == pytest.approx(0.6)
    assert gait.duration == pytest.approx(0.5 + 2 * 0.6 - 0.05 + 0.5)
    assert gait.support_at(0.6) == ("FR", "RL") and set(gait.support_at(0.77)) == set(LEGS)
    assert gait.support_at(0.9) == ("FL", "RR")
    assert gait.swings("FR") == [(pytest.approx(0.8), pytest.approx(1.05)), (pytest.approx(1.4), pytest.approx(1.65))]
    times = [t for t, _, _ in gait.events]
    assert times == sorted(times) and len(gait.events) == 16


def test_roll_pitch_yaw_rates_are_the_derivatives_of_the_rotation():
    """:class:`RollPitchYaw`'s ω and ω̇ (world axes) against finite differences of its R."""
    orientation = RollPitchYaw(Sinusoid([0.1, -0.2, 0.3], [0.3, 0.2, 0.5], 1.3, [0.0, 1.0, 2.0]))
    h = 1e-5
    for t in (0.0, 0.37, 0.9):
        R, w, dw = orientation.rotation(t)
        Rp, wp, _ = orientation.rotation(t + h)
        Rm, wm, _ = orientation.rotation(t - h)
        np.testing.assert_allclose(pin.log3(Rp @ Rm.T) / (2 * h), w, atol=1e-7)
        np.testing.assert_allclose((wp - wm) / (2 * h), dw, atol=1e-5)


def test_bad_gaits_are_refused(go2):
    """A foot in two phases at once, zero durations, unknown or idle feet, a ramp longer than the
    support: :class:`gaussqp.DefinitionError` naming them."""
    with pytest.raises(gaussqp.DefinitionError, match="'FL' is in phases 0 and 1 at once"):
        Gait([("FL", "RR"), ("FR", "FL")], 0.25, 0.05)
    with pytest.raises(gaussqp.DefinitionError, match="'RR' is twice in that phase"):
        Gait([("RR", "RR")], 0.25, 0.05)
    for kwargs, what in ((dict(swing=0.0), "swing"), (dict(support=0.0), "support"), (dict(initial=0.0), "initial")):
        with pytest.raises(gaussqp.DefinitionError, match=f"gait {what}"):
            Gait.trot(**kwargs)
    with pytest.raises(gaussqp.DefinitionError, match="cycles"):
        Gait.trot(cycles=0)
    with pytest.raises(gaussqp.DefinitionError, match="phase 1 must be a non-empty list"):
        Gait([("FL",), ()], 0.25, 0.05)
    contacts = point_feet()
    with pytest.raises(gaussqp.DefinitionError, match=r"unknown foot name\(s\) \['LF', 'BR'\].*'FL', 'FR', 'RL', 'RR'"):
        GaitWalk(Gait([("LF", "BR"), ("FR", "RL")], 0.25, 0.05), contacts, go2, go2.q_rest, 0.2)
    with pytest.raises(gaussqp.DefinitionError, match=r"\['FR'\] never swing"):
        GaitWalk(Gait([("FL", "RR"), ("RL",)], 0.25, 0.05), contacts, go2, go2.q_rest, 0.2)
    with pytest.raises(gaussqp.DefinitionError, match="ramp 0.1 s must fit in the support phase"):
        GaitWalk(Gait.trot(), contacts, go2, go2.q_rest, 0.2, ramp=0.1)
    with pytest.raises(gaussqp.DefinitionError, match="a foot is a PointContact"):
        GaitWalk(Gait.trot(), {**contacts, "FL": gaussqp.SoleContact("FL_contact")}, go2, go2.q_rest, 0.2)


def test_bad_gait_sections_and_point_feet_are_refused(go2):
    """A scenario's ``[gait]`` naming a foot no point contact has, and point feet the floor cannot
    take, are refused naming them."""
    path, data = read_scenario("go2_trot")
    data["gait"]["phases"] = [["FL", "RR"], ["FR", "LR"]]
    with pytest.raises(gaussqp.ScenarioError, match=r"\[gait\]: gait: unknown foot name\(s\) \['LR'\]: the point "
                       r"contacts in \[\[contacts\]\] are \['FL', 'FR', 'RL', 'RR'\]"):
        scenario_from_data(path, data)
    path, data = read_scenario("go2_trot")
    data["gait"]["swing"] = 0
    with pytest.raises(gaussqp.ScenarioError, match=r"\[gait\].*swing"):
        scenario_from_data(path, data)
    floor = gaussqp.Floor()
    with pytest.raises(gaussqp.UnknownFrameError, match="FL_contct"):
        floor.attach(go2, points=["FL_contct"])
    with pytest.raises(gaussqp.DefinitionError, match="point foot 'FL_contact' offset"):
        floor.attach(go2, points={"FL_contact": (0.0, 0.0)})
    with pytest.raises(gaussqp.DefinitionError, match="given twice"):
        floor.attach(go2, points=["FL_contact", "FL_contact"])
    with pytest.raises(gaussqp.DefinitionError, match="soles must be a non-empty mapping"):
        floor.attach(go2)
    # a foot frame with the offset to its contact point gives the same plant point as the added frame
    go2.update(go2.q_rest)
    offset = go2.frame_placement(go2.frame_id("FL_foot")).actInv(
        go2.frame_placement(go2.frame_id("FL_contact")).translation)
    by_offset = floor.attach(go2, points={"FL_foot": offset})
    assert contacts_of(by_offset)[0].offset == pytest.approx(offset)

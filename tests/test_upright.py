"""The push and reach scenarios keep Talos upright (issue 18 §3): the torso and the pelvis near
upright, the posture near half_sitting, the angular momentum damped, the feet loaded.

Before the torso, momentum and posture tasks the 150 N push folded the body (torso 109° from
upright, posture RMS 2.28 rad, joints up to 1.4 rad past their limits) and the reaches bent the
torso 28–44° (the prioritised ones unloading a sole to 1.5 N and slipping it 32–83 mm). The
bounds here are the measured values × 1.5 (with a floor where the measurement is a start offset)."""

import numpy as np
import pinocchio as pin
import pytest

from gaussqp.apps.scenario import load_scenario, read_scenario
from gaussqp.sim import contact_report


def tilt_deg(R: np.ndarray) -> float:
    """The angle between a frame's z axis and the vertical [deg]."""
    return float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))


def body(scenario, result) -> dict:
    """What the run did to the body: the torso's and the pelvis's tilts [deg] per tick, the largest
    excess over a joint limit [rad], the angular momentum's norm per tick [kg·m²/s], the posture
    RMS of every joint but the reaching right arm's [rad]."""
    model = scenario.plant.model
    data = model.createData()
    torso, pelvis = model.getFrameId("torso_2_link"), model.getFrameId("base_link")
    tilts, momentum = [], []
    for q, v in zip(result.q, result.v):
        pin.framesForwardKinematics(model, data, q)
        tilts.append((tilt_deg(data.oMf[torso].rotation), tilt_deg(data.oMf[pelvis].rotation)))
        momentum.append(np.linalg.norm(pin.computeCentroidalMomentum(model, data, q, v).angular))
    q = result.q[:, 7:]
    past = np.maximum(model.lowerPositionLimit[7:] - q, q - model.upperPositionLimit[7:]).max()
    names = list(model.names)[2:]
    rest = [i for i, n in enumerate(names) if not n.startswith(("arm_right", "gripper_right"))]
    dq = q - scenario.plant.q_rest[7:]
    tilts = np.array(tilts)
    return {"torso": tilts[:, 0], "pelvis": tilts[:, 1], "past_limits": float(past), "momentum": np.array(momentum),
            "body_rms": float(np.sqrt(np.mean(np.sum(dq[:, rest] ** 2, axis=1))))}


def test_push_keeps_the_torso_upright_and_comes_back():
    path, data = read_scenario("talos_push")
    scenario = load_scenario(path)
    (push,) = scenario.sim_options["pushes"]
    # the file's push, unchanged by the stack's retuning: 150 N forwards on the torso for 0.1 s at 0.5 s
    assert push.frame == data["pushes"][0]["frame"] == "torso_2_link"
    np.testing.assert_array_equal(push.force, data["pushes"][0]["force"])
    np.testing.assert_array_equal(push.force, [150.0, 0.0, 0.0])
    assert (push.start, push.duration) == (0.5, 0.1)
    result = scenario.run(duration=1.5)
    report = contact_report(result, scenario.plant)
    b = body(scenario, result)
    assert not report["fell"]
    # the push did push: the pelvis pitched (measured 14.3°), the body spun (5.6 kg·m²/s at most)
    assert b["pelvis"].max() > 5.0 and b["momentum"].max() > 2.0
    # measured: torso 2.02° at most (it starts 0.39° off the vertical), posture RMS 0.280 rad over
    # 1.5 s, no joint past its limit; at 1.5 s the torso 0.01°, the pelvis 1.4°, |L| 0.32 kg·m²/s
    assert b["torso"].max() < 3.0
    assert b["pelvis"].max() < 21.0
    assert result.rms_errors["posture"] < 0.42
    assert b["past_limits"] < 0.01
    assert b["torso"][-1] < 0.5 and b["pelvis"][-1] < 3.0 and b["momentum"][-1] < 1.0
    soles = report["soles"].values()
    assert min(s["min_normal_force_n"] for s in soles) > 300.0  # measured 434.9 N
    assert max(s["max_slip_m"] for s in soles) < 1e-4  # measured 1e-5 m


@pytest.mark.parametrize("name, measured", [
    # torso max [deg] (its start offset: 0.39°), pelvis max [deg], posture RMS [rad], posture RMS
    # without the reaching arm [rad], least normal force [N], largest slip [m] — over the whole 3 s
    ("talos_reach_weighted", (0.39, 10.26, 2.025, 0.533, 329.8, 6e-5)),
    ("talos_reach_priorities", (0.39, 0.03, 2.821, 1.662, 267.4, 1.03e-3)),
])
def test_reach_keeps_the_torso_upright_and_the_feet_loaded(name, measured):
    torso, pelvis, posture, rest, force, slip = measured
    scenario = load_scenario(name)
    result = scenario.run()
    report = contact_report(result, scenario.plant)
    b = body(scenario, result)
    assert not report["fell"]
    assert b["torso"].max() < max(1.5 * torso, 1.0)  # before: 35° (weighted), 28° (priorities)
    assert b["pelvis"].max() < max(1.5 * pelvis, 1.0)  # before: 29°, 22°
    # the reaching arm is far from half_sitting by design (the target is out of reach); the rest of
    # the body: before, 1.25 rad (weighted) and 1.20 rad (priorities, with the torso bent 28°)
    assert result.rms_errors["posture"] < 1.5 * posture
    assert b["body_rms"] < 1.5 * rest
    soles = report["soles"].values()
    assert min(s["min_normal_force_n"] for s in soles) > force / 1.5  # before: 220 N, 1.5 N
    assert max(s["max_slip_m"] for s in soles) < max(1.5 * slip, 1e-4)  # before: 0.15 mm, 32 mm
    assert result.rms_errors["hand"] < 0.05  # it still reaches: measured 28 mm, 32 mm RMS to its moving target

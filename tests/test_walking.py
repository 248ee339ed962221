"""Walking on the floor plant (issue 18): a short walk of the shipped stack, what it reports,
and sole contacts made where the foot lands — their wrench cone checked against an independent
construction (a wrench is in a sole's cone iff it is the sum of corner forces in their friction
pyramids, Caron, Pham & Nakamura 2015), solved here as a linear program."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import gaussqp
from gaussqp.apps.scenario import read_scenario, scenario_from_data


def short_walk(name: str, steps: int, length: float):
    """The shipped walking scenario ``name`` with its plan cut to ``steps`` straight steps."""
    path, data = read_scenario(name)
    data["walk"]["plan"] = [{"type": "straight", "steps": steps, "length": length}]
    return scenario_from_data(path, data)


@pytest.fixture(scope="module")
def talos_walk():
    scenario = short_walk("talos_walk", 4, 0.15)
    result = scenario.run()
    return scenario, result


def test_talos_walks_four_steps_on_the_floor(talos_walk):
    """Four steps of 0.15 m and the closing one: each lands where planned, nothing slips or tips.
    Measured on this stack: 5 of 5 steps, 0.6 m, slip ≤ 0.25 mm per stance, CoM 0.03 mm and ZMP
    10 mm RMS from the pattern, torque steps ≤ 0.25 N·m away from contact changes, the CoP ≥ 9.98 mm
    inside a supporting sole."""
    from gaussqp.sim import contact_report

    scenario, result = talos_walk
    walk = scenario.walk.report(result, scenario.plant)
    assert walk["steps_planned"] == walk["steps_completed"] == 5
    assert walk["distance_m"] == pytest.approx(0.6, abs=0.02)  # the feet's midpoint: 4 × 0.15 m
    assert walk["com_rms_m"] < 2e-3 and walk["zmp_rms_m"] < 0.03
    assert walk["max_torque_jump"] < 2.0
    report = contact_report(result, scenario.plant)
    assert not report["fell"]
    for sole in report["soles"].values():
        assert sole["max_slip_m"] < 2e-3 and sole["stances"] >= 3
        assert sole["min_cop_margin_m"] >= -1e-9  # the CoP never leaves the sole (at its edge as a foot lands)
        assert sole["min_cop_margin_support_m"] > 9e-3  # while supporting: the controller's 1 cm (measured 9.98 mm)


def test_g1_walks_four_steps_with_the_same_code():
    """The second humanoid: ``g1_walk``'s file (only the robot and numbers differ from Talos's)
    cut to four steps of 0.1 m. Measured: 5 of 5 steps, slip ≤ 0.1 mm per stance, CoM ≤ 0.1 mm
    RMS, torque steps ≤ 0.2 N·m away from contact changes."""
    from gaussqp.sim import contact_report

    scenario = short_walk("g1_walk", 4, 0.1)
    result = scenario.run()
    walk = scenario.walk.report(result, scenario.plant)
    assert walk["steps_planned"] == walk["steps_completed"] == 5
    assert walk["distance_m"] == pytest.approx(0.4, abs=0.02)
    assert walk["com_rms_m"] < 1e-3 and walk["zmp_rms_m"] < 0.03 and walk["max_torque_jump"] < 2.0
    report = contact_report(result, scenario.plant)
    assert not report["fell"]
    assert max(sole["max_slip_m"] for sole in report["soles"].values()) < 1e-3


def test_the_walk_report_in_the_cli_json(tmp_path):
    """``gaussqp run NAME --json`` of a walking scenario carries ``walk`` (and ``contacts.fell``)."""
    import json

    from gaussqp.apps.cli import main

    out = tmp_path / "walk.json"
    assert main(["run", "talos_walk", "--duration", "1.2", "--no-progress", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    assert {"steps_planned", "steps_completed", "distance_m"} <= set(payload["walk"])
    assert payload["walk"]["steps_planned"] == 16 and payload["contacts"]["fell"] is False


def _in_cone_by_corners(w, origin, axes, half_length, half_width, mu) -> bool:
    """Whether the world wrench ``w`` (force, torque about ``origin``) is the sum of four corner
    forces, each in the friction pyramid ``|t_i · f| ≤ μ n · f`` of the sole's axes — an LP."""
    t1, t2, n = axes.T
    corners = [origin + axes @ np.array([sx * half_length, sy * half_width, 0.0]) for sx in (1, -1) for sy in (1, -1)]
    A_eq = np.zeros((6, 12))
    for i, c in enumerate(corners):
        for j in range(3):
            e = np.zeros(3)
            e[j] = 1.0
            A_eq[:3, 3 * i + j] = e
            A_eq[3:, 3 * i + j] = np.cross(c - origin, e)
    A_ub = []
    for i in range(4):
        for t in (t1, t2):
            for s in (1.0, -1.0):
                row = np.zeros(12)
                row[3 * i:3 * i + 3] = s * t - mu * n
                A_ub.append(row)
        row = np.zeros(12)
        row[3 * i:3 * i + 3] = -n
        A_ub.append(row)
    res = linprog(np.zeros(12), A_ub=np.array(A_ub), b_ub=np.zeros(len(A_ub)), A_eq=A_eq, b_eq=w,
                  bounds=[(None, None)] * 12, method="highs")
    return res.status == 0


def test_a_sole_made_yawed_gets_its_cone_in_the_landed_axes():
    """Talos standing yawed by 0.4 rad: each sole contact takes the sole's axes as it is made; a
    foot removed and made again after the base turned to 0.9 rad takes the new ones. For random
    wrenches (in the contact's axes), the library's 16-face cone ``K λ ≤ 0`` holds exactly when
    the wrench — turned to the world — is a sum of corner forces in the yawed pyramids (an LP on
    the corners built here from the sole's placement)."""
    talos = gaussqp.load_robot("talos")
    rng = np.random.default_rng(4)

    def stand(yaw):
        q = talos.q_rest.copy()
        q[3:7] = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
        return q

    feet = {f: gaussqp.SoleContact(f"{f}_sole_link", name=f, mu=0.4) for f in ("left", "right")}
    talos.update(talos.q_rest)
    ctrl = gaussqp.Controller(talos, [gaussqp.CoMTask(talos.com(), priority=0), gaussqp.PostureTask(priority=1)],
                              metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=list(feet.values()))
    ctrl.compute(stand(0.4), np.zeros(talos.nv), 0.0)
    ctrl.remove_contact("left", 0.001, 0.0)
    ctrl.compute(stand(0.4), np.zeros(talos.nv), 0.002)  # (the left contact goes)
    ctrl.add_contact(feet["left"], 0.003, 0.0)
    ctrl.compute(stand(0.9), np.zeros(talos.nv), 0.003)  # made again with the base turned
    for foot, yaw in (("right", 0.4), ("left", 0.9)):
        sole = feet[foot]
        talos.update(stand(yaw))
        M = talos.frame_placement(talos.frame_id(sole.frame))
        forward = M.rotation[:, 0] - M.rotation[2, 0] * np.array([0.0, 0.0, 1.0])
        assert math.atan2(forward[1], forward[0]) == pytest.approx(yaw, abs=1e-6)
        np.testing.assert_allclose(sole.axes[:, 0], forward / np.linalg.norm(forward), atol=1e-9)
        _cone_agrees_with_corners(sole, M.translation, rng, (30.0, 8.0))


def _cone_agrees_with_corners(sole, origin, rng, spread) -> None:
    """For 60 random wrenches λ (contact axes; tangential force and torques of standard deviations
    ``spread``), ``K λ ≤ 0`` exactly when the world wrench is a sum of corner forces in their
    pyramids (:func:`_in_cone_by_corners`) — with wrenches on both sides of the cone tried."""
    K = sole.cone()[0]
    inside = 0
    for _ in range(60):
        lam = np.concatenate([rng.normal(0, spread[0], 2), [rng.uniform(50, 400)], rng.normal(0, spread[1], 3)])
        ok = bool(np.all(K @ lam <= 1e-9 * np.abs(lam).sum()))
        w = np.concatenate([sole.axes @ lam[:3], sole.axes @ lam[3:]])
        assert ok == _in_cone_by_corners(w, origin, sole.axes, 0.5 * sole.length, 0.5 * sole.width, sole.mu), lam
        inside += ok
    assert 5 < inside < 55


def test_a_sole_on_a_tilted_surface_gets_its_cone_in_the_surface_axes():
    """A sole contact on a surface tilted 0.25 rad about x (its normal given): the contact's axes
    are the normal and the sole's forward axis projected on the surface (built here), and its cone
    agrees with the corner-force LP in those axes for random wrenches."""
    talos = gaussqp.load_robot("talos")
    rng = np.random.default_rng(5)
    normal = np.array([0.0, -math.sin(0.25), math.cos(0.25)])
    sole = gaussqp.SoleContact("right_sole_link", name="right", normal=normal, mu=0.5)
    talos.update(talos.q_rest)
    ctrl = gaussqp.Controller(talos, [gaussqp.CoMTask(talos.com(), priority=0), gaussqp.PostureTask(priority=1)],
                              metric="torque-limited", contacts=[sole])
    ctrl.compute(talos.q_rest, np.zeros(talos.nv), 0.0)  # (placed at its first tick)
    M = talos.frame_placement(talos.frame_id(sole.frame))
    forward = M.rotation[:, 0] - (M.rotation[:, 0] @ normal) * normal
    np.testing.assert_allclose(sole.axes[:, 2], normal, atol=1e-12)
    np.testing.assert_allclose(sole.axes[:, 0], forward / np.linalg.norm(forward), atol=1e-9)
    np.testing.assert_allclose(sole.axes[:, 1], np.cross(normal, sole.axes[:, 0]), atol=1e-12)
    _cone_agrees_with_corners(sole, M.translation, rng, (60.0, 10.0))

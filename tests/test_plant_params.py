"""Every parameter of the simulated world reaches the plant: the floor's height and friction, each
sole's corner layout, a push's frame, force, start and duration — and the fall detector says
True when the robot does fall. References are built here (corner positions from Pinocchio's frame
placements, momentum from ``crba``), not read back from the library."""

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.constraints import TorqueBounds
from gaussqp.contacts import SoleContact
from gaussqp.environment import Floor
from gaussqp.sim import Push, _FrictionalPlant, contact_report
from gaussqp.tasks import CoMTask, PostureTask

SOLES = {"left_sole_link": (0.20, 0.13), "right_sole_link": (0.22, 0.12)}  # two different rectangles


@pytest.fixture(scope="module")
def talos():
    return gaussqp.load_robot("talos")


def standing_controller(talos, q, mu=0.3, **kw):
    talos.update(q, np.zeros(talos.nv))
    feet = [SoleContact(f, size=s, mu=mu, name=f) for f, s in SOLES.items()]
    tasks = [CoMTask(talos.com().copy(), kp=100, kd=20), PostureTask(kp=10, weight=1e-3)]
    return gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=[TorqueBounds()], **kw)


def test_floor_corners_are_each_soles_rectangle_at_the_floors_height(talos):
    """Floor(height = 0.1 m, μ = 0.4) under two soles of different sizes: 8 unilateral contacts,
    four per sole at (±L/2, ±W/2, 0) in the sole frame, on the plane z = 0.1 with normal +z and
    μ = 0.4; the plant's gap of each corner is its height above that plane, computed here from
    Pinocchio's sole placement at a posture with the left ankle rolled 0.05 rad (equal to 1e-15)."""
    plant = Floor(height=0.1, mu=0.4).attach(talos, SOLES)
    contacts = plant.frictional_contacts
    assert len(contacts) == 8
    for frame, (length, width) in SOLES.items():
        mine = sorted(tuple(np.round(c.offset, 12)) for c in contacts if c.frame == frame)
        expected = sorted((sx * length / 2, sy * width / 2, 0.0) for sx in (1, -1) for sy in (1, -1))
        assert mine == expected, frame
    for c in contacts:
        assert c.point[2] == 0.1 and np.array_equal(c.normal, [0.0, 0.0, 1.0]) and c.mu == 0.4
    q = talos.q_rest.copy()
    q[12] += 0.05  # leg_left_6_joint: the left sole rolled, its corners at different heights
    q[2] += 0.1
    data = talos.model.createData()
    pin.framesForwardKinematics(talos.model, data, q)
    expected_gaps = [data.oMf[talos.model.getFrameId(c.frame)].act(c.offset)[2] - 0.1 for c in contacts]
    gaps = _FrictionalPlant(plant).gaps(q)
    np.testing.assert_allclose(gaps, expected_gaps, rtol=0, atol=1e-12)
    left = gaps[:4]
    assert left.max() - left.min() > 5e-3  # the roll lifts one edge: the layout matters


def test_talos_stands_on_a_raised_floor(talos):
    """Talos's rest posture lifted 0.1 m onto Floor(height = 0.1): it stands still (measured: the
    base within 1.1e-10 m of its start, the floor carrying the weight to 3e-11, corner gaps within
    2.2e-9 m), where a floor left at z = 0 drops it (the controller gives up at 0.04 s)."""
    q0 = talos.q_rest.copy()
    q0[2] += 0.1
    plant = Floor(height=0.1).attach(talos, SOLES)
    res = gaussqp.simulate(standing_controller(talos, q0), 0.3, plant=plant, q0=q0)
    report = contact_report(res, plant)
    assert not report["fell"]
    assert np.abs(res.q[:, 2] - q0[2]).max() < 1e-8
    weight = pin.computeTotalMass(talos.model) * 9.81
    fz = res.constraint_forces.reshape(len(res.t), 8, 3)[:, :, 2].sum(axis=1)
    assert fz[-1] == pytest.approx(weight, rel=1e-8)
    assert np.abs(res.closure_gap).max() < 1e-7


@pytest.mark.parametrize("mu,slips", [(1.0, False), (0.05, True)])
def test_floor_friction_reaches_the_plant(talos, mu, slips):
    """A 60 N push at the pelvis for 0.1 s (the controller believes μ = 0.3 and does not know of
    the push): on a floor of μ = 1 the soles stick (measured slip 4.8e-6 m); on μ = 0.05 — 44 N of
    friction for an 886 N robot — they slide (measured 7.4 mm by 0.3 s)."""
    q0 = talos.q_rest
    plant = Floor(mu=mu).attach(talos, SOLES)
    res = gaussqp.simulate(standing_controller(talos, q0, on_infeasible="relax"), 0.3, plant=plant,
                           pushes=[Push("base_link", [60.0, 0.0, 0.0], 0.05, 0.1)])
    report = contact_report(res, plant)
    slip = max(s["max_slip_m"] for s in report["soles"].values())
    if slips:
        assert slip > 3.5e-3, slip
    else:
        assert slip < 2e-5, slip
    assert not report["fell"]


def test_a_push_acts_on_its_frame_from_its_start_for_its_duration(panda):
    """The arm under gravity compensation only (no task gain, no damping), pushed at the hand with
    F = (0, 20, −10) N from 0.1 s for 0.02 s: still before (|q̇| = 0 to 1e-12), and after the push the
    generalised momentum gained is Jᵀ F Δt (Pinocchio's M and J at the start; 0.01 % relative for
    an impulse of exactly 20 steps of 1 ms); a push elsewhere, at another time or for another
    duration misses it — one step more is 5 % more."""
    hold = gaussqp.FramePositionTask("panda_hand", [0.0, 0.0, 0.0], kp=0.0, kd=0.0, name="hand", weight=1e-12)
    ctrl = gaussqp.Controller(panda, [hold], metric="I", joint_law=gaussqp.GravityCompensation(),
                              solver="closed-form")
    force = np.array([0.0, 20.0, -10.0])
    res = gaussqp.simulate(ctrl, 0.14, pushes=[Push("panda_hand", force, 0.1, 0.02)])
    before, after = res.t < 0.1 - 1e-9, np.searchsorted(res.t, 0.12 + 1e-9)
    assert np.abs(res.v[before]).max() < 1e-12
    model, data = panda.model, panda.model.createData()
    q = res.q[np.searchsorted(res.t, 0.1 - 1e-9)]
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    J = pin.computeFrameJacobian(model, data, q, panda.frame_id("panda_hand"), pin.LOCAL_WORLD_ALIGNED)[:3]
    expected = J.T @ force * 0.02
    gained = M @ res.v[after]
    steps = 20 * float(gained @ expected) / float(expected @ expected)
    assert np.linalg.norm(gained - expected) < 5e-3 * np.linalg.norm(expected), \
        f"the push gave the impulse of {steps:.2f} steps of 1 ms, not 20"


class NoTorque(gaussqp.Controller):
    """A controller that computes its command and sends zero torques instead (motors off)."""

    def compute(self, q, v, t, external_force=None):
        cmd = super().compute(q, v, t, external_force)
        cmd.u = np.zeros_like(cmd.u)
        return cmd


def test_fell_is_reported_when_the_robot_falls(talos):
    """Motors off: Talos crumples — the report says it fell (its base below 60 % of its start
    height: measured 0.29 of it after 0.4 s); with the controller on, on the same floor, it does
    not (its base within 0.5 % of its start height)."""
    q0 = talos.q_rest
    talos.update(q0, np.zeros(talos.nv))
    feet = [SoleContact(f, size=s, name=f) for f, s in SOLES.items()]
    off = NoTorque(talos, [CoMTask(talos.com().copy()), PostureTask(kp=10, weight=1e-3)], metric="torque-limited",
                   joint_law=gaussqp.GravityCompensation(), contacts=feet, on_infeasible="relax")
    plant = Floor().attach(talos, SOLES)
    res = gaussqp.simulate(off, 0.4, plant=plant)
    report = contact_report(res, plant)
    assert report["fell"] and report["min_base_height_m"] < 0.45 * q0[2]
    on = gaussqp.simulate(standing_controller(talos, q0), 0.4, plant=plant)
    report = contact_report(on, plant)
    assert not report["fell"] and report["min_base_height_m"] > 0.995 * q0[2]


def test_contact_report_reads_forces_and_motion_as_defined(talos):
    """contact_report on a hand-made run (three ticks; the corner forces and the base's motion
    chosen here): each sole's smallest loaded normal force, loaded share, centre of pressure
    margin (half-size minus |CoP|, from the corner forces by hand) and slip of its frame within a stance; and
    'fell' for a base below 60 % of its start height, or a tick with no sole loaded."""
    from gaussqp.sim import SimulationResult

    plant = Floor().attach(talos, SOLES)
    offsets = np.array([c.offset for c in plant.frictional_contacts])
    q = np.tile(talos.q_rest, (3, 1))
    q[1:, 0] += 0.004  # the whole robot slides 4 mm in x after the first tick
    fz = np.array([[100.0, 100, 100, 100, 200, 200, 200, 200],   # both soles loaded, CoPs centred
                   [150.0, 150, 50, 50, 0, 0, 0, 0.5],           # right unloaded (0.5 N < 1 N)
                   [300.0, 0, 0, 0, 100, 100, 100, 100]])       # left's CoP at its front-left corner
    forces = np.zeros((3, 8, 3))
    forces[:, :, 2] = fz
    res = SimulationResult(np.arange(3) * 1e-3, q, np.zeros((3, talos.nv)), np.zeros((3, talos.nu)), {}, {}, 1.0,
                           constraint_forces=forces.reshape(3, 24), closure_gap=np.zeros((3, 8)))
    report = contact_report(res, plant)
    left, right = report["soles"]["left_sole_link"], report["soles"]["right_sole_link"]
    assert left["min_normal_force_n"] == 300.0 and left["loaded_share"] == 1.0
    assert right["min_normal_force_n"] == 400.0 and right["loaded_share"] == pytest.approx(2 / 3)
    # CoP by hand: tick 1, left: (150 (c0 + c1) + 50 (c2 + c3)) / 400 along x; tick 2: at corner 0
    cop1 = (fz[1, :4] @ offsets[:4, :2]) / fz[1, :4].sum()
    half = np.array([0.10, 0.065])
    assert left["min_cop_margin_m"] == pytest.approx(min(np.min(half - np.abs(cop1)), 0.0), abs=1e-12)
    assert right["min_cop_margin_m"] == pytest.approx(np.min([0.11, 0.06]), abs=1e-12)  # centred: the half-width
    # slip within a stance: the left sole's one stance slides 4 mm; the right one's two stances
    # (broken at tick 1) each stay where they began
    assert left["max_slip_m"] == pytest.approx(0.004, abs=1e-12) and left["stances"] == 1
    assert right["max_slip_m"] == 0.0 and right["stances"] == 2
    assert not report["fell"] and report["min_base_height_m"] == pytest.approx(talos.q_rest[2])
    dropped = res.q.copy()
    dropped[2, 2] = 0.59 * talos.q_rest[2]
    assert contact_report(SimulationResult(res.t, dropped, res.v, res.u, {}, {}, 1.0,
                                           constraint_forces=res.constraint_forces), plant)["fell"]
    airborne = forces.copy()
    airborne[1, :, 2] = 0.1  # 0.8 N in all: no sole loaded at that tick
    assert contact_report(SimulationResult(res.t, res.q, res.v, res.u, {}, {}, 1.0,
                                           constraint_forces=airborne.reshape(3, 24)), plant)["fell"]

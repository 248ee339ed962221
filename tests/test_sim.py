"""The closed-loop simulator, and the paper's evaluation in small."""

import numpy as np
import pytest

import gaussqp
from gaussqp.apps import evaluation


@pytest.fixture(scope="module")
def path(panda):
    return evaluation.hand_path(panda, 4.0)


def test_perfect_model_tracks_figure_eight(panda, path):
    res = evaluation.run_figure_eight(panda, panda, "M^-1", 4.0, cycles=0.5)
    assert res.rms_task_error < 4e-5  # measured 1.38e-5 m
    assert res.t.shape == (2000,) and res.q.shape == (2000, 7) and res.u.shape == (2000, 7)
    np.testing.assert_allclose(res.task_target["hand"][0], path(0.0).pos)


def test_perturbed_model_errs_more(panda):
    wrong = panda.perturbed(seed=0, **evaluation.PERTURBATION)
    good = evaluation.run_figure_eight(panda, panda, "M^-2", 4.0, cycles=0.25)
    bad = evaluation.run_figure_eight(panda, wrong, "M^-2", 4.0, cycles=0.25)
    # measured 1.32e-5 m and 2.59e-3 m (20 % mass, 1 cm CoM, 20 % inertia errors): the model
    # error, not the simulation, sets the second — a perturbation half as large would not reach it
    assert good.rms_task_error < 4e-5
    assert bad.rms_task_error == pytest.approx(2.59e-3, rel=0.1)


def test_integrators_have_their_order_against_a_fine_solution(panda):
    """The closed loop (1 kHz control, zero-order hold) integrated with plant steps of 1, 0.5 and
    0.25 ms against RK4 at 0.01 ms: Euler's error halves with the step (first order: measured
    ratios 1.999, 2.000), RK4's drops 16× (fourth order: measured 16.03, then rounding at
    1e-14) — a stage evaluated at the wrong point breaks these ratios; its error at 1 ms is
    3.7e-13 rad."""
    def final_q(integrator, dt):
        return evaluation.run_figure_eight(panda, panda, "M^-2", 4.0, cycles=0.05, integrator=integrator,
                                           dt=dt, control_dt=1e-3).q[-1]
    ref = final_q("rk4", 1e-5)
    euler = [np.abs(final_q("euler", dt) - ref).max() for dt in (1e-3, 5e-4, 2.5e-4)]
    rk4 = [np.abs(final_q("rk4", dt) - ref).max() for dt in (1e-3, 5e-4)]
    assert 1.95 < euler[0] / euler[1] < 2.05 and 1.95 < euler[1] / euler[2] < 2.05
    assert 14.0 < rk4[0] / rk4[1] < 18.0 and rk4[0] < 1e-12


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_integrators_and_control_rate(panda, integrator):
    """Control at 1 kHz over a 2 kHz plant: 1000 ticks for 0.25 s × 4 s, logged per control tick;
    the hand tracks to the zero-order hold's residue (measured 3.5e-5 m with Euler, 1.3e-5 m with
    RK4: the plant's own error is part of it with Euler)."""
    res = evaluation.run_figure_eight(panda, panda, "M^-2", 4.0, cycles=0.25, integrator=integrator,
                                      dt=5e-4, control_dt=1e-3)
    assert res.t.size == 1000 and np.allclose(np.diff(res.t), 1e-3)
    assert res.rms_task_error < {"euler": 5e-5, "rk4": 2e-5}[integrator]
    assert res.meta["integrator"] == integrator


def test_rk4_is_more_accurate_than_euler():
    """Free motion of the prismatic pair under a constant force: exact solution is a parabola."""
    robot = gaussqp.load_robot("prismatic2")
    task = gaussqp.JointTrajectoryTask(gaussqp.MinimumJerk([0.0, 0.0], [0.3, -0.2], 1.0), kp=400, kd=40)
    ctrl = gaussqp.Controller(robot, [task], metric="I")
    fine = gaussqp.simulate(ctrl, 1.0, dt=1e-5, control_dt=1e-3, integrator="rk4")
    errs = {}
    for integrator in ("euler", "rk4"):
        res = gaussqp.simulate(ctrl, 1.0, dt=1e-3, integrator=integrator)
        errs[integrator] = np.abs(res.q - fine.q).max()
    # measured 8.1e-5 m (Euler, first order) and 3.0e-15 m (RK4: a constant force per tick on a
    # double integrator is a parabola, which RK4 integrates exactly)
    assert 4e-5 < errs["euler"] < 1.6e-4
    assert errs["rk4"] < 1e-13


def test_sensor_noise_is_seeded(panda):
    task = gaussqp.JointTrajectoryTask(panda.q_rest, kp=100)
    ctrl = gaussqp.Controller(panda, [task], metric="M^-1")
    a = gaussqp.simulate(ctrl, 0.05, sensor_noise=(1e-3, 1e-2), seed=5)
    b = gaussqp.simulate(ctrl, 0.05, sensor_noise=(1e-3, 1e-2), seed=5)
    c = gaussqp.simulate(ctrl, 0.05, sensor_noise=(1e-3, 1e-2), seed=6)
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.allclose(a.u, c.u)
    assert a.rms_task_error > 0  # logged at the true state, which the noise has moved


def test_result_saves_and_loads(panda, tmp_path):
    res = evaluation.run_figure_eight(panda, panda, "I", 4.0, cycles=0.05)
    path = res.save(tmp_path / "run.npz")
    back = gaussqp.SimulationResult.load(path)
    np.testing.assert_array_equal(back.q, res.q)
    np.testing.assert_array_equal(back.task_position["hand"], res.task_position["hand"])
    assert back.rms_task_error == pytest.approx(res.rms_task_error)
    assert back.meta["metric"] == "I"


def test_identity_metric_needs_armature_reaction_wheel():
    """equations.md: without rotor inertia N = I spins the Panda's wrist away; with it, it does not."""
    geared, bare = evaluation.reaction_wheel_case(duration=1.0)
    assert (geared["armature_kg_m2"], bare["armature_kg_m2"]) == (0.1, 0.0)
    # measured over 1 s: 13.3 rad/s bare (the wrist 2.43 rad away), 0.235 rad/s geared
    assert bare.get("max_abs_v7", np.inf) > 8.0 and bare["final_q7_offset"] > 1.5
    assert geared["max_abs_v7"] < 0.5 and abs(geared["final_q7_offset"]) < 0.2
    assert geared["rms_m"] < 3e-5  # the hand tracks either way (measured 1.42e-5 m)


def test_example1_internal_motion():
    """Bare Theorem 1: no drift from the paper's start, linear drift when excited; PD u1 stabilises
    it and leaves the task error unchanged."""
    rows = {(r["target"], r["start"], r["metric"], r["law"]): r for r in evaluation.example1(duration=3.0)}
    bare, pd = "Theorem 1 (u1 = 0)", "Theorem 3, PD u1"
    for metric in ("I", "M^-1"):
        rest = rows[("hold x_d", "on task, ṡ = 0", metric, bare)]
        assert rest["internal_max_abs_m"] < 1e-12
        kicked = rows[("hold x_d", "on task, ṡ = 0.1 m/s", metric, bare)]
        # s(t) = 0.1 t exactly (free double integrator), sampled at the last tick t = 3 − 1 ms
        assert kicked["internal_final_m"] == pytest.approx(0.1 * (3.0 - 1e-3), rel=1e-6)
        assert kicked["internal_velocity_final"] == pytest.approx(0.1, rel=1e-9)
        stab = rows[("hold x_d", "on task, ṡ = 0.1 m/s", metric, pd)]
        assert abs(stab["internal_final_m"]) < 1e-3
        for target in ("hold x_d", "sinusoid x_d"):
            for start in ("on task, ṡ = 0", "on task, ṡ = 0.1 m/s"):
                a, b = rows[(target, start, metric, bare)], rows[(target, start, metric, pd)]
                assert abs(a["task_rms_m"] - b["task_rms_m"]) < 1e-9


def test_frame_pose_task_converges(panda):
    """6-D pose task: from the rest posture to a pose 5 cm away and rotated 0.3 rad about z."""
    import pinocchio as pin

    panda.update(panda.q_rest, np.zeros(7))
    start = panda.frame_placement(panda.frame_id("panda_hand"))
    goal_R = pin.exp3(np.array([0.0, 0.0, 0.3])) @ start.rotation
    goal_p = start.translation + np.array([0.05, 0.0, -0.05])
    task = gaussqp.FramePoseTask("panda_hand", goal_p, goal_R, kp=50.0)
    ctrl = gaussqp.Controller(panda, [task], metric="M^-1", joint_law=gaussqp.paper_joint_law())
    res = gaussqp.simulate(ctrl, 1.5)
    pos_err = np.linalg.norm(res.task_target["panda_hand"][:, :3] - res.task_position["panda_hand"][:, :3], axis=1)
    assert pos_err[0] == pytest.approx(np.sqrt(2) * 0.05)
    assert pos_err[-1] < 1e-3
    panda.update(res.q[-1], res.v[-1])
    final = panda.frame_placement(panda.frame_id("panda_hand"))
    assert np.linalg.norm(pin.log3(goal_R @ final.rotation.T)) < 1e-3


def test_reaction_wheel_runs_until_the_bare_wrist_runs_away():
    """Long enough to show it: without armature the closed loop fails (and says when) before the
    default duration ends; with armature the wrist stays slow for the whole run."""
    geared, bare = evaluation.reaction_wheel_case()
    assert bare["rms_m"] is None and 1.0 < bare["diverged_at_s"] < evaluation.REACTION_WHEEL_S
    assert geared["max_abs_v7"] < 1.0 and geared["duration_s"] == evaluation.REACTION_WHEEL_S


def test_one_step_of_each_integrator_is_its_formula(panda):
    """One plant step from a moving state, against the integrators written out here on Pinocchio's
    ``aba`` and ``integrate``: semi-implicit Euler (v ← v + h a(q, v); q ← q ⊕ h v_new, not the
    old v) and classical RK4 (stages at q ⊕ h/2 v, q ⊕ h/2 v₂, q ⊕ h v₃; weights 1, 2, 2, 1),
    equal to rounding (measured 0 and 1e-16); the explicit-Euler slip (q ⊕ h v_old) is h² a = 3.8e-5 rad off."""
    import pinocchio as pin

    from gaussqp.sim import _Plant, _step_euler, _step_rk4

    model, data = panda.model, panda.model.createData()
    rng = np.random.default_rng(2)
    q, v, tau, h = panda.q_rest + rng.normal(0, 0.3, 7), rng.normal(0, 1.0, 7), rng.normal(0, 5.0, 7), 1e-3

    def acc(qq, vv):
        return pin.aba(model, data, qq, vv, tau)

    plant = _Plant(panda)
    q1, v1 = _step_euler(plant, q, v, tau, h)
    v_ref = v + h * acc(q, v)
    np.testing.assert_allclose(v1, v_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(q1, pin.integrate(model, q, h * v_ref), rtol=0, atol=1e-14)
    assert np.abs(pin.integrate(model, q, h * v) - q1).max() > 1e-5  # the semi-implicit part is seen
    a1 = acc(q, v)
    v2 = v + 0.5 * h * a1
    a2 = acc(pin.integrate(model, q, 0.5 * h * v), v2)
    v3 = v + 0.5 * h * a2
    a3 = acc(pin.integrate(model, q, 0.5 * h * v2), v3)
    v4 = v + h * a3
    a4 = acc(pin.integrate(model, q, h * v3), v4)
    q_ref = pin.integrate(model, q, h / 6 * (v + 2 * v2 + 2 * v3 + v4))
    v_ref = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    q4, v4_lib = _step_rk4(plant, q, v, tau, h)
    np.testing.assert_allclose(v4_lib, v_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(q4, q_ref, rtol=0, atol=1e-14)


def test_sensor_noise_has_the_requested_size_on_q_and_on_v(panda):
    """What the controller is given, against the plant's true state: Gaussian noise of standard
    deviation σ_q = 1e-3 rad on q and σ_v = 2e-2 rad/s on q̇, each its own (measured 0.4 % and 0.04 %
    off over 300 ticks × 7 joints, whose sampling error is 1.5 %; a σ swapped or dropped is off by 20×)."""
    seen = []

    class Recording(gaussqp.Controller):
        def compute(self, q, v, t, external_force=None):
            seen.append((np.array(q, dtype=float), np.array(v, dtype=float)))
            return super().compute(q, v, t, external_force)

    ctrl = Recording(panda, [gaussqp.JointTrajectoryTask(panda.q_rest, kp=100)], metric="M^-1")
    res = gaussqp.simulate(ctrl, 0.3, sensor_noise=(1e-3, 2e-2), seed=3)
    dq = np.array([s[0] for s in seen]) - res.q
    dv = np.array([s[1] for s in seen]) - res.v
    assert dq.std() == pytest.approx(1e-3, rel=0.05) and abs(dq.mean()) < 1e-4
    assert dv.std() == pytest.approx(2e-2, rel=0.05) and abs(dv.mean()) < 2e-3
    assert abs(np.corrcoef(dq.ravel(), dv.ravel())[0, 1]) < 0.1


def test_rms_errors_are_the_root_mean_square_of_the_error_norms():
    """SimulationResult.rms_errors on hand-made logs: √(mean over ticks of ‖x_d − x‖²), per task,
    and rms_task_error the first task's (errors of norm 3, 4, 0: √(25/3); a mean of norms would
    give 7/3, a per-axis RMS 2.04)."""
    t = np.arange(3) * 1e-3
    target = np.zeros((3, 2))
    position = np.array([[3.0, 0.0], [0.0, 4.0], [0.0, 0.0]])
    res = gaussqp.SimulationResult(t, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1)),
                                   {"a": position, "b": position[:, :1]}, {"a": target, "b": target[:, :1]}, 1.0)
    assert res.rms_errors["a"] == pytest.approx(np.sqrt(25.0 / 3.0), rel=1e-15)
    assert res.rms_errors["b"] == pytest.approx(np.sqrt(9.0 / 3.0), rel=1e-15)
    assert res.rms_task_error == res.rms_errors["a"]

"""The centroidal angular-momentum task against a reference written here from first principles:
``h_ang = Σ_i (R_i I_i R_iᵀ ω_i + m_i (c_i − c) × ċ_i)`` over the bodies, from their world
placements, velocities and inertias (no centroidal function of Pinocchio's), and its drift by finite
differences along ``q(t) = q ⊕ (v t + ½ a t²)``, ``q̇(t) = v + a t`` — on Talos and g1."""

import numpy as np
import pinocchio as pin
import pytest

import gaussqp
from gaussqp.contacts import SoleContact
from gaussqp.tasks import AngularMomentumTask, PostureTask
from gaussqp.trajectories import Sinusoid

ROBOTS = ("talos", "g1")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return gaussqp.load_robot(request.param)


def random_state(robot, rng, spread=0.4):
    """A configuration near the reference posture (moved on the Lie group) and a velocity of
    about 1 rad/s (m/s) per joint."""
    q = pin.integrate(robot.model, robot.q_rest, rng.uniform(-spread, spread, robot.nv))
    return q, rng.normal(0.0, 1.0, robot.nv)


def bodies(robot, q, v):
    """Each body's ``(m_i, c_i, ċ_i, R_i I_i R_iᵀ, ω_i)`` in world axes, from the joint placements
    and the joints' spatial velocities (Pinocchio's forward kinematics) and the model's inertias
    (mass, centre of mass and rotational inertia about it, in the joint's axes)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    out = []
    for i in range(1, model.njoints):
        inertia, M, vel = model.inertias[i], data.oMi[i], data.v[i]
        R = M.rotation
        out.append((inertia.mass, M.act(inertia.lever), R @ (vel.linear + np.cross(vel.angular, inertia.lever)),
                    R @ inertia.inertia @ R.T, R @ vel.angular))
    return out


def momentum(robot, q, v):
    """The centroidal momentum ``(m ċ, h_ang)`` (kg·m/s, kg·m²/s; world axes, about the CoM)."""
    parts = bodies(robot, q, v)
    mass = sum(m for m, *_ in parts)
    c = sum(m * ci for m, ci, *_ in parts) / mass
    linear = sum(m * cdot for m, _, cdot, *_ in parts)
    angular = sum(inertia @ w + m * np.cross(ci - c, cdot) for m, ci, cdot, inertia, w in parts)
    return np.concatenate([linear, angular])


def momentum_by_finite_differences(robot, q, v, dt=1e-5):
    """The same sum with each body's ``ω_i`` and ``ċ_i`` taken by central differences of its world
    placement along ``q ⊕ v t`` (no velocity from Pinocchio at all)."""
    model, data = robot.model, robot.model.createData()

    def placements(t):
        pin.forwardKinematics(model, data, pin.integrate(model, q, v * t))
        return [pin.SE3(data.oMi[i]) for i in range(1, model.njoints)]

    before, now, after = placements(-dt), placements(0.0), placements(dt)
    mass = sum(model.inertias[i].mass for i in range(1, model.njoints))
    c = sum(model.inertias[i].mass * now[i - 1].act(model.inertias[i].lever) for i in range(1, model.njoints)) / mass
    h = np.zeros(3)
    for i in range(1, model.njoints):
        inertia, b, M, a = model.inertias[i], before[i - 1], now[i - 1], after[i - 1]
        omega = pin.log3(a.rotation @ b.rotation.T) / (2 * dt)
        cdot = (a.act(inertia.lever) - b.act(inertia.lever)) / (2 * dt)
        h += M.rotation @ inertia.inertia @ M.rotation.T @ omega + inertia.mass * np.cross(M.act(inertia.lever) - c, cdot)
    return h


def test_rows_are_the_angular_momentum_of_the_bodies(robot, rng):
    """``A q̇`` of the task (and the logged position) is the sum over the bodies, to rounding."""
    task = AngularMomentumTask()
    task.bind(robot)
    worst = 0.0
    for _ in range(5):
        q, v = random_state(robot, rng)
        eq = task.evaluate(robot.update(q, v), 0.0)
        assert eq.A.shape == (3, robot.nv) and eq.b.shape == (3,)
        h = momentum(robot, q, v)
        np.testing.assert_array_equal(eq.position, eq.A @ v)
        worst = max(worst, np.abs(eq.A @ v - h[3:]).max() / np.abs(h[3:]).max())
        # the linear rows of A_g are m J_com (the CoM task's)
        np.testing.assert_allclose(robot.centroidal_map()[:3], pin.computeTotalMass(robot.model) * robot.com_jacobian(),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.centroidal_map() @ v, h, rtol=0, atol=5e-15 * np.abs(h).max())
    assert worst < 2e-14, worst  # measured 5.1e-15 (Talos), 4.0e-15 (g1)


def test_reference_agrees_with_velocities_from_placements(robot, rng):
    """The reference's body velocities are those of the placements (central differences, O(dt²))."""
    q, v = random_state(robot, rng)
    h = momentum(robot, q, v)[3:]
    np.testing.assert_allclose(momentum_by_finite_differences(robot, q, v), h, rtol=0,
                               atol=1e-9 * np.abs(h).max())  # measured 1.5e-10 (Talos), 1.4e-10 (g1) relative


def test_drift_by_finite_differences(robot, rng):
    """``(h(q(dt), q̇(dt)) − h(q(−dt), q̇(−dt))) / 2dt = A_g a + Ȧ_g q̇`` for random ``a``, with
    ``q(t) = q ⊕ (v t + ½ a t²)`` and ``q̇(t) = v + a t`` (the reference momentum at both ends);
    the linear part too (``m c̈``). The difference falls as dt² (100× from dt = 1e-4 to 1e-5):
    what is left is the central difference's truncation, not an error of the drift."""
    worst = {1e-4: np.zeros(2), 1e-5: np.zeros(2)}
    for _ in range(3):
        q, v = random_state(robot, rng)
        a = rng.normal(0.0, 3.0, robot.nv)
        robot.update(q, v)
        predicted = robot.centroidal_map() @ a + robot.centroidal_drift()

        def h(t, q=q, v=v, a=a):
            return momentum(robot, pin.integrate(robot.model, q, v * t + 0.5 * a * t * t), v + a * t)

        for dt, w in worst.items():
            rate = (h(dt) - h(-dt)) / (2 * dt)
            for k, rows in enumerate((slice(0, 3), slice(3, 6))):
                w[k] = max(w[k], np.abs(rate[rows] - predicted[rows]).max() / np.abs(predicted[rows]).max())
    assert worst[1e-5].max() < 1.5e-9, worst  # measured 4.4e-10 / 6.0e-10 (Talos), 3.3e-10 / 3.7e-10 (g1)
    assert np.all(worst[1e-4] / worst[1e-5] > 80), worst  # measured 99–101


def test_b_is_the_damped_rate_minus_the_drift(robot, rng):
    """``b = ḣ_d + K_D (h_d − A q̇) − (Ȧ_g q̇)_ang`` with a moving target and a matrix gain; on the
    chosen axes only (``"xz"``: rows x and z)."""
    target = Sinusoid([1.0, -2.0, 0.5], [0.3, 0.2, 0.1], period=2.0)
    Kd = np.diag([4.0, 5.0, 6.0]) + 0.5
    task = AngularMomentumTask(kd=Kd, target=target)
    xz = AngularMomentumTask(kd=[4.0, 6.0], target=Sinusoid([1.0, 0.5], [0.3, 0.1], period=2.0), axes="xz")
    task.bind(robot), xz.bind(robot)
    q, v = random_state(robot, rng)
    t = 0.3
    state = robot.update(q, v)
    eq, eq_xz = task.evaluate(state, t), xz.evaluate(state, t)
    s = target(t)
    h = momentum(robot, q, v)[3:]
    drift = robot.centroidal_drift()[3:]
    np.testing.assert_allclose(eq.b, s.vel + Kd @ (s.pos - h) - drift, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(eq.error, s.pos - h, atol=1e-12)
    np.testing.assert_array_equal(eq.target, s.pos)
    np.testing.assert_array_equal(eq.velocity_target, s.pos)  # A q̇ should be h_d
    np.testing.assert_array_equal(eq_xz.A, eq.A[[0, 2]])
    np.testing.assert_allclose(eq_xz.b, s.vel[[0, 2]] + np.diag([4.0, 6.0]) @ (s.pos - h)[[0, 2]] - drift[[0, 2]],
                               rtol=1e-12, atol=1e-12)


def test_the_drift_is_computed_only_when_asked_once_per_tick(robot, rng):
    """``update`` does not compute the centroidal drift; the first request does (on a Pinocchio
    data of its own: the tick's frame placements, CoM and its drift are untouched), the second
    returns the same array, and the next update starts afresh."""
    fresh = robot.copy()
    q, v = random_state(fresh, rng)
    fresh.update(q, v)
    assert fresh._centroidal_data is None and fresh._centroidal_drift is None
    fid = fresh.frame_id(gaussqp.robot.FEET[robot.name][0][0])
    placement, com_drift, frame_drift = fresh.frame_placement(fid).copy(), fresh.com_drift().copy(), \
        fresh.frame_drift(fid).copy()
    first = fresh.centroidal_drift()
    assert fresh.centroidal_drift() is first
    np.testing.assert_array_equal(fresh.frame_placement(fid).homogeneous, placement.homogeneous)
    np.testing.assert_array_equal(fresh.frame_drift(fid), frame_drift)
    fresh._com_drift = None  # recomputed from the tick's data: the same
    np.testing.assert_array_equal(fresh.com_drift(), com_drift)
    fresh.update(q, 2 * v)
    assert fresh._centroidal_drift is None
    np.testing.assert_allclose(fresh.centroidal_drift(), 4 * first, rtol=1e-12, atol=1e-12)  # quadratic in q̇


def test_gains_targets_and_bad_input():
    task = AngularMomentumTask()
    assert (task.name, task.unit, task.dim, task.weight, task.priority) == ("angular momentum", "kg·m²/s", 3,
                                                                            None, None)
    np.testing.assert_array_equal(task.Kd, 10.0 * np.eye(3))
    np.testing.assert_array_equal(task.Kp, 0.0)
    np.testing.assert_array_equal(task.trajectory(1.0).pos, 0.0)
    task.set_gains(kd=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(task.Kd, np.diag([1.0, 2.0, 3.0]))
    task.set_target([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(task.trajectory(0.0).pos, [0.1, 0.2, 0.3])
    task.set_target(None)
    np.testing.assert_array_equal(task.trajectory(0.0).pos, 0.0)
    soft = AngularMomentumTask(kd=5.0, weight=0.1, priority=1, name="spin", axes="z")
    assert (soft.name, soft.weight, soft.priority, soft.dim) == ("spin", 0.1, 1, 1)
    with pytest.raises(gaussqp.DefinitionError, match="no kp"):
        task.set_gains(kp=10.0)
    with pytest.raises(gaussqp.DefinitionError, match="needs kd"):
        task.set_gains()
    with pytest.raises(gaussqp.DefinitionError, match="positive semi-definite"):
        AngularMomentumTask(kd=-1.0)
    with pytest.raises(gaussqp.ShapeError, match="axes"):
        AngularMomentumTask(axes="xw")
    with pytest.raises(gaussqp.ShapeError, match="dimension 2"):
        AngularMomentumTask(target=[0.0, 0.0])
    with pytest.raises(gaussqp.ShapeError):
        task.set_target([1.0])


def _swing(robot, dt, kd, duration=0.2):
    """The angular momentum ``h(t)`` (every ``dt``) of ``robot`` under a controller with both soles
    down, the task hard and a soft posture, integrating the commanded q̈ (semi-implicit Euler) from
    a random swing of the joints with the soles still; and the worst task residual."""
    soles, size = gaussqp.robot.FEET[robot.name]
    feet = [SoleContact(s, size=size, name=s, f_min=0.0) for s in soles]
    ctrl = gaussqp.Controller(robot, [AngularMomentumTask(kd=kd), PostureTask(kp=1.0, weight=1e-3)],
                              metric="torque-limited", contacts=feet)
    q = robot.q_rest.copy()
    robot.update(q)
    J = np.vstack([robot.frame_jacobian(robot.frame_id(s)) for s in soles])
    v = np.zeros(robot.nv)
    v[6:] = np.random.default_rng(7).normal(0.0, 0.3, robot.nv - 6)
    v -= np.linalg.pinv(J) @ (J @ v)  # the soles still
    robot.update(q, v)
    hs, residual = [robot.centroidal_map()[3:] @ v], 0.0
    for k in range(int(round(duration / dt))):
        cmd = ctrl.compute(q, v, k * dt)
        residual = max(residual, cmd.residuals["angular momentum"])
        v = v + cmd.qdd * dt
        q = pin.integrate(robot.model, q, v * dt)
        robot.update(q, v)
        hs.append(robot.centroidal_map()[3:] @ v)
    return np.array(hs), residual


def test_controller_damps_the_angular_momentum_of_a_standing_robot(robot):
    """The commanded q̈ meets ``A q̈ = b`` (both soles down, K_D = 5/s) and the angular momentum,
    integrated from it, decays as ``h₀ exp(−K_D t)``: the integrator's O(dt) error halves with dt
    (1 ms → 0.5 ms), and the Richardson extrapolation of the two runs is within 1e-4 of it."""
    kd = 5.0
    coarse, res_coarse = _swing(robot, 1e-3, kd)
    fine, res_fine = _swing(robot, 5e-4, kd)
    fine = fine[::2]
    h0 = coarse[0]
    expected = h0 * np.exp(-kd * 1e-3 * np.arange(len(coarse)))[:, None]

    def error(h):
        return np.abs(h - expected).max() / np.abs(h0).max()

    assert max(res_coarse, res_fine) < 1e-11  # measured 1.3e-13 (Talos), 1.0e-13 (g1)
    assert 1.9 < error(coarse) / error(fine) < 2.1  # measured 2.004 (Talos), 2.003 (g1)
    assert error(2 * fine - coarse) < {"talos": 2e-4, "g1": 3e-6}[robot.name]  # measured 8.2e-5, 1.0e-6
    assert np.abs(coarse[-1]).max() < 0.4 * np.abs(h0).max()  # exp(−1) = 0.37 of it is left after 0.2 s

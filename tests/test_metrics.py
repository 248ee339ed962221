"""Metrics as named choices and objects: every form gives L Lᵀ = N⁻¹ and the controller's u
equals closed_form with that N."""

import numpy as np
import pytest
from conftest import random_state

import gaussqp
from gaussqp import closed_form
from gaussqp.metrics import as_metric


def N_of(name, M, robot):
    if name == "M^-2":
        Mi = np.linalg.inv(M)
        return Mi @ Mi
    if name == "M^-1":
        return np.linalg.inv(M)
    if name == "torque-limited":
        return np.diag(1.0 / robot.u_max)
    return np.eye(M.shape[0])


@pytest.mark.parametrize("name", ["M^-2", "M^-1", "I", "torque-limited"])
def test_named_factor_inverts_metric(panda, rng, name):
    q, v = random_state(panda, rng)
    state = panda.update(q, v)
    L = as_metric(name, panda).factor(state)
    L = np.eye(7) if L is None else L
    np.testing.assert_allclose(L @ L.T @ N_of(name, state.M, panda), np.eye(7), atol=1e-8)


def _controller_vs_closed_form(panda, rng, metric, N_fn):
    traj = gaussqp.figure_eight([0.3, 0.0, 0.5], 4.0)
    task = gaussqp.FramePositionTask("panda_hand", traj, kp=50)
    law = gaussqp.paper_joint_law()
    ctrl = gaussqp.Controller(panda, [task], metric=metric, joint_law=law)
    q, v = random_state(panda, rng)
    cmd = ctrl.compute(q, v, 1.3)
    state = panda.update(q, v)
    eq = cmd.equations[0]
    expected = closed_form(state.M, -state.h, eq.A, eq.b, N=N_fn(state), u1=law.torque(state))
    np.testing.assert_allclose(cmd.u, expected, rtol=1e-9, atol=1e-9)


def test_array_metric(panda, rng):
    W = np.diag(rng.uniform(0.5, 3.0, 7)) + 0.1
    _controller_vs_closed_form(panda, rng, W, lambda s: W)


def test_callable_metric(panda, rng):
    fn = lambda state: np.diag(1.0 + state.q**2)  # noqa: E731
    _controller_vs_closed_form(panda, rng, fn, fn)


@pytest.mark.parametrize("name", ["M^-2", "M^-1", "I", "torque-limited"])
def test_named_metric_in_controller(panda, rng, name):
    _controller_vs_closed_form(panda, rng, name, lambda s: N_of(name, s.M, panda))


def test_eq14_gravity_compensation_as_u1(rng):
    """(14): with u1 = −F = C + G, u = C + G + N^{-1/2}(A M⁻¹ N^{-1/2})⁺ b."""
    n = 5
    X = rng.normal(size=(n, n))
    M, N = X @ X.T + n * np.eye(n), np.diag(rng.uniform(0.5, 2.0, n))
    F, A, b = rng.normal(size=n), rng.normal(size=(2, n)), rng.normal(size=2)
    root = np.diag(np.diag(N) ** -0.5)
    printed = -F + root @ np.linalg.pinv(A @ np.linalg.solve(M, root)) @ b
    np.testing.assert_allclose(closed_form(M, F, A, b, N=N, u1=-F), printed, rtol=1e-9)


def test_torque_limited_needs_finite_limits():
    muscles = gaussqp.Robot(gaussqp.load_robot("double_pendulum").model, "muscles", D=np.ones((2, 3)))
    with pytest.raises(gaussqp.MetricError, match="finite actuator limits"):
        as_metric("torque-limited", muscles)

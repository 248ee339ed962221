"""Gauge invariance: only N = M⁻¹ is invariant under a change of joint coordinates (units);
every metric is unchanged by a change of task coordinates."""

import numpy as np
import pytest
from conftest import random_state

from gaussqp import closed_form


def metric_matrix(name, M):
    if name == "M^-1":
        return np.linalg.inv(M)
    if name == "M^-2":
        Mi = np.linalg.inv(M)
        return Mi @ Mi
    return np.eye(M.shape[0])


def problem(panda, rng):
    q, v = random_state(panda, rng)
    state = panda.update(q, v)
    fid = panda.frame_id("panda_hand")
    J = panda.frame_jacobian(fid)[:3].copy()
    return state.M, -state.h, J, rng.normal(size=3)


@pytest.mark.parametrize("name,invariant", [("M^-1", True), ("M^-2", False), ("I", False)])
def test_joint_coordinate_change(panda, rng, name, invariant):
    """q = S q̄: M̄ = SᵀMS, F̄ = SᵀF, Ā = AS, ū = Sᵀu; the metric is re-derived in the new coordinates."""
    M, F, A, b = problem(panda, rng)
    S = np.diag(rng.uniform(0.1, 10.0, 7)) @ (np.eye(7) + 0.3 * rng.normal(size=(7, 7)))  # units and mixing
    u = closed_form(M, F, A, b, N=metric_matrix(name, M))
    Mb, Fb, Ab = S.T @ M @ S, S.T @ F, A @ S
    ub = closed_form(Mb, Fb, Ab, b, N=metric_matrix(name, Mb))
    u_back = np.linalg.solve(S.T, ub)  # physical torques from the new coordinates' commands
    same = np.linalg.norm(u_back - u) <= 1e-7 * np.linalg.norm(u)
    assert same == invariant, (name, np.linalg.norm(u_back - u) / np.linalg.norm(u))


@pytest.mark.parametrize("name", ["M^-1", "M^-2", "I"])
def test_task_coordinate_change(panda, rng, name):
    """A → T A, b → T b (invertible T) changes no metric's answer for a consistent task."""
    M, F, A, b = problem(panda, rng)
    T = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    N = metric_matrix(name, M)
    u = closed_form(M, F, A, b, N=N)
    np.testing.assert_allclose(closed_form(M, F, T @ A, T @ b, N=N), u, rtol=1e-8, atol=1e-8 * np.abs(u).max())

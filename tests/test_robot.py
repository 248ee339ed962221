"""Robots: loaders, per-tick quantities against direct Pinocchio calls, model error."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

import gaussqp


@pytest.mark.parametrize("name,nv,nu,frame", [
    ("panda", 7, 7, "panda_hand"), ("ur5", 6, 6, "tool0"),
    ("kinova", 6, 6, "j2s6s200_end_effector"), ("talos", 38, 32, "gripper_left_base_link"),
    ("prismatic2", 2, 2, "end_effector"),
])
def test_load_robot(name, nv, nu, frame):
    robot = gaussqp.load_robot(name)
    assert (robot.nv, robot.nu) == (nv, nu)
    assert robot.end_effector == frame
    robot.frame_id(frame)
    assert robot.q_rest.shape == (robot.nq,)


def test_panda_fingers_locked_and_reference_posture():
    robot = gaussqp.load_robot("panda")
    assert robot.nq == 7 and "panda_finger_joint1" not in list(robot.model.names)
    np.testing.assert_allclose(robot.q_rest, [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])
    np.testing.assert_allclose(robot.u_max, [87, 87, 87, 87, 12, 12, 12])


def test_load_by_urdf_path():
    path = gaussqp.robot.shipped_robot_path("prismatic2")
    robot = gaussqp.load_robot(str(path))
    assert robot.nv == 2


def test_example1_mass_matrix_is_the_papers():
    """M = diag(m1, 0) + m2·1 with m1 = 2, m2 = 1; F = 0 (horizontal)."""
    robot = gaussqp.load_robot("prismatic2")
    state = robot.update(np.array([0.3, -0.1]), np.array([0.2, 0.5]))
    np.testing.assert_allclose(state.M, [[3.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(state.h, 0.0, atol=1e-12)


def test_update_matches_pinocchio(panda, rng):
    q, v = random_state(panda, rng)
    state = panda.update(q, v)
    data = panda.model.createData()
    M = pin.crba(panda.model, data, q)
    np.testing.assert_allclose(state.M, np.triu(M) + np.triu(M, 1).T, atol=1e-12)
    assert np.array_equal(state.M, state.M.T)
    np.testing.assert_allclose(state.h, pin.nonLinearEffects(panda.model, data, q, v), atol=1e-12)
    fid = panda.frame_id("panda_hand")
    pin.computeJointJacobiansTimeVariation(panda.model, data, q, v)
    pin.updateFramePlacements(panda.model, data)
    J = pin.getFrameJacobian(panda.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    Jdot = pin.getFrameJacobianTimeVariation(panda.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(panda.frame_jacobian(fid), J, atol=1e-12)
    np.testing.assert_allclose(panda.frame_drift(fid)[:3], (Jdot @ v)[:3], atol=1e-10)


def test_drift_matches_finite_differences(panda, rng):
    """J̇q̇ of the hand point equals d²x/dt² along q(t) = q + v t (q̈ = 0)."""
    q, v = random_state(panda, rng)
    fid = panda.frame_id("panda_hand")
    panda.update(q, v)
    drift = panda.frame_drift(fid)[:3].copy()
    data = panda.model.createData()

    def x(s):
        pin.framesForwardKinematics(panda.model, data, q + s * v)
        return data.oMf[fid].translation.copy()

    h = 1e-4
    np.testing.assert_allclose((x(h) - 2 * x(0) + x(-h)) / h**2, drift, rtol=1e-4, atol=1e-5)


def test_armature_adds_to_mass_matrix_diagonal(rng):
    bare, geared = gaussqp.load_robot("panda"), gaussqp.load_robot("panda", armature=0.1)
    q = bare.q_rest
    diff = geared.update(q, np.zeros(7)).M - bare.update(q, np.zeros(7)).M
    np.testing.assert_allclose(diff, 0.1 * np.eye(7), atol=1e-12)


def test_perturbed_is_reproducible_and_changes_inertia_only(panda):
    a = panda.perturbed(seed=3, mass=0.2, com=0.01, inertia=0.2)
    b = panda.perturbed(seed=3, mass=0.2, com=0.01, inertia=0.2)
    c = panda.perturbed(seed=4, mass=0.2, com=0.01, inertia=0.2)
    masses = lambda r: np.array([i.mass for i in r.model.inertias[1:]])  # noqa: E731
    np.testing.assert_array_equal(masses(a), masses(b))
    assert not np.allclose(masses(a), masses(c))
    ratio = masses(a) / masses(panda)
    assert np.all(np.abs(ratio - 1) <= 0.2) and np.any(np.abs(ratio - 1) > 0.01)
    np.testing.assert_array_equal(a.model.armature, panda.model.armature)
    assert gaussqp.sim.same_kinematics(a, panda)
    q = panda.q_rest
    assert not np.allclose(a.update(q, np.zeros(7)).M, panda.update(q, np.zeros(7)).M)

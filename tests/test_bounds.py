"""Every two-sided bound on both of its sides, and every friction cone at its μ: a point just
inside is accepted and one just outside refused (the kind of one-character bug — a side written
wrong, a μ halved — that a test of "it ran" misses)."""

import numpy as np
import pytest

from gaussqp import load_robot
from gaussqp import qp as qpmod
from gaussqp.constraints import JointLimits, TorqueBounds
from gaussqp.contacts import PointContact, SoleContact, SurfaceContact

IN, OUT = 1.0 - 1e-6, 1.0 + 1e-6


def _ok(rows, qdd=None, u=None, f=None):
    return qpmod.satisfies([rows], qdd, u, f)


def test_torque_bounds_both_sides():
    robot = load_robot("panda")
    lo, hi = -np.linspace(10, 16, 7), np.linspace(20, 26, 7)
    bounds = TorqueBounds(lo, hi)
    bounds.bind(robot)
    rows = bounds.rows(robot.update(robot.q_rest))
    for j in range(7):
        for limit in (lo[j], hi[j]):
            u = np.zeros(7)
            u[j] = IN * limit
            assert _ok(rows, u=u)
            u[j] = OUT * limit
            assert not _ok(rows, u=u)


def test_joint_limits_both_sides():
    """At a limit, at rest: no acceleration further out (bound 0 on that side), free inwards;
    the velocity limit caps the acceleration at (v_max − q̇)/h on each side."""
    robot = load_robot("panda")
    lim = JointLimits(horizon=0.1)
    lim.bind(robot)
    m = robot.model
    for side in ("upper", "lower"):
        q = robot.q_rest.copy()
        q[0] = m.upperPositionLimit[0] if side == "upper" else m.lowerPositionLimit[0]
        rows = lim.rows(robot.update(q, np.zeros(7)))
        outward = 1.0 if side == "upper" else -1.0
        qdd = np.zeros(7)
        qdd[0] = outward * 1e-3
        assert not _ok(rows, qdd=qdd)
        qdd[0] = -outward * 1.0
        assert _ok(rows, qdd=qdd)
    v = np.zeros(7)
    v[3] = 0.5 * m.velocityLimit[3]
    rows = lim.rows(robot.update(robot.q_rest, v))
    cap = (m.velocityLimit[3] - v[3]) / 0.1
    for sign, bound in ((1.0, cap), (-1.0, (m.velocityLimit[3] + v[3]) / 0.1)):
        qdd = np.zeros(7)
        qdd[3] = sign * IN * bound
        assert _ok(rows, qdd=qdd)
        qdd[3] = sign * OUT * bound
        assert not _ok(rows, qdd=qdd)


def _pyramid_cases(mu, fn):
    """Forces at ``|f_t| = μ f_n`` (×IN inside, ×OUT outside) along ±t1, ±t2, in contact axes."""
    for k in (0, 1):
        for sign in (1.0, -1.0):
            for scale, inside in ((IN, True), (OUT, False)):
                f = np.array([0.0, 0.0, fn])
                f[k] = sign * scale * mu * fn
                yield f, inside


@pytest.mark.parametrize("mu", [0.3, 0.7])
def test_point_contact_pyramid_at_its_mu_and_normal_bounds(mu):
    contact = PointContact("panda_hand", mu=mu, f_min=2.0, f_max=50.0)
    rows = contact.force_rows(0, 3)
    for f, inside in _pyramid_cases(mu, 10.0):
        assert _ok(rows, f=f) == inside, (f, inside)
    for fn, inside in ((IN * 2.0, False), (OUT * 2.0, True), (IN * 50.0, True), (OUT * 50.0, False)):
        assert _ok(rows, f=np.array([0.0, 0.0, fn])) == inside
    half = contact.force_rows(0, 3, activity=0.5)  # a contact being made or broken: bounds scaled
    assert _ok(half, f=np.array([0.0, 0.0, IN * 25.0])) and not _ok(half, f=np.array([0.0, 0.0, OUT * 25.0]))


@pytest.mark.parametrize("mu", [0.3, 0.7])
def test_sole_contact_cone_at_its_mu_cop_and_normal_bounds(mu):
    """The wrench cone's friction faces at μ, its centre-of-pressure faces at the sole's edges."""
    sole = SoleContact("left_sole_link", size=(0.2, 0.1), mu=mu, f_min=5.0, f_max=1000.0)
    rows = sole.force_rows(0, 6)
    for f, inside in _pyramid_cases(mu, 100.0):
        assert _ok(rows, f=np.concatenate([f, np.zeros(3)])) == inside, (f, inside)
    for axis, half_side in ((0, 0.05), (1, 0.1)):  # moment about x moves the CoP along y (half width)…
        for sign in (1.0, -1.0):
            for scale, inside in ((IN, True), (OUT, False)):
                w = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
                w[3 + axis] = sign * scale * half_side * 100.0
                assert _ok(rows, f=w) == inside, (axis, sign, scale)
    for fn, inside in ((IN * 5.0, False), (OUT * 5.0, True), (IN * 1000.0, True), (OUT * 1000.0, False)):
        assert _ok(rows, f=np.array([0.0, 0.0, fn, 0.0, 0.0, 0.0])) == inside


@pytest.mark.parametrize("mu", [0.2, 0.6])
def test_surface_contact_pyramid_at_its_mu_and_min_force(mu):
    contact = SurfaceContact("panda_hand", [0.0, 0.0, 1.0], sliding=False, mu=mu, min_normal_force=3.0)
    rows = contact.force_rows(0, 3)
    axes = np.column_stack([*contact.tangents, contact.normal])  # contact axes → world
    for f, inside in _pyramid_cases(mu, 10.0):
        assert _ok(rows, f=axes @ f) == inside, (f, inside)
    assert not _ok(rows, f=IN * 3.0 * contact.normal) and _ok(rows, f=OUT * 3.0 * contact.normal)

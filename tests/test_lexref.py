"""Checks of the independent lexicographic reference (tests/lexref.py) against answers known by hand or by another method."""

import numpy as np
import pytest
from lexref import KEEP_TOL, level_costs, lexicographic
from scipy.optimize import lsq_linear

INF = np.inf


def nested_nullspace(n, levels, rtol=1e-10):
    """Equality-only lexicographic least squares, min-norm tie-break: z_k = z_{k-1} + N (C N)^+ (e - C z_{k-1})."""
    z = np.zeros(n)
    N = np.eye(n)
    for lev in levels:
        C, e = lev["C"], lev["e"]
        if N.shape[1] == 0:
            break
        A = C @ N
        z = z + N @ np.linalg.lstsq(A, e - C @ z, rcond=rtol)[0]
        _, s, Vt = np.linalg.svd(A, full_matrices=True)
        rank = int(np.sum(s > rtol * max(1.0, s[0] if s.size else 0.0)))
        N = N @ Vt[rank:].T
    return z


def random_hierarchy(rng):
    n = int(rng.integers(3, 10))
    nlev = int(rng.integers(1, 5))
    levels = []
    for _ in range(nlev):
        r = int(rng.integers(1, n))
        C = rng.standard_normal((r, n))
        if r >= 2 and rng.random() < 0.5:  # rank-deficient level: a duplicated, scaled row (generally inconsistent)
            i, j = rng.choice(r, 2, replace=False)
            C[i] = rng.uniform(-3.0, 3.0) * C[j]
        levels.append({"C": C, "e": rng.standard_normal(r)})
    return n, levels


@pytest.mark.parametrize("seed", range(12))
def test_equality_hierarchies_match_nested_nullspace(seed):
    rng = np.random.default_rng(seed)
    n, levels = random_hierarchy(rng)
    z_ref = nested_nullspace(n, levels)
    c_ref = level_costs(z_ref, levels)
    z, costs = lexicographic(n, None, None, None, None, None, levels)
    np.testing.assert_allclose(costs, c_ref, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(level_costs(z, levels), c_ref, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(z, z_ref, rtol=0, atol=1e-6 * (1.0 + np.linalg.norm(z_ref)))


@pytest.mark.parametrize("seed", range(4))
def test_hard_equalities_act_as_a_top_level(seed):
    rng = np.random.default_rng(100 + seed)
    n, levels = random_hierarchy(rng)
    E = rng.standard_normal((1, n))
    e = rng.standard_normal(1)
    z_ref = nested_nullspace(n, [{"C": E, "e": e}, *levels])
    z, costs = lexicographic(n, E, e, None, None, None, levels)
    np.testing.assert_allclose(E @ z, e, atol=1e-8)
    np.testing.assert_allclose(costs, level_costs(z_ref, levels), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(z, z_ref, atol=1e-6 * (1.0 + np.linalg.norm(z_ref)))


def test_daqp_toy():
    """DAQP's published example: x0 + x1 = 1 ; x0 = 2 ; x1 = 2 (conflicting) -> x = (2, -1)."""
    levels = [{"C": np.array([[1.0, 1.0]]), "e": np.array([1.0])},
              {"C": np.array([[1.0, 0.0]]), "e": np.array([2.0])},
              {"C": np.array([[0.0, 1.0]]), "e": np.array([2.0])}]
    z, costs = lexicographic(2, None, None, None, None, None, levels)
    np.testing.assert_allclose(z, [2.0, -1.0], atol=1e-7)
    np.testing.assert_allclose(costs, [0.0, 0.0, 9.0], rtol=1e-7, atol=1e-9)


def test_box_by_hand():
    """0 <= z0, z1 <= 1 hard; level 0: z0 = 2 -> z0 = 1 (cost 1); level 1: z0 + z1 = 3 -> z1 = 1 (cost 1).

    Level 2 (z2 = 4) then pins the last free direction (cost 0); level 3 (z1 = 5) can no longer move z (cost 16).
    The kept level-0 slab sits on the active bound z0 <= 1: the rounding case the slabs are there for.
    """
    levels = [{"C": np.array([[1.0, 0.0, 0.0]]), "e": np.array([2.0])},
              {"C": np.array([[1.0, 1.0, 0.0]]), "e": np.array([3.0])}]
    G = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    z, costs = lexicographic(3, None, None, G, [0.0, 0.0], [1.0, 1.0], levels)
    np.testing.assert_allclose(z, [1.0, 1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(costs, [1.0, 1.0], rtol=1e-7)
    levels += [{"C": np.array([[0.0, 0.0, 1.0]]), "e": np.array([4.0])},
               {"C": np.array([[0.0, 1.0, 0.0]]), "e": np.array([5.0])}]
    z, costs = lexicographic(3, None, None, G, [0.0, 0.0], [1.0, 1.0], levels)
    np.testing.assert_allclose(z, [1.0, 1.0, 4.0], atol=1e-7)
    np.testing.assert_allclose(costs, [1.0, 1.0, 0.0, 16.0], rtol=1e-7, atol=1e-9)
    assert np.all(G @ z <= 1.0 + 1e-9)


def test_level_inequality_kept_below():
    """Level 0 asks z0 <= 1 (met, cost 0); level 1 asks z0 = 3: it may only reach the kept bound z0 = 1."""
    levels = [{"C": np.zeros((0, 2)), "e": np.zeros(0), "G": np.array([[1.0, 0.0]]), "lo": [-INF], "hi": [1.0]},
              {"C": np.array([[1.0, 0.0]]), "e": np.array([3.0])}]
    z, costs = lexicographic(2, None, None, None, None, None, levels)
    np.testing.assert_allclose(z, [1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(costs, [0.0, 4.0], rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("scale", [1.0, 10.0, 0.1])
def test_violation_row_norm_normalisation(scale):
    """One level: z0 ~ 0, z1 ~ 0 and z0 + z1 >= 2 (resp. <= -2).

    With the violation in row-norm units the cost is 2 t^2 + (2 - 2t)^2 / 2 on z = (t, t): t = 1/2, cost 1,
    whatever the scale of the inequality row (unnormalised, scale 10 would give t = 100/101).
    """
    C = np.eye(2)
    g = scale * np.array([[1.0, 1.0]])
    lev = {"C": C, "e": np.zeros(2), "G": g, "lo": [2.0 * scale], "hi": [INF]}
    z, costs = lexicographic(2, None, None, None, None, None, [lev])
    np.testing.assert_allclose(z, [0.5, 0.5], atol=1e-7)
    np.testing.assert_allclose(costs, [1.0], rtol=1e-7)
    lev = {"C": C, "e": np.zeros(2), "G": g, "lo": [-INF], "hi": [-2.0 * scale]}
    z, costs = lexicographic(2, None, None, None, None, None, [lev])
    np.testing.assert_allclose(z, [-0.5, -0.5], atol=1e-7)
    np.testing.assert_allclose(costs, [1.0], rtol=1e-7)


def test_single_axis_normalisation():
    """z0 ~ 0 and z0 >= 1 as the row 10 z0 >= 10: normalised cost z0^2 + (1 - z0)^2 -> z0 = 1/2 (not 100/101)."""
    lev = {"C": np.array([[1.0]]), "e": np.array([0.0]), "G": np.array([[10.0]]), "lo": [10.0]}
    z, costs = lexicographic(1, None, None, None, None, None, [lev])
    np.testing.assert_allclose(z, [0.5], atol=1e-7)
    np.testing.assert_allclose(costs, [0.5], rtol=1e-7)
    assert level_costs([0.0], [lev]) == pytest.approx([1.0])


@pytest.mark.parametrize("seed", range(4))
def test_bounded_least_squares_matches_bvls(seed):
    """One full-column-rank level under hard box bounds: scipy's BVLS (an exact active-set method) is the answer."""
    rng = np.random.default_rng(200 + seed)
    n = 5
    C = rng.standard_normal((8, n))
    e = 3.0 * rng.standard_normal(8)
    lb, ub = -0.5 * np.ones(n), 0.5 * np.ones(n)
    ref = lsq_linear(C, e, bounds=(lb, ub), method="bvls", tol=1e-14)
    z, costs = lexicographic(n, None, None, np.eye(n), lb, ub, [{"C": C, "e": e}])
    np.testing.assert_allclose(z, ref.x, atol=1e-7)
    np.testing.assert_allclose(costs, [2.0 * ref.cost], rtol=1e-8)


def test_infeasible_hard_rows_raise():
    G = np.array([[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(RuntimeError, match="level 0"):
        lexicographic(2, None, None, G, [1.0, -INF], [INF, 0.0], [{"C": np.eye(2), "e": np.zeros(2)}])


def test_keep_tol_constant():
    assert KEEP_TOL == 1e-9

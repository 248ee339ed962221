"""Checks of the independent lexicographic reference (tests/lexref.py) against answers known by hand or by another method."""

import lexref
import numpy as np
import pytest
from lexref import KEEP_TOL, check_levels, level_costs, lexicographic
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


# ---------------------------------------------------------------------------------------------------------------
# check_levels: per-level upper bounds attained by exactly feasible points
# ---------------------------------------------------------------------------------------------------------------


def boxed_hierarchy(seed):
    """random_hierarchy under a hard box half as wide as its unconstrained answer (so it binds), with an inequality
    level (1-3 random rows, one- or two-sided, with 0 or 1 equality row) inserted at a random place half the time."""
    rng = np.random.default_rng(seed)
    n, levels = random_hierarchy(rng)
    if rng.random() < 0.5:
        m = int(rng.integers(1, 4))
        lo = rng.standard_normal(m) + 1.0
        hi = np.where(rng.random(m) < 0.5, INF, lo + rng.uniform(0.1, 1.0, m))
        r = int(rng.integers(0, 2))
        lev = {"C": rng.standard_normal((r, n)), "e": rng.standard_normal(r), "G": rng.standard_normal((m, n)),
               "lo": lo, "hi": hi}
        levels.insert(int(rng.integers(0, len(levels) + 1)), lev)
    z_free = nested_nullspace(n, [lev for lev in levels if lev["C"].shape[0]])
    b = 0.5 * max(float(np.max(np.abs(z_free))), 0.1)
    return n, levels, np.eye(n), -b * np.ones(n), b * np.ones(n)


def assert_points_feasible(z, G, lo, hi, levels, rtol=1e-12):
    """Every point check_levels reported satisfies the rows it was asked to, at the candidate's values."""
    for k, info in enumerate(lexref.last_check_info):
        zp = info["z"]
        g, g0 = G @ zp, G @ z
        assert np.all(g <= np.maximum(hi, g0) + rtol * (1.0 + np.abs(hi))), k
        assert np.all(g >= np.minimum(lo, g0) - rtol * (1.0 + np.abs(lo))), k
        for lev in levels[:k]:
            C = lev["C"]
            assert np.all(np.abs(C @ (zp - z)) <= rtol * (1.0 + np.abs(C) @ np.abs(z))), k
            if "G" in lev:
                Gj, lj = lev["G"], np.asarray(lev["lo"], dtype=float)
                hj = np.asarray(lev.get("hi", np.full(lj.size, INF)), dtype=float)
                v = np.maximum(0.0, np.maximum(Gj @ z - hj, lj - Gj @ z))
                vp = np.maximum(0.0, np.maximum(Gj @ zp - hj, lj - Gj @ zp))
                assert np.all(vp <= v + rtol * (1.0 + np.abs(Gj) @ np.abs(zp))), k
        assert info["drift"] <= 1e-13


def test_check_levels_confirms_the_reference_on_binding_boxes():
    """lexicographic()'s answer passed to check_levels: the checker's exactly feasible points match it level by level
    (to ~1e-6: the reference's own slabs and ~1e-10 box violations move lower levels by up to ~1e-7 relative), are
    never worse than the candidate, and quadprog answered (not a fallback) almost everywhere."""
    statuses, scaled, cases = [], 0, 0
    for seed in range(80):
        n, levels, G, lo, hi = boxed_hierarchy(seed)
        z, _ = lexicographic(n, None, None, G, lo, hi, levels)
        f = level_costs(z, levels)
        best = check_levels(z, n, None, None, G, lo, hi, levels)
        cases += any("G" in lev for lev in levels)
        for k in range(len(levels)):
            msg = f"seed {seed} level {k}: f {f[k]!r} best {best[k]!r} ({lexref.last_check[k]})"
            assert abs(best[k] - f[k]) <= 1e-6 * (1.0 + f[k]), msg
            assert best[k] <= f[k] + 1e-9 * (1.0 + f[k]), msg
            assert best[k] == level_costs(lexref.last_check_info[k]["z"], [levels[k]])[0], msg
            scaled += lexref.last_check_info[k]["t"] < 1.0
        assert_points_feasible(z, G, lo, hi, levels)
        statuses += lexref.last_check
    assert cases >= 20  # an inequality level in a good share of the hierarchies
    real = [s for s in statuses if s != "trivial"]
    assert len(real) >= 150
    assert real.count("solved") >= 0.95 * len(real), statuses
    assert real.count("fallback") <= 0.02 * len(real), statuses
    assert scaled <= 0.05 * len(real)


def test_check_levels_is_tight_on_exactly_feasible_optimal_candidates():
    """Candidates that are exactly feasible and optimal (BVLS under a box; the nested null-space answer without
    inequalities): the checker reproduces their costs to rounding."""
    for seed in range(4):
        rng = np.random.default_rng(200 + seed)
        n = 5
        C, e = rng.standard_normal((8, n)), 3.0 * rng.standard_normal(8)
        lb, ub = -0.5 * np.ones(n), 0.5 * np.ones(n)
        z = lsq_linear(C, e, bounds=(lb, ub), method="bvls", tol=1e-14).x
        levels = [{"C": C, "e": e}]
        best = check_levels(z, n, None, None, np.eye(n), lb, ub, levels)
        f = level_costs(z, levels)
        assert lexref.last_check == ["solved"]
        assert lexref.last_check_info[0]["widened"] == 0.0
        assert best[0] == pytest.approx(f[0], rel=1e-12)
    for seed in range(6):
        n, levels = random_hierarchy(np.random.default_rng(seed))
        z = nested_nullspace(n, levels)
        best = check_levels(z, n, None, None, None, None, None, levels)
        np.testing.assert_allclose(best, level_costs(z, levels), rtol=1e-10, atol=1e-12)


def _move_within_optimal_face(z, k, G, lo, hi, levels):
    """z moved along a direction that keeps every level above k and every active hard row exactly, chosen to
    change C_k z the most, as far as the inactive hard rows allow (half way); returns the moved point or None."""
    n = z.size
    g = G @ z
    act = (np.abs(g - hi) <= 1e-7 * (1.0 + np.abs(hi))) | (np.abs(g - lo) <= 1e-7 * (1.0 + np.abs(lo)))
    rows = [G[act]] + [lev["C"] for lev in levels[:k]]
    for lev in levels[:k]:
        if "G" in lev:
            rows.append(lev["G"])  # keep the upper inequality rows (and their violations) where they are
    M = np.vstack(rows)
    _, s, Vt = np.linalg.svd(M) if M.shape[0] else (None, np.zeros(0), np.eye(n))
    N = Vt[int(np.sum(s > 1e-10 * max(s[0], 1.0))) if s.size else 0:].T
    if N.shape[1] == 0 or levels[k]["C"].shape[0] == 0:
        return None
    _, sk, Vk = np.linalg.svd(levels[k]["C"] @ N)
    if sk[0] < 0.1:
        return None
    d = N @ Vk[0]
    gd = G[~act] @ d
    room = np.where(gd > 0, (hi[~act] - g[~act]) / np.where(gd > 0, gd, 1.0),
                    np.where(gd < 0, (lo[~act] - g[~act]) / np.where(gd < 0, gd, 1.0), INF))
    alpha = 0.5 * min(float(np.min(room, initial=INF)), 1.0)
    return z + alpha * d


def test_check_levels_catches_a_suboptimal_candidate():
    """An optimal answer moved inside the optimal face of the levels above (so still feasible, every level above
    unchanged) but worse at a level k >= 1: the checker's bound at k recovers (about) the optimum, far below the
    candidate, while the levels above stay confirmed."""
    caught, below_inequality = 0, 0
    for seed in range(60):
        n, levels, G, lo, hi = boxed_hierarchy(seed)
        z, _ = lexicographic(n, None, None, G, lo, hi, levels)
        f = level_costs(z, levels)
        for k in reversed(range(1, len(levels))):  # the lowest level that can be spoiled: most levels held above it
            z_bad = _move_within_optimal_face(z, k, G, lo, hi, levels)
            if z_bad is None:
                continue
            f_bad = level_costs(z_bad, levels)
            worse = f_bad[k] - f[k]
            if worse <= 1e-3 * (1.0 + f[k]):
                continue
            best = check_levels(z_bad, n, None, None, G, lo, hi, levels)
            assert lexref.last_check[k] in ("solved", "retried"), (seed, k, lexref.last_check)
            assert best[k] <= f[k] + 1e-6 * (1.0 + f[k]), (seed, k, f[k], f_bad[k], best[k])
            assert best[k] < f_bad[k] - 0.5 * worse
            np.testing.assert_allclose(best[:k], f_bad[:k], rtol=1e-6, atol=1e-9)  # the levels above: confirmed
            assert_points_feasible(z_bad, G, lo, hi, levels)
            caught += 1
            below_inequality += any("G" in lev for lev in levels[:k])
            break
    assert caught >= 15
    assert below_inequality >= 2


def test_check_levels_box_by_hand():
    """0 <= z0, z1 <= 1 hard; level 0: z0 = 2; level 1: z0 + z1 = 3.  Optimum (1, 1, *): costs 1, 1.

    * (1, 1, 0): confirmed, best = (1, 1).
    * (1, 1/2, 0): level 0 optimal; level 1 (z0 held at 1) reaches z1 = 1: best = (1, 1) < f = (1, 9/4).
    * (1/2, 1/2, 3): level 0 can reach z0 = 1 (best 1 < 9/4); level 1 with z0 held at 1/2: z1 = 1, best 9/4 < 4.
    And with level 0 an inequality z0 + z1 >= 3 (best violation at the corner: (1/sqrt 2)^2 = 1/2), level 1
    z0 - z1 = 1: the candidate (1, 1/2, 0) violates level 0 by 3/2 (normalised cost 9/8), so level 1 is checked with
    z0 + z1 >= 3/2 and its own optimum there, (1, 1/2), is confirmed (1/4); the corner (1, 1, 0) is a degenerate
    vertex (three active rows in two coordinates) where level 1 can only stay (cost 1).
    """
    G = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    lo, hi = [0.0, 0.0], [1.0, 1.0]
    levels = [{"C": np.array([[1.0, 0.0, 0.0]]), "e": np.array([2.0])},
              {"C": np.array([[1.0, 1.0, 0.0]]), "e": np.array([3.0])}]
    cases = [([1.0, 1.0, 0.0], [1.0, 1.0], [1.0, 1.0]),
             ([1.0, 0.5, 0.0], [1.0, 2.25], [1.0, 1.0]),
             ([0.5, 0.5, 3.0], [2.25, 4.0], [1.0, 2.25])]
    for z, f, best in cases:
        assert level_costs(z, levels) == pytest.approx(f, rel=1e-15)
        assert check_levels(z, 3, None, None, G, lo, hi, levels) == pytest.approx(best, rel=1e-14, abs=1e-14)
        assert lexref.last_check == ["solved", "solved"]
    np.testing.assert_array_equal(lexref.last_check_info[1]["z"], [0.5, 1.0, 3.0])
    assert np.all(G @ lexref.last_check_info[0]["z"] <= 1.0)
    ineq = [{"C": np.zeros((0, 3)), "G": np.array([[1.0, 1.0, 0.0]]), "lo": [3.0]},
            {"C": np.array([[1.0, -1.0, 0.0]]), "e": [1.0]}]
    assert level_costs([1.0, 0.5, 0.0], ineq) == pytest.approx([1.125, 0.25], rel=1e-15)
    assert check_levels([1.0, 0.5, 0.0], 3, None, None, G, lo, hi, ineq) == pytest.approx([0.5, 0.25], rel=1e-14)
    assert check_levels([1.0, 1.0, 0.0], 3, None, None, G, lo, hi, ineq) == pytest.approx([0.5, 1.0], rel=1e-14)
    assert check_levels([0.5, 0.5, 0.0], 3, None, None, G, lo, hi, ineq) == pytest.approx([0.5, 0.0], rel=1e-14, abs=1e-14)


def test_check_levels_widens_to_an_infeasible_candidate():
    """A candidate outside a hard row: the row is widened to it (and that is reported), the checker still answers."""
    G = np.array([[1.0, 0.0]])
    levels = [{"C": np.eye(2), "e": np.array([3.0, 3.0])}]
    best = check_levels([1.0 + 1e-6, 0.0], 2, None, None, G, [0.0], [1.0], levels)
    assert lexref.last_check_info[0]["widened"] == pytest.approx(0.5e-6)
    assert best[0] == pytest.approx((2.0 - 1e-6) ** 2)  # z = (1 + 1e-6, 3): the widened bound, z1 free
    assert lexref.last_check == ["solved"]


def test_check_levels_retry_and_fallback(monkeypatch):
    """quadprog failing once: the retry (rows active at the candidate relaxed) answers; failing always: best is f
    at the candidate, a valid bound, and the checker does not raise."""
    G = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    levels = [{"C": np.array([[1.0, 0.0, 0.0]]), "e": np.array([2.0])},
              {"C": np.array([[1.0, 1.0, 0.0]]), "e": np.array([3.0])}]
    solve_qp, calls = lexref.quadprog.solve_qp, []

    def flaky(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise ValueError("constraints are inconsistent, no solution")
        return solve_qp(*args, **kwargs)

    monkeypatch.setattr(lexref.quadprog, "solve_qp", flaky)
    assert check_levels([1.0, 0.5, 0.0], 3, None, None, G, [0.0, 0.0], [1.0, 1.0], levels) == pytest.approx([1.0, 1.0])
    assert lexref.last_check == ["retried", "solved"]

    def broken(*args, **kwargs):
        raise ValueError("constraints are inconsistent, no solution")

    monkeypatch.setattr(lexref.quadprog, "solve_qp", broken)
    assert check_levels([1.0, 0.5, 0.0], 3, None, None, G, [0.0, 0.0], [1.0, 1.0], levels) == [1.0, 2.25]
    assert lexref.last_check == ["fallback", "fallback"]
    assert [info["t"] for info in lexref.last_check_info] == [1.0, 1.0]

"""Approach comparison for docs/performance.md (issue 9): the same restructured tick with its
arithmetic (Cholesky and solves, the pseudo-inverse, Theorem 3, the attractor, the figure eight,
the inertia-shaped PD, the RK4 sums) compiled by numba — the library as shipped — or written
as numpy / eigenpy calls (the "Python restructure" alternative). The numpy versions below live
only in this script; the library has one implementation of each, in ``gaussqp/kernels.py``.

Run: ``python docs/results/approaches.py`` (writes docs/results/approaches.json). States from a
closed-loop figure-eight run; for each state the three stages (numba tick, numpy tick, Pinocchio
floor) run one after the other, so that machine noise hits them alike.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import eigenpy
import numpy as np

from gaussqp import kernels
from gaussqp.apps.bench import _floor, _spread_states
from gaussqp.apps.evaluation import ARMATURE, HAND, METRICS, figure_eight_controller, hand_path, run_figure_eight
from gaussqp.robot import load_robot

OPTS = int(eigenpy.DecompositionOptions.ComputeThinU) | int(eigenpy.DecompositionOptions.ComputeThinV)


def np_cholesky(a):
    """Eigen's LLT object stands in for the factor (``SPDSolver`` stores what this returns)."""
    llt = eigenpy.LLT(a)
    return llt, (0 if llt.info() == eigenpy.ComputationInfo.Success else 1)


def np_cho_solve(llt, rhs):
    return llt.solve(rhs).reshape(rhs.shape)


def factor(L):
    """``SPDSolver.lower()`` hands back the stored object: the LLT's lower factor for M⁻¹."""
    return L.matrixL() if hasattr(L, "matrixL") else L


def np_pinv(a, rhs, rcond, scale):
    svd = eigenpy.ColPivHhJacobiSVD(a, OPTS)
    top = float(svd.singularValues()[0])
    if scale >= 0 and top <= rcond * scale:
        return np.zeros((a.shape[1], rhs.shape[1])), 0, 0
    svd.setThreshold(max(rcond, rcond * scale / top) if scale >= 0 else rcond)
    return svd.solve(rhs).reshape(a.shape[1], rhs.shape[1]), svd.rank(), 0


def np_theorem3(r, F, A, b, L, u1, D, rcond):
    L = factor(L)
    amt = np_cho_solve(r, A.T)
    res = b - amt.T @ (F + u1)
    B = amt.T @ L if L.size else amt.T
    scale = np.sqrt(np.sum(amt * amt) * (np.sum(L * L) if L.size else F.size))
    z, rank, _ = np_pinv(B, res.reshape(-1, 1), rcond, scale)
    z = z[:, 0]
    u = u1 + (L @ z if L.size else z)
    qdd = np_cho_solve(r, u + F)
    err = B @ z - res
    return u, qdd, err, float(np.sqrt(err @ err)), rank, 0


NUMPY = {
    "cholesky": np_cholesky, "cho_solve": np_cho_solve, "cho_solve_vector": np_cho_solve, "pinv_solve": np_pinv,
    "theorem3": np_theorem3,
    "attractor": lambda acc, vel, e, Kp, Kd, xd, drift: acc + Kd @ (vel - xd) + Kp @ e - drift,
    "figure_eight": lambda t, w, c, basis: np.array(
        [[np.sin(2 * w * t), np.sin(w * t)], [2 * w * np.cos(2 * w * t), w * np.cos(w * t)],
         [-4 * w * w * np.sin(2 * w * t), -w * w * np.sin(w * t)]]) @ basis + np.array([c, 0 * c, 0 * c]),
    "inertia_pd": lambda M, e, v, kp, kd: M @ (kp * e - kd * v),
    "rk4_combine": lambda h, v1, v2, v3, v4, a1, a2, a3, a4: (h / 6 * (v1 + 2 * v2 + 2 * v3 + v4),
                                                              v1 + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)),
}
NUMBA = {name: getattr(kernels, name) for name in NUMPY}


def use(impl: dict) -> None:
    for name, fn in impl.items():
        setattr(kernels, name, fn)


def main(n_states: int = 400, repeats: int = 5) -> list[dict]:
    robot = load_robot("panda", armature=ARMATURE)
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(HAND)
    path = hand_path(robot, 4.0)
    clock = time.perf_counter_ns
    rows = []
    for metric in METRICS:
        states = _spread_states(run_figure_eight(robot, robot, metric, 4.0, cycles=1.0), n_states)
        ctrl = figure_eight_controller(robot, metric, path)
        times = {"numba": [], "numpy": [], "floor": []}
        for _ in range(repeats):
            for q, v, t in states:
                for name, impl in (("numba", NUMBA), ("numpy", NUMPY)):
                    use(impl)
                    t0 = clock()
                    ctrl.compute(q, v, t)
                    times[name].append((clock() - t0) / 1e3)
                t0 = clock()
                _floor(model, data, q, v, (fid,))
                times["floor"].append((clock() - t0) / 1e3)
        use(NUMBA)
        med = {k: statistics.median(x) for k, x in times.items()}
        rows.append({"metric": metric, **{f"{k}_us_median": x for k, x in med.items()},
                     "numba_ratio": med["numba"] / med["floor"], "numpy_ratio": med["numpy"] / med["floor"]})
        print(f"{metric:5s} numba {med['numba']:6.1f} µs ({rows[-1]['numba_ratio']:.2f}×)   numpy "
              f"{med['numpy']:6.1f} µs ({rows[-1]['numpy_ratio']:.2f}×)   floor {med['floor']:5.1f} µs")
    Path(__file__).with_suffix(".json").write_text(json.dumps(rows, indent=1))
    return rows


if __name__ == "__main__":
    main()

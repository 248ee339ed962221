"""Hammer strict-priority Talos stacks (docs/design.md, "Hammered"): 300 hostile cases — random μ
(0.01–2), one or two feet, hand / torso / posture levels, joint limits, torque bounds hard or at a
level, states 0.01–3 rad off the posture at 0–100 rad/s, a NaN velocity, a configuration of the
wrong size. Every exception must be a GaussQPError; every answer finite, within the hard torque
bounds, every level certified. For each InfeasibleProblemError, Clarabel is asked whether the
hard rows alone are feasible (they are not, where the error is right).

    python docs/results/priorities_hostile.py
"""

import collections
import time

import clarabel
import numpy as np
import scipy.sparse as sp

import gaussqp
from gaussqp.constraints import JointLimits, TorqueBounds


def controller(talos, rng, kind):
    talos.update(talos.q_rest)
    c = talos.com().copy()
    feet = [gaussqp.SoleContact("left_sole_link", name="left", mu=float(rng.uniform(0.01, 2)))]
    if kind % 2:
        feet.append(gaussqp.SoleContact("right_sole_link", name="right", mu=float(rng.uniform(0.01, 2))))
    hand = (gaussqp.FramePoseTask("gripper_left_base_link", rng.normal(0, 1, 3), np.eye(3), kp=50, name="hand", priority=1)
            if kind % 3 == 0 else
            gaussqp.FramePositionTask("gripper_left_base_link", rng.normal(0, 1, 3), kp=50, name="hand", priority=1))
    tasks = [gaussqp.CoMTask(c + rng.normal(0, 0.2, 3), kp=float(rng.uniform(1, 1000)), priority=0), hand,
             gaussqp.OrientationTask("torso_2_link", None, kp=30, name="torso", priority=2),
             gaussqp.PostureTask(kp=10, priority=3)]
    bounds = TorqueBounds().at_level(1) if kind % 5 == 0 else TorqueBounds()
    constraints = [bounds] + ([JointLimits(horizon=0.05)] if kind % 4 == 0 else [])
    return gaussqp.Controller(talos, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                              contacts=feet, constraints=constraints, on_infeasible=["raise", "relax"][kind % 2])


def hard_rows_feasible(problem) -> str:
    G, lo, hi = problem.G, problem.lo, problem.hi
    up, down = np.isfinite(hi), np.isfinite(lo)
    A, b = np.vstack([G[up], -G[down]]), np.concatenate([hi[up], -lo[down]])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    n = G.shape[1]
    sol = clarabel.DefaultSolver(sp.csc_matrix(1e-9 * np.eye(n)), np.zeros(n), sp.csc_matrix(A), b,
                                 [clarabel.NonnegativeConeT(A.shape[0])], settings).solve()
    status = str(sol.status)
    if "Infeasible" in status or not status.endswith("Solved"):
        return "infeasible" if "Infeasible" in status else "unclear"
    g = G @ np.asarray(sol.x)
    margin = np.min(np.minimum(hi - g, g - lo) / (1.0 + np.abs(g + problem.G_offset)))
    return f"feasible (Clarabel's point {'inside by' if margin >= 0 else 'outside by'} {abs(margin):.0e} relative)"


def main(cases: int = 300) -> None:
    talos = gaussqp.load_robot("talos")
    rng = np.random.default_rng(7)
    outcome: collections.Counter = collections.Counter()
    slowest = 0.0
    for i in range(cases):
        ctrl = controller(talos, rng, i)
        q = talos.q_rest.copy()
        q[7:] += rng.normal(0, [0.01, 0.3, 1.0, 3.0][i % 4], talos.nv - 6)
        v = rng.normal(0, [0, 1, 10, 100][(i // 4) % 4], talos.nv)
        if i % 37 == 0:
            v[3] = np.nan
        if i % 41 == 0:
            q = q[:-1]
        t = float(rng.uniform(0, 10))
        start = time.perf_counter()
        try:
            cmd = ctrl.compute(q, v, t)
            assert np.all(np.isfinite(cmd.u))
            assert i % 5 == 0 or np.all(np.abs(cmd.u) <= talos.u_max * (1 + 1e-9) + 1e-9)  # (bounds at a level: soft)
            assert all(r.stationarity <= 1e-9 and r.status == "optimal" for r in cmd.levels)
            outcome["answered"] += 1
        except gaussqp.InfeasibleProblemError:
            outcome[f"InfeasibleProblemError, hard rows {hard_rows_feasible(ctrl.problem(q, v, t))}"] += 1
        except gaussqp.GaussQPError as exc:
            outcome[type(exc).__name__] += 1
        slowest = max(slowest, time.perf_counter() - start)
    for key, count in sorted(outcome.items()):
        print(f"{count:4d}  {key}")
    print(f"slowest tick {1e3 * slowest:.0f} ms")


if __name__ == "__main__":
    main()

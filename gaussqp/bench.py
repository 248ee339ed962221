"""Benchmarks (never timed unit tests): control-tick cost against the Pinocchio floor.

``tick``: for each metric, the figure-eight controller of the evaluation is timed on states
visited by a real closed-loop run; in the same loop, interleaved state by state, the Pinocchio
floor on the same states — ``computeAllTerms`` + ``updateFramePlacements`` + the hand's frame
Jacobian + ``J̇q̇`` (``forwardKinematics`` at zero acceleration and the classical acceleration)
— so that machine noise hits both alike. Reported: median and p90 µs, and their ratio; plus
the whole figure-eight simulation's real-time factor.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import pinocchio as pin

from .evaluation import ARMATURE, HAND, METRICS, figure_eight_controller, hand_path, run_figure_eight
from .robot import load_robot


def _percentile(xs: list[float], p: float) -> float:
    return float(np.percentile(np.asarray(xs), p))


def bench_tick(n_states: int = 400, repeats: int = 5, period: float = 4.0) -> list[dict]:
    """Rows ``{metric, tick_us_median, tick_us_p90, floor_us_median, floor_us_p90, ratio, sim_realtime_factor}``."""
    robot = load_robot("panda", armature=ARMATURE)
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(HAND)
    zero = np.zeros(model.nv)
    path = hand_path(robot, period)
    rows = []
    for metric in METRICS:
        run = run_figure_eight(robot, robot, metric, period, cycles=1.0)
        idx = np.linspace(0, len(run.t) - 1, n_states).astype(int)
        states = [(run.q[i].copy(), run.v[i].copy(), float(run.t[i])) for i in idx]
        ctrl = figure_eight_controller(robot, metric, path)
        tick, floor = [], []
        clock = time.perf_counter_ns
        for _ in range(repeats):
            for q, v, t in states:
                t0 = clock()
                ctrl.compute(q, v, t)
                t1 = clock()
                pin.computeAllTerms(model, data, q, v)
                pin.updateFramePlacements(model, data)
                pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                pin.forwardKinematics(model, data, q, v, zero)
                pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                t2 = clock()
                tick.append((t1 - t0) / 1e3)
                floor.append((t2 - t1) / 1e3)
        sim = run_figure_eight(robot, robot, metric, 8.0, cycles=1.0)
        tick_med, floor_med = statistics.median(tick), statistics.median(floor)
        rows.append({"metric": metric, "tick_us_median": tick_med, "tick_us_p90": _percentile(tick, 90),
                     "floor_us_median": floor_med, "floor_us_p90": _percentile(floor, 90),
                     "ratio": tick_med / floor_med, "sim_realtime_factor": sim.realtime_factor,
                     "samples": len(tick)})
    return rows


def format_tick(rows: list[dict]) -> str:
    head = f"{'metric':<7} {'tick µs (med/p90)':>18} {'floor µs (med/p90)':>19} {'ratio':>6} {'sim ×RT':>8}"
    lines = [head]
    for r in rows:
        lines.append(f"{r['metric']:<7} {r['tick_us_median']:>8.1f} / {r['tick_us_p90']:<7.1f} "
                     f"{r['floor_us_median']:>8.1f} / {r['floor_us_p90']:<8.1f} {r['ratio']:>6.2f} "
                     f"{r['sim_realtime_factor']:>8.1f}")
    return "\n".join(lines)

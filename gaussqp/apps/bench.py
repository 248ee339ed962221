"""Benchmarks (never timed unit tests): control-tick cost against the Pinocchio floor, and QP solvers.

``tick``: for each metric, the figure-eight controller of the evaluation is timed on states
visited by a real closed-loop run; in the same loop, interleaved state by state, the Pinocchio
floor on the same states — ``computeAllTerms`` + ``updateFramePlacements`` + the hand's frame
Jacobian + its ``J̇q̇`` (the classical acceleration ``computeAllTerms`` leaves at ``q̈ = 0``) —
so that machine noise hits both alike. The floor is the fewest Pinocchio calls that yield the
tick's quantities (``M``, ``C + G``, ``J``, ``J̇q̇``); it has no second kinematics pass.
Reported: median and p90 µs, and their ratio; plus
the whole figure-eight simulation's real-time factor.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..constraints import TorqueBounds
from ..controller import Controller
from ..errors import GaussQPError, ScenarioError
from ..joint_laws import GravityCompensation
from ..robot import Robot, load_robot
from ..sim import simulate
from ..tasks import FramePositionTask
from ..trajectories import Sinusoid
from .evaluation import ARMATURE, HAND, METRICS, figure_eight_controller, hand_path, run_figure_eight, start_on_path


def _percentile(xs: list[float], p: float) -> float:
    return float(np.percentile(np.asarray(xs), p))


def _spread_states(run, n_states: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """``n_states`` states ``(q, v, t)`` evenly spread over a closed-loop run."""
    idx = np.linspace(0, len(run.t) - 1, n_states).astype(int)
    return [(run.q[i].copy(), run.v[i].copy(), float(run.t[i])) for i in idx]


def _interleaved(states, repeats: int, stages) -> list[list[float]]:
    """µs of each stage (callables of ``(q, v, t)``), run one after the other on every state,
    ``repeats`` passes: machine noise hits every stage alike."""
    clock = time.perf_counter_ns
    times: list[list[float]] = [[] for _ in stages]
    for _ in range(repeats):
        for q, v, t in states:
            for stage, out in zip(stages, times):
                t0 = clock()
                stage(q, v, t)
                out.append((clock() - t0) / 1e3)
    return times


def _floor(model, data, q, v, frames) -> None:
    """The Pinocchio floor of a tick: ``computeAllTerms``, frame placements, each frame's Jacobian
    and classical acceleration at ``q̈ = 0`` (left in ``data`` by ``computeAllTerms``)."""
    pin.computeAllTerms(model, data, q, v)
    pin.updateFramePlacements(model, data)
    for fid in frames:
        pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    for fid in frames:
        pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)


def bench_tick(n_states: int = 400, repeats: int = 5, period: float = 4.0) -> list[dict]:
    """Rows ``{metric, tick_us_median, tick_us_p90, floor_us_median, floor_us_p90, ratio, sim_realtime_factor}``."""
    robot = load_robot("panda", armature=ARMATURE)
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(HAND)
    path = hand_path(robot, period)
    rows = []
    for metric in METRICS:
        run = run_figure_eight(robot, robot, metric, period, cycles=1.0)
        states = _spread_states(run, n_states)
        ctrl = figure_eight_controller(robot, metric, path)
        tick, floor = _interleaved(states, repeats, [ctrl.compute,
                                                     lambda q, v, t: _floor(model, data, q, v, (fid,))])
        sim = run_figure_eight(robot, robot, metric, 8.0, cycles=1.0)
        tick_med, floor_med = statistics.median(tick), statistics.median(floor)
        rows.append({"metric": metric, "tick_us_median": tick_med, "tick_us_p90": _percentile(tick, 90),
                     "floor_us_median": floor_med, "floor_us_p90": _percentile(floor, 90),
                     "ratio": tick_med / floor_med, "sim_realtime_factor": sim.realtime_factor,
                     "samples": len(tick)})
    return rows


def format_tick(rows: list[dict]) -> str:
    """The tick rows as an aligned text table (µs, ratios, real-time factors)."""
    head = f"{'metric':<7} {'tick µs (med/p90)':>18} {'floor µs (med/p90)':>19} {'ratio':>6} {'sim ×RT':>8}"
    lines = [head]
    for r in rows:
        lines.append(f"{r['metric']:<7} {r['tick_us_median']:>8.1f} / {r['tick_us_p90']:<7.1f} "
                     f"{r['floor_us_median']:>8.1f} / {r['floor_us_p90']:<8.1f} {r['ratio']:>6.2f} "
                     f"{r['sim_realtime_factor']:>8.1f}")
    return "\n".join(lines)


# -- solver comparison ---------------------------------------------------------------------------
PAYLOAD_KG, PAYLOAD_CYCLE_S = 10.0, 2.0
MUSCLE_START = np.array([0.3, 1.2])


@dataclass
class SolverProblem:
    """One benchmark problem: a controller factory by solver name, and the states to solve at."""

    name: str
    make: Callable[[str], Controller]
    states: list[tuple[np.ndarray, np.ndarray, float]]


def _states(ctrl: Controller, plant: Robot, q0, v0, duration: float, n_states: int) -> list:
    run = simulate(ctrl, duration, plant=plant, q0=q0, v0=v0)
    step = max(1, run.t.size // n_states)
    return [(run.q[i].copy(), run.v[i].copy(), float(run.t[i])) for i in range(0, run.t.size, step)][:n_states]


def _panda_problem(name: str, plant: Robot, period: float, n_states: int) -> SolverProblem:
    path = hand_path(plant, period)
    q0, v0 = start_on_path(plant, path)

    def make(solver: str) -> Controller:
        base = figure_eight_controller(plant, "M^-1", path)
        cons = [] if solver == "closed-form" else [TorqueBounds()]
        return Controller(plant, base.tasks, metric="M^-1", joint_law=base.joint_law, constraints=cons,
                          solver=solver, on_infeasible="relax")

    return SolverProblem(name, make, _states(make(REFERENCE), plant, q0, v0, period, n_states))


def muscle_arm_circle(arm: Robot, radius: float = 0.05, period: float = 2.0) -> tuple[Sinusoid, np.ndarray]:
    """A circle in the x–z plane that starts at the hand's position at ``MUSCLE_START``, and the
    joint velocity that starts the arm on it (``q̇0 = J⁻¹ ẋ_d(0)``)."""
    arm.update(MUSCLE_START, np.zeros(2))
    fid = arm.frame_id("hand")
    start = arm.frame_placement(fid).translation[[0, 2]]
    circle = Sinusoid(start - [0.0, radius], radius, period=period, phase=[0.0, np.pi / 2])
    task = FramePositionTask("hand", circle, axes="xz")
    return circle, Controller(arm, [task], metric="I").matching_velocity(MUSCLE_START)


def _muscle_problem(n_states: int) -> SolverProblem:
    arm = load_robot("muscle_arm")
    circle, v0 = muscle_arm_circle(arm)

    def make(solver: str) -> Controller:
        task = FramePositionTask("hand", circle, kp=100, axes="xz", name="hand")
        cons = [] if solver == "closed-form" else [TorqueBounds()]  # 0 ≤ u ≤ f_max: muscles only pull
        return Controller(arm, [task], metric="I", joint_law=GravityCompensation(), constraints=cons,
                          solver=solver, on_infeasible="relax")

    return SolverProblem("muscle arm, 0 ≤ u", make, _states(make(REFERENCE), arm, MUSCLE_START, v0, 2.0, n_states))


REFERENCE = "quadprog"  # an exact active-set solver: the deviation reference


def solver_problems(n_states: int = 200) -> list[SolverProblem]:
    """The three problems of ``gaussqp bench solvers``."""
    plant = load_robot("panda", armature=ARMATURE)
    heavy = plant.with_payload(PAYLOAD_KG)
    return [_panda_problem("panda figure-eight, bounds inactive", plant, 4.0, n_states),
            _panda_problem(f"panda + {PAYLOAD_KG:g} kg, {PAYLOAD_CYCLE_S:g} s cycle, bounds bind", heavy,
                           PAYLOAD_CYCLE_S, n_states),
            _muscle_problem(n_states)]


def bench_solvers(n_states: int = 200, repeats: int = 3) -> list[dict]:
    """Rows ``{problem, solver, us_median, us_p90, qp_share, iterations_median, max_deviation,
    bound_violations, failures}``; all solvers are timed in rotation on each state."""
    from .. import solvers as backends

    names = ["closed-form", "auto"] + backends.available()
    rows = []
    for problem in solver_problems(n_states):
        ref_ctrl = problem.make(REFERENCE)
        reference = [ref_ctrl.compute(q, v, t).u for q, v, t in problem.states]
        bounds = ref_ctrl.constraints[0]
        stats: dict[str, dict[str, Any]] = {n: {"us": [], "qp": 0, "iters": [], "dev": 0.0, "viol": 0, "fail": 0}
                                           for n in names}
        for _ in range(repeats):
            ctrls = {n: problem.make(n) for n in names}
            for (q, v, t), u_ref in zip(problem.states, reference):
                for n in names:
                    s = stats[n]
                    t0 = time.perf_counter_ns()
                    try:
                        cmd = ctrls[n].compute(q, v, t)
                    except GaussQPError:
                        s["fail"] += 1
                        continue
                    s["us"].append((time.perf_counter_ns() - t0) / 1e3)
                    s["qp"] += cmd.path != "closed-form"
                    if cmd.iterations is not None:
                        s["iters"].append(cmd.iterations)
                    s["dev"] = max(s["dev"], float(np.linalg.norm(cmd.u - u_ref)) / max(1.0, float(np.linalg.norm(u_ref))))
                    rows_b = bounds.rows(None)
                    s["viol"] += bool(np.any(cmd.u > rows_b.hi + 1e-6) or np.any(cmd.u < rows_b.lo - 1e-6))
        total = repeats * len(problem.states)
        for n in names:
            s = stats[n]
            rows.append({"problem": problem.name, "solver": n,
                         "us_median": statistics.median(s["us"]) if s["us"] else None,
                         "us_p90": _percentile(s["us"], 90) if s["us"] else None,
                         "qp_share": s["qp"] / total, "iterations_median":
                         statistics.median(s["iters"]) if s["iters"] else None,
                         "max_deviation": s["dev"], "bound_violations": s["viol"] / total,
                         "failures": s["fail"], "ticks": total})
    return rows


def format_solvers(rows: list[dict]) -> str:
    """The solver rows as one aligned text table per problem."""
    lines = []
    for problem in dict.fromkeys(r["problem"] for r in rows):
        lines.append(problem)
        lines.append(f"  {'solver':<12} {'µs med':>8} {'µs p90':>8} {'QP share':>9} {'iters':>6} "
                     f"{'max dev':>9} {'violates':>9} {'fails':>6}")
        lines.append("  (µs per tick; QP share: ticks that needed the QP; max dev: relative to the exact answer; "
                     "violates: ticks outside a bound)")
        for r in (r for r in rows if r["problem"] == problem):
            fmt = lambda x, f: format(x, f) if x is not None else "—".rjust(int(f.split(".")[0]))  # noqa: E731
            lines.append(f"  {r['solver']:<12} {fmt(r['us_median'], '8.1f')} {fmt(r['us_p90'], '8.1f')} "
                         f"{r['qp_share']:>9.1%} {fmt(r['iterations_median'], '6.0f')} {r['max_deviation']:>9.1e} "
                         f"{r['bound_violations']:>9.1%} {r['failures']:>6d}")
        lines.append("")
    return "\n".join(lines)


def plot_solvers(rows: list[dict], path) -> None:
    """Grouped bars: median µs per tick, per problem and solver (log scale)."""
    from .plots import solver_bars

    solver_bars(rows, path)


# -- whole-body ----------------------------------------------------------------------------------
#: variant → (scenario, what it adds): two soles weighted and prioritised; one sole with the bounds
#: binding (the step's single support); 3 and 4 strict levels (the unreachable reach)
WHOLE_BODY = {"weighted": "talos_com_sway", "priorities": "talos_com_sway_priorities", "step": "talos_shift_and_step",
              "reach-3-levels": "talos_reach_priorities", "reach-4-levels": "talos_reach_torso_priorities",
              "walk": "talos_walk"}


def bench_whole_body(n_states: int = 200, repeats: int = 3, variants: tuple[str, ...] | None = None) -> list[dict]:
    """Talos scenarios (:data:`WHOLE_BODY`): one closed-loop run each (CoM RMS, min normal force,
    QP failures), then the tick timed on ``n_states`` states of that run, replayed in time order
    with the contact events (:func:`_replayed`), interleaved state by state with its parts (model
    update, problem build, solve = tick − build) and with the Pinocchio floor on the same state —
    ``computeAllTerms`` plus, for each sole, its frame Jacobian and classical acceleration at
    ``q̈ = 0``. ``qp_share``: the share of those states
    whose answer needed a QP (a bound blocked the closed form, or some priority level's
    least-squares step)."""
    from ..sim import contact_report
    from .scenario import load_scenario

    unknown = sorted(set(variants or ()) - set(WHOLE_BODY))
    if unknown:
        raise ScenarioError(f"unknown whole-body variant(s) {unknown}; choose from {list(WHOLE_BODY)}")
    rows = []
    for variant, name in WHOLE_BODY.items():
        if variants is not None and variant not in variants:
            continue
        scenario = load_scenario(name)
        changes = _recording_changes(scenario.controller)
        run = scenario.run()  # a tick no backend answers raises and stops the benchmark: failures are 0 here
        com = run.task_position["com"] - run.task_target["com"]
        err = np.sum(com**2, axis=1)
        half = len(err) // 2
        report = contact_report(run, scenario.plant)
        states = _spread_states(run, n_states)
        tick, floor, update, build, needed_qp, problem = _replayed(name, states, repeats)
        n_eq = (0 if problem.E is None else problem.E.shape[0]) + sum(lv.C.shape[0] for lv in problem.levels or [])
        tick_med, floor_med = statistics.median(tick), statistics.median(floor)
        rows.append({
            "variant": variant, "scenario": name, "tick_us_median": tick_med, "tick_us_p90": _percentile(tick, 90),
            "tick_us_p99": _percentile(tick, 99), "tick_us_max": max(tick),
            "active_set_changes_median": float(np.median(changes)) if changes else 0.0,
            "active_set_changes_max": int(max(changes)) if changes else 0,
            "max_torque_step": float(np.max(np.abs(np.diff(run.u, axis=0)))) if len(run.u) > 1 else 0.0,
            "floor_us_median": floor_med, "ratio": tick_med / floor_med,
            "update_us_median": statistics.median(update), "build_us_median": statistics.median(build),
            "solve_us_median": max(tick_med - statistics.median(build), 0.0),
            "qp_share": float(np.mean(needed_qp)),
            "com_rms_m": float(np.sqrt(err.mean())), "com_rms_second_half_m": float(np.sqrt(err[half:].mean())),
            "min_normal_force_n": min(s["min_normal_force_n"] for s in report["soles"].values()),
            "max_slip_m": max(s["max_slip_m"] for s in report["soles"].values()),
            "fell": report["fell"], "qp_failures": 0,
            "n_variables": int(problem.P.shape[0]), "n_equalities": int(n_eq),
            "n_inequalities": 0 if problem.G is None else int(problem.G.shape[0]),
            "levels": None if problem.levels is None else len(problem.levels) + 1,
            "sim_realtime_factor": run.realtime_factor, "samples": len(tick)})
    return rows


def _recording_changes(ctrl) -> list[int]:
    """A list that fills, tick by tick of the closed-loop run, with each priority level's
    active-set changes (:attr:`gaussqp.hierarchy.LevelReport.changes`: rows that entered or left
    its working set relative to the last tick's) — the controller's ``compute`` wrapped."""
    changes: list[int] = []
    compute = ctrl.compute

    def recording(q, v, t, *args, **kwargs):
        cmd = compute(q, v, t, *args, **kwargs)
        changes.extend(r.changes for r in cmd.levels)
        return cmd

    ctrl.compute = recording
    return changes


def _replayed(name: str, states, repeats: int):
    """The whole-body timing: per pass a fresh controller of scenario ``name`` walks the states in
    time order with the scenario's contact events applied as their times pass (so a state in
    single support is solved with one sole, as in the run); on each state, one after the other:
    the tick, the Pinocchio floor (``computeAllTerms`` + each sole's Jacobian and classical
    acceleration), the model update and the problem build (µs lists), plus whether the tick's
    answer needed a QP (first pass) and the problem of the last state."""
    from .scenario import load_scenario

    clock = time.perf_counter_ns
    tick: list[float] = []
    floor: list[float] = []
    update: list[float] = []
    build: list[float] = []
    needed_qp: list[bool] = []
    problem = None
    for rep in range(repeats):
        scenario = load_scenario(name)
        ctrl, robot = scenario.controller, scenario.controller.robot
        pending = sorted(scenario.sim_options.get("events") or [], key=lambda ev: ev[0])
        model, data = robot.model, robot.model.createData()
        for q, v, t in states:
            while pending and pending[0][0] <= t:
                pending.pop(0)[1](ctrl, t)
            feet = [model.getFrameId(c.frame) for c in ctrl.contacts.contacts]
            t0 = clock()
            cmd = ctrl.compute(q, v, t)
            t1 = clock()
            _floor(model, data, q, v, feet)
            t2 = clock()
            robot.update(q, v)
            t3 = clock()
            problem = ctrl.problem(q, v, t)
            t4 = clock()
            tick.append((t1 - t0) / 1e3)
            floor.append((t2 - t1) / 1e3)
            update.append((t3 - t2) / 1e3)
            build.append((t4 - t3) / 1e3)
            if rep == 0:
                needed_qp.append(cmd.path != "closed-form" and (not cmd.levels or any(r.active for r in cmd.levels)))
    return tick, floor, update, build, needed_qp, problem


def format_whole_body(rows: list[dict]) -> str:
    """The whole-body rows as an aligned text table with a legend of the columns."""
    lines = [f"{'variant':<15} {'tick µs med/p99/max':>20} {'floor µs':>9} {'ratio':>6} {'update':>7} {'build':>7} "
             f"{'solve':>7} {'QP share':>8} {'levels':>6} {'changes med/max':>15} {'max Δu N·m':>10} "
             f"{'CoM RMS mm (2nd half)':>22} {'min fn N':>9} {'QP size (var/eq/in)':>20} {'fails':>5}"]
    for r in rows:
        lines.append(f"{r['variant']:<15} {r['tick_us_median']:>6.0f}/{r['tick_us_p99']:.0f}/{r['tick_us_max']:<6.0f} "
                     f"{r['floor_us_median']:>9.1f} {r['ratio']:>6.1f} {r['update_us_median']:>7.0f} "
                     f"{r['build_us_median']:>7.0f} {r['solve_us_median']:>7.0f} {100 * r['qp_share']:>7.0f}% "
                     f"{r['levels'] or '-':>6} {r['active_set_changes_median']:>9.0f} / {r['active_set_changes_max']:<3d} "
                     f"{r['max_torque_step']:>10.2f} "
                     f"{1e3 * r['com_rms_m']:>12.3f} ({1e3 * r['com_rms_second_half_m']:.3f})"
                     f" {r['min_normal_force_n']:>9.1f} "
                     f"{r['n_variables']:>8d}/{r['n_equalities']}/{r['n_inequalities']:<6d} {r['qp_failures']:>5d}")
    lines.append("(µs per control tick; update/build/solve: its parts; floor: computeAllTerms + each sole's "
                 "Jacobian and classical acceleration on the same state; QP share: states whose answer had an active "
                 "inequality; levels: priority levels with the effort; changes: rows entering or leaving a level's "
                 "working set per level and tick of the closed-loop run; max Δu: its largest one-tick torque change)")
    return "\n".join(lines)


# -- the sweep's machinery -----------------------------------------------------------------------
def bench_sweep(n_runs: int = 12, duration: float = 12.0, repeats: int = 3) -> dict:
    """The same ``n_runs`` simulations (``tasks/table1.toml``, ``duration`` s each, seeds 0…) four
    ways: a plain loop in this process; two plain processes splitting the runs
    (``multiprocessing``: the machine's own parallel ceiling, the baseline of the 2-worker
    overhead); and :func:`gaussqp.apps.sweep.execute` on a LocalCluster of 1 and of 2 workers.
    The pool and both clusters are started and warmed first and stay up; in each of ``repeats``
    rounds the two stages of a compared pair (loop / 1 worker, 2 processes / 2 workers) run side
    by side, in swapped order every other round, and every ratio is taken within a round (this
    VM's speed drifts by tens of percent over a minute); the median over rounds is reported.
    Overheads: 1 worker ``T_1 / T_loop − 1``, 2 workers ``T_2 / T_2proc − 1``; speed-up ``T_1 / T_2``."""
    import multiprocessing
    import tempfile
    from pathlib import Path

    from distributed import Client, LocalCluster

    from . import sweep

    specs = sweep.plan("table1", [("simulation.duration", [duration])], seeds=n_runs)
    warm = sweep.plan("table1", [("simulation.duration", [0.01])], seeds=2)
    for spec in warm:
        sweep.run_one(spec)
    times: dict[str, list[float]] = {"loop": [], "2 processes": [], "1 worker": [], "2 workers": []}

    def clock(stage, run):
        t0 = time.perf_counter()
        run()
        times[stage].append(time.perf_counter() - t0)

    with tempfile.TemporaryDirectory() as tmp, multiprocessing.get_context("spawn").Pool(2) as pool, \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as c1, \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c2, \
            Client(c1) as one, Client(c2) as two:
        pool.map(sweep.run_one, warm, chunksize=1)
        for client in (one, two):
            client.gather([client.submit(sweep.run_one, s, pure=False, workers=[w])
                           for s, w in zip(warm, client.scheduler_info()["workers"])])
        def on(name, client, rep):
            store = sweep.RunStore(Path(tmp) / f"{name}-{rep}.sqlite")
            clock(name, lambda: sweep.execute(specs, store, client, progress=False))
            store.close()

        for rep in range(repeats):  # each compared pair side by side, its order swapped every round
            pairs = [(lambda: clock("loop", lambda: [sweep.run_one(spec) for spec in specs]),
                      lambda rep=rep: on("1 worker", one, rep)),
                     (lambda: clock("2 processes", lambda: pool.map(sweep.run_one, specs, chunksize=1)),
                      lambda rep=rep: on("2 workers", two, rep))]
            for first, second in pairs:
                for stage in ((first, second) if rep % 2 == 0 else (second, first)):
                    stage()
    rounds = range(repeats)

    def ratio(a: str, b: str) -> float:
        return statistics.median(times[a][i] / times[b][i] for i in rounds)

    return {"runs": n_runs, "duration_s": duration, "repeats": repeats, "wall_s": times,
            "median_wall_s": {k: statistics.median(v) for k, v in times.items()},
            "mean_run_s": statistics.median(times["loop"]) / n_runs,
            "overhead_1_worker": ratio("1 worker", "loop") - 1.0,
            "overhead_2_workers": ratio("2 workers", "2 processes") - 1.0,
            "machine_speedup_2_processes": ratio("loop", "2 processes"),
            "speedup_1_to_2": ratio("1 worker", "2 workers")}


def format_sweep(r: dict) -> str:
    """The sweep benchmark as text: wall times, overheads, speed-ups."""
    m = r["median_wall_s"]
    return (f"{r['runs']} runs of tasks/table1.toml ({r['duration_s']:g} s simulated each, {r['mean_run_s']:.2f} s "
            f"per run in a loop), {r['repeats']} rounds (ratios within a round, median over rounds):\n"
            f"  plain loop {m['loop']:.2f} s; sweep on 1 worker {m['1 worker']:.2f} s (overhead "
            f"{r['overhead_1_worker']:+.1%})\n"
            f"  two plain processes {m['2 processes']:.2f} s (this machine's ceiling: "
            f"{r['machine_speedup_2_processes']:.2f}×); sweep on 2 workers {m['2 workers']:.2f} s (overhead "
            f"{r['overhead_2_workers']:+.1%}); speed-up 1 → 2 workers {r['speedup_1_to_2']:.2f}×")


# -- start-up: what a command costs before it does anything ---------------------------------------
#: The commands timed by :func:`bench_startup`, each a fresh interpreter: the references
#: (``numpy``, ``pinocchio``), ``import gaussqp`` (lazy: nothing heavy), the CLI's cheapest calls,
#: and a first use that loads the library (Pinocchio and the cached kernels).
STARTUP = {
    "import numpy": ["-c", "import numpy"],
    "import pinocchio": ["-c", "import pinocchio"],
    "import gaussqp": ["-c", "import gaussqp"],
    "gaussqp --help": ["-m", "gaussqp.apps.cli", "--help"],
    "gaussqp run --list": ["-m", "gaussqp.apps.cli", "run", "--list"],
    "gaussqp.Controller (first use)": ["-c", "import gaussqp; gaussqp.Controller"],
}


def bench_startup(repeats: int = 5) -> dict:
    """Wall seconds of each :data:`STARTUP` command in a new interpreter, interleaved (one round
    runs each once, in turn), median over ``repeats`` rounds, with the ratios the issue asks about
    (``--help`` / ``import numpy``, ``import gaussqp`` / ``import pinocchio``); then once, the
    first import after an install: ``import gaussqp.kernels`` with an empty numba cache
    (``NUMBA_CACHE_DIR`` a new folder), which compiles every kernel."""
    import os
    import subprocess
    import sys
    import tempfile

    def timed(args: list[str], env: dict | None = None) -> float:
        start = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, capture_output=True, env=env)
        return time.perf_counter() - start

    samples: dict[str, list[float]] = {name: [] for name in STARTUP}
    for args in STARTUP.values():  # one warm-up round: the OS file cache, numba's cache on disk
        timed(args)
    for _ in range(repeats):
        for name, args in STARTUP.items():
            samples[name].append(timed(args))
    med = {name: statistics.median(xs) for name, xs in samples.items()}
    with tempfile.TemporaryDirectory() as cache:
        first = timed(["-c", "import gaussqp.kernels"], dict(os.environ, NUMBA_CACHE_DIR=cache))
        again = timed(["-c", "import gaussqp.kernels"], dict(os.environ, NUMBA_CACHE_DIR=cache))
    return {"repeats": repeats, "median_s": med, "samples_s": samples,
            "help_over_numpy": med["gaussqp --help"] / med["import numpy"],
            "import_over_pinocchio": med["import gaussqp"] / med["import pinocchio"],
            "first_use_over_pinocchio": med["gaussqp.Controller (first use)"] / med["import pinocchio"],
            "first_import_after_install_s": first, "kernels_from_cache_s": again}


def format_startup(r: dict) -> str:
    """The start-up benchmark as text: medians and the ratios."""
    lines = [f"start-up, wall seconds in a new interpreter (median of {r['repeats']} interleaved rounds):"]
    lines += [f"  {name:<32} {s:6.3f} s" for name, s in r["median_s"].items()]
    lines.append(f"  gaussqp --help / import numpy = {r['help_over_numpy']:.2f}×; import gaussqp / import pinocchio = "
                 f"{r['import_over_pinocchio']:.2f}×; first use / import pinocchio = {r['first_use_over_pinocchio']:.2f}×")
    lines.append(f"  first import after an install (empty numba cache: every kernel compiled) "
                 f"{r['first_import_after_install_s']:.1f} s; the same from the cache {r['kernels_from_cache_s']:.2f} s")
    return "\n".join(lines)


# -- simulation speed per plant ------------------------------------------------------------------
#: The scenarios of :func:`bench_sim`, each with its kind: an arm and two humanoids (the walk cut to
#: the benchmark's seconds)
SIM_SCENARIOS = {"figure_eight": "arm", "talos_com_sway": "humanoid", "talos_walk": "humanoid"}
#: The issue's target: every humanoid scenario at least this many times real time on MuJoCo
SIM_TARGET_RT = 2.0


def _sim_plants(name: str) -> tuple[dict, str | None]:
    """Scenario ``name`` on each plant, ``{"own": scenario, "mujoco": scenario}`` (each loaded
    afresh: no controller shared), and why MuJoCo is left out (``None`` when it is not)."""
    from ..mujoco_plant import MujocoMissingError, import_mujoco
    from .plants import scenario_on
    from .scenario import load_scenario

    runs = {"own": load_scenario(name)}
    try:
        import_mujoco()
    except MujocoMissingError as exc:
        return runs, str(exc)
    runs["mujoco"] = scenario_on(load_scenario(name), "mujoco")  # the same robot, floor and soles, stepped by MuJoCo
    return runs, None


def bench_sim(seconds: float = 3.0, repeats: int = 3, scenarios: dict[str, str] | None = None) -> dict:
    """The real-time factor (simulated seconds per wall second of :func:`~gaussqp.sim.simulate`'s
    loop) of each scenario (:data:`SIM_SCENARIOS`) on its own plant and on MuJoCo, ``seconds``
    simulated per run. After a short warm-up run of each, ``repeats`` rounds each run every
    (scenario, plant) once, the plants' order swapped every other round; medians over rounds, and
    the MuJoCo / own ratio taken within a round (the VM's speed drifts). Where the time goes: the
    controller's ticks (the log's ``tick_time_s``, summed) and the rest (the plant's steps and the
    loop's bookkeeping); ``controller_ceiling_rt`` is the real-time factor the run would have with a
    plant that cost nothing."""
    scenarios = SIM_SCENARIOS if scenarios is None else scenarios
    loaded, skipped = {}, None
    for name in scenarios:
        loaded[name], skipped = _sim_plants(name)
    samples: dict[tuple[str, str], list[dict]] = {(n, p): [] for n, runs in loaded.items() for p in runs}
    for runs in loaded.values():  # warm-up: compiled kernels, MuJoCo's first steps, caches
        for scenario in runs.values():
            scenario.run(duration=min(seconds, 0.05))
    for rep in range(repeats):
        for name, runs in loaded.items():
            order = list(runs) if rep % 2 == 0 else list(runs)[::-1]
            for plant in order:
                result = runs[plant].run(duration=seconds)
                tick = float(np.sum(result.ticks["tick_time_s"]))
                samples[name, plant].append({"rt": result.realtime_factor, "wall_s": result.wall_s,
                                             "controller_s": tick, "ticks": int(result.t.size),
                                             "simulated_s": float(result.t[-1] - result.t[0])})
    rows = []
    for (name, plant), xs in samples.items():
        med = lambda key, xs=xs: statistics.median(x[key] for x in xs)  # noqa: E731
        wall, ctrl = med("wall_s"), med("controller_s")
        rows.append({"scenario": name, "kind": scenarios[name], "plant": plant,
                     "plant_name": type(loaded[name][plant].plant).__name__,
                     "realtime_factor_median": med("rt"), "realtime_factors": [x["rt"] for x in xs],
                     "wall_s_median": wall, "controller_s_median": ctrl, "rest_s_median": wall - ctrl,
                     "controller_share": statistics.median(x["controller_s"] / x["wall_s"] for x in xs),
                     "controller_ceiling_rt": statistics.median(x["simulated_s"] / x["controller_s"] for x in xs),
                     "tick_us_median": 1e6 * ctrl / xs[0]["ticks"], "ticks": xs[0]["ticks"],
                     "simulated_s": xs[0]["simulated_s"]})
    ratios = {name: statistics.median(m["rt"] / o["rt"] for m, o in zip(samples[name, "mujoco"], samples[name, "own"]))
              for name in loaded if (name, "mujoco") in samples}
    humanoid = [r["realtime_factor_median"] for r in rows if r["kind"] == "humanoid" and r["plant"] == "mujoco"]
    return {"seconds": seconds, "repeats": repeats, "mujoco_skipped": skipped, "rows": rows,
            "mujoco_over_own": ratios,
            "target": {"humanoid_mujoco_rt_at_least": SIM_TARGET_RT,
                       "humanoid_mujoco_rt_min": min(humanoid) if humanoid else None,
                       "met": bool(humanoid) and min(humanoid) >= SIM_TARGET_RT}}


def format_sim(r: dict) -> str:
    """The simulation-speed benchmark as text: a row per (scenario, plant), the ratios, the target."""
    lines = [f"real-time factor, {r['seconds']:g} s simulated per run, median of {r['repeats']} interleaved rounds:",
             f"  {'scenario':<15} {'plant':<7} {'×RT':>6} {'MuJoCo/own':>10} {'wall s':>7} {'controller s':>12} "
             f"{'rest s':>7} {'ctrl share':>10} {'tick µs':>8} {'ctrl-only ×RT':>13}"]
    for row in r["rows"]:
        ratio = r["mujoco_over_own"].get(row["scenario"]) if row["plant"] == "mujoco" else None
        lines.append(f"  {row['scenario']:<15} {row['plant']:<7} {row['realtime_factor_median']:>6.2f} "
                     f"{'' if ratio is None else f'{ratio:.2f}×':>10} {row['wall_s_median']:>7.2f} "
                     f"{row['controller_s_median']:>12.2f} {row['rest_s_median']:>7.2f} "
                     f"{row['controller_share']:>10.0%} {row['tick_us_median']:>8.0f} {row['controller_ceiling_rt']:>13.2f}")
    lines.append("  (×RT: simulated s per wall s of the simulation loop; controller s: the ticks' compute, the log's "
                 "tick_time_s summed; rest: the plant's steps and the loop's bookkeeping; ctrl-only ×RT: the "
                 "factor with a plant that cost nothing)")
    if r["mujoco_skipped"]:
        lines.append(f"  MuJoCo left out: {r['mujoco_skipped']}")
    target = r["target"]
    if target["humanoid_mujoco_rt_min"] is not None:
        lines.append(f"  target: humanoid scenarios ≥ {target['humanoid_mujoco_rt_at_least']:g}× real time on MuJoCo — "
                     f"slowest {target['humanoid_mujoco_rt_min']:.2f}×: {'met' if target['met'] else 'NOT met'}")
    return "\n".join(lines)


# -- every shipped scenario on both plants -------------------------------------------------------
#: Simulated seconds per scenario in :func:`bench_plants` (a scenario whose file says less runs its own)
PLANTS_SECONDS = 3.0


def _plant_run(scenario, duration: float) -> dict:
    """One run of ``scenario`` for :func:`bench_plants`: its tasks' RMS errors and units, ``fell``
    (a legged run's :func:`~gaussqp.sim.contact_report`; ``None`` without contacts), a walk's steps
    landed where planned, the real-time factor — or ``failed``, the error that stopped it."""
    from ..sim import contact_report

    try:
        result = scenario.run(duration=duration)
    except GaussQPError as exc:
        return {"plant_name": scenario.plant.name, "failed": f"{type(exc).__name__}: {exc}"}
    walk = None if scenario.walk is None else scenario.walk.report(result, scenario.plant)
    return {"plant_name": scenario.plant.name, "failed": None,
            "rms_errors": {k: float(v) for k, v in result.rms_errors.items()},
            "units": {t.name: t.unit for t in scenario.controller.tasks},
            "fell": contact_report(result, scenario.plant)["fell"] if scenario.legged else None,
            "steps_landed": None if walk is None else [walk["steps_completed"], walk["steps_planned"]],
            "realtime_factor": result.realtime_factor, "wall_s": result.wall_s}


def bench_plants(seconds: float = PLANTS_SECONDS, scenarios: list[str] | None = None) -> dict:
    """Every shipped scenario (``gaussqp run --list``; or ``scenarios``) on its own plant and on
    MuJoCo (:func:`~gaussqp.apps.plants.scenario_on`: the same robot, floor and soles), ``seconds``
    simulated (the file's duration when shorter), one run each, one after the other. Per scenario:
    each task's RMS error on each plant and their difference (MuJoCo − own), ``fell`` on each (a
    legged scenario), a walk's steps landed, each run's real-time factor (one run, on whatever else
    the machine runs: :func:`bench_sim` measures speed) — or why MuJoCo refused it (the scenario's
    own run still made), or the error that stopped a run. Needs MuJoCo
    (:class:`~gaussqp.mujoco_plant.MujocoMissingError` otherwise)."""
    from ..mujoco_plant import import_mujoco
    from .names import scenario_files
    from .plants import scenario_on
    from .scenario import load_scenario

    mujoco = import_mujoco()
    names = [path.stem for path in scenario_files()] if scenarios is None else list(scenarios)
    rows = []
    for name in names:
        own = load_scenario(name)
        row: dict[str, Any] = {"scenario": name, "simulated_s": min(seconds, own.duration), "refused": None,
                               "plants": {"own": _plant_run(own, min(seconds, own.duration))}}
        try:
            on_mujoco = scenario_on(load_scenario(name), "mujoco")
        except ScenarioError as exc:
            row["refused"] = str(exc)
        else:
            row["plants"]["mujoco"] = _plant_run(on_mujoco, row["simulated_s"])
        rows.append(row)
    return {"seconds": seconds, "mujoco_version": mujoco.__version__, "rows": rows}


def _g(x: float) -> str:
    return f"{x:.4g}"


def format_plants(r: dict) -> str:
    """:func:`bench_plants` as a Markdown table (a row per scenario and task) and the refusals' reasons."""
    lines = [f"every shipped scenario on its own plant and on MuJoCo {r['mujoco_version']}, {r['seconds']:g} s "
             "simulated (or the file's duration when shorter), one run each:", "",
             "| scenario | s | task | unit | own RMS | MuJoCo RMS | MuJoCo − own | fell own / MuJoCo | "
             "×RT own / MuJoCo |", "|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for row in r["rows"]:
        own, mj = row["plants"]["own"], row["plants"].get("mujoco")
        for run, plant in ((own, "own"), (mj, "MuJoCo")):
            if run is not None and run["failed"]:
                notes.append(f"- `{row['scenario']}` failed on {plant}: {run['failed']}")
        fell = " / ".join("—" if run is None or run["failed"] or run["fell"] is None else
                          ("YES" if run["fell"] else "no") for run in (own, mj))
        rt = " / ".join("—" if run is None or run["failed"] else f"{run['realtime_factor']:.2f}" for run in (own, mj))
        if row["refused"]:
            notes.append(f"- `{row['scenario']}` refused by MuJoCo: {row['refused']}")
        tasks = list(own.get("rms_errors") or (mj or {}).get("rms_errors") or {"—": None})
        for k, task in enumerate(tasks):
            a = (own.get("rms_errors") or {}).get(task)
            b = None if mj is None else (mj.get("rms_errors") or {}).get(task)
            mj_cell = "refused" if row["refused"] else "failed" if mj is not None and mj["failed"] else \
                "—" if b is None else _g(b)
            diff = "" if a is None or b is None else f"{b - a:+.2g}"
            unit = (own.get("units") or (mj or {}).get("units") or {}).get(task, "")
            first = k == 0
            lines.append(f"| {row['scenario'] if first else ''} | {format(row['simulated_s'], 'g') if first else ''} | "
                         f"{task} | {unit} | "
                         f"{'—' if a is None else _g(a)} | {mj_cell} | {diff} | {fell if first else ''} | "
                         f"{rt if first else ''} |")
    lines += [""] + notes + ["", "(RMS: over time, of each task's error norm ‖x_d − x‖; fell: contact_report's, "
                             "— without contacts; ×RT: simulated s per wall s of the run, one run each)"]
    return "\n".join(lines)

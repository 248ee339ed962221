"""The ``gaussqp`` command: ``reproduce`` (the paper's evaluation, Example 1), ``run`` (a scenario
file), ``view`` (Meshcat scenes) and ``bench`` (tick cost, QP backends)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .errors import GaussQPError


def _write_json(path: str | None, payload) -> None:
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(payload, indent=2))
        print(f"wrote {path}")


def _reproduce(args: argparse.Namespace) -> int:
    from . import evaluation

    if args.case == "example1":
        rows = evaluation.example1(duration=3.0 if args.quick else 10.0)
        print("Example 1: two prismatic links, task x = q1 + q2; internal coordinate s = (q1 - q2)/2")
        print(f"{'target':<13} {'start':<22} {'N':<5} {'law':<20} {'s final [m]':>12} {'max |s|':>9} {'ṡ final':>9} {'task RMS [m]':>13}")
        for r in rows:
            print(f"{r['target']:<13} {r['start']:<22} {r['metric']:<5} {r['law']:<20} "
                  f"{r['internal_final_m']:>12.4g} {r['internal_max_abs_m']:>9.3g} {r['internal_velocity_final']:>9.3g} {r['task_rms_m']:>13.3g}")
        _write_json(args.json, rows)
        return 0
    runs = evaluation.reproduce(quick=args.quick, progress=not args.no_progress)
    print("Table 1 (simulated Panda; paper: Sarcos Master Arm)")
    print(evaluation.table(runs))
    wheel = evaluation.reaction_wheel_case(duration=1.0 if args.quick else 2.0)
    print("N = I, fast cycle, perfect model — why the plant needs rotor armature:")
    for row in wheel:
        if row["rms_m"] is None:
            print(f"  armature {row['armature_kg_m2']:g} kg·m²: diverged — {row['diverged']}")
        else:
            print(f"  armature {row['armature_kg_m2']:<3g} kg·m²: max |q̇7| = {row['max_abs_v7']:.3g} rad/s, "
                  f"final |q7 − q7_rest| = {row['final_q7_offset']:.3g} rad, hand RMS = {row['rms_m']:.3g} m")
    if not args.no_figures:
        from .plots import write_figures

        for path in write_figures(runs, Path(args.figures)):
            print(f"wrote {path}")
    _write_json(args.json, [r.row() for r in runs] + wheel)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from . import bench

    if args.what == "tick":
        rows = bench.bench_tick(n_states=args.states, repeats=args.repeats)
        print(bench.format_tick(rows))
    else:
        rows = bench.bench_solvers(n_states=min(args.states, 200), repeats=args.repeats)
        print(bench.format_solvers(rows))
        if args.plot:
            bench.plot_solvers(rows, Path(args.plot))
            print(f"wrote {args.plot}")
    _write_json(args.json, rows)
    return 0


def _run(args: argparse.Namespace) -> int:
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    result = scenario.run(duration=args.duration, progress=not args.no_progress)
    ctrl = scenario.controller
    print(f"{scenario.name}: {scenario.plant.name}, metric {ctrl.metric.name}, solver {ctrl.solver}, "
          f"{result.t[-1] + result.meta['control_dt']:g} s simulated at {result.realtime_factor:.1f}× real time")
    for name, rms in result.rms_errors.items():
        print(f"  task {name!r}: RMS error {rms:.4g}")
    print(f"  |u| max {np.abs(result.u).max():.4g}, u in [{result.u.min():.4g}, {result.u.max():.4g}]")
    if result.closure_gap is not None:
        print(f"  loop closure: largest gap {result.closure_gap.max():.3g} m, "
              f"largest constraint force {np.abs(result.constraint_forces).max():.3g} N")
    if args.save:
        print(f"wrote {result.save(args.save)}")
    _write_json(args.json, {"scenario": scenario.name, "rms_errors": result.rms_errors,
                            "realtime_factor": result.realtime_factor, **result.meta})
    return 0


def _view(args: argparse.Namespace) -> int:
    import time

    from . import demos

    scene, result = demos.build(args.name, duration=args.duration)
    print(f"{args.name}: {result.t[-1] + result.meta['control_dt']:g} s simulated; RMS "
          + ", ".join(f"{k} {v:.3g}" for k, v in result.rms_errors.items()))
    try:
        if args.html:
            Path(args.html).parent.mkdir(parents=True, exist_ok=True)
            Path(args.html).write_text(scene.html())
            print(f"wrote {args.html} (open it in a browser; the motion plays on load)")
            return 0
        print(f"live viewer: {scene.url()}  (Ctrl-C to stop)")
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
    finally:
        scene.close()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gaussqp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="re-run the paper's evaluation (Table 1, Figs. 2-4) or Example 1")
    rep.add_argument("case", nargs="?", choices=["table1", "example1"], default="table1")
    rep.add_argument("--quick", action="store_true", help="short runs (CI): half a cycle per row")
    rep.add_argument("--json", metavar="PATH", help="write every number as JSON")
    rep.add_argument("--figures", metavar="DIR", default="gaussqp-figures", help="where the PNG figures go")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    rep.set_defaults(func=_reproduce)
    run = sub.add_parser("run", help="simulate a scenario file (tasks/*.toml)")
    run.add_argument("scenario", help="path to a .toml scenario")
    run.add_argument("--duration", type=float, help="override [simulation].duration")
    run.add_argument("--json", metavar="PATH")
    run.add_argument("--save", metavar="NPZ", help="write the logs (t, q, v, u, task positions)")
    run.add_argument("--no-progress", action="store_true")
    run.set_defaults(func=_run)
    view = sub.add_parser("view", help="simulate and watch a scene in Meshcat (live, or --html PAGE)")
    view.add_argument("name", choices=["figure-eight", "muscle-arm", "five-bar", "wall"])
    view.add_argument("--html", metavar="PATH", help="write a standalone animated page instead of serving it")
    view.add_argument("--duration", type=float, default=4.0)
    view.set_defaults(func=_view)
    ben = sub.add_parser("bench", help="benchmarks")
    ben.add_argument("what", choices=["tick", "solvers"])
    ben.add_argument("--plot", metavar="PNG", help="solvers: write a bar chart")
    ben.add_argument("--json", metavar="PATH")
    ben.add_argument("--states", type=int, default=400, help="states sampled from a closed-loop run")
    ben.add_argument("--repeats", type=int, default=3)
    ben.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except GaussQPError as exc:
        print(f"gaussqp: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

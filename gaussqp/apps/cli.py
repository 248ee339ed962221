"""The ``gaussqp`` command line: ``reproduce`` (the paper's evaluation, Example 1, Table 1 over seeds),
``run`` (a scenario file), ``sweep`` (a scenario over varied keys and seeds, on Dask), ``plot``
(a saved run), ``view`` (Meshcat scenes) and ``bench`` (tick cost, QP backends, whole-body, the sweep's overhead)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from ..errors import GaussQPError, ScenarioError
from .names import VIEWS, scenario_files, tomllib, view_name


def _write_json(path: str | None, payload) -> None:
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(payload, indent=2))
        print(f"wrote {path}")


#: The figure formats ``--plot`` and ``--out`` write (matplotlib's, by the file's suffix).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _unused(args: argparse.Namespace) -> None:
    """A one-line error for an option the command would ignore."""
    if args.command == "reproduce":
        if args.seeds is not None and args.quick:
            raise ScenarioError("--quick does not apply with --seeds (each seed runs two full cycles); drop one")
        if args.case == "example1" and (args.plot or args.seeds is not None):
            raise ScenarioError("example1 takes --quick and --json; --plot and --seeds are for table1")
    if args.command == "run" and args.list and args.scenario is not None:
        raise ScenarioError(f"run --list takes no scenario (got {args.scenario!r})")


def _outputs(args: argparse.Namespace) -> dict[str, tuple[str, bool]]:
    """The paths this command will write, by option: ``{option: (path, is_folder)}``."""
    out = {f"--{key}": (getattr(args, key), False) for key in ("json", "save", "html", "plot", "out")
           if getattr(args, key, None) is not None}
    if args.command == "sweep" or (args.command == "reproduce" and args.seeds is not None):
        out["--store"] = (args.store, False)
    if args.command == "reproduce" and args.seeds is None and args.case == "table1" and not args.no_figures:
        out["--figures"] = (args.figures, True)
    return out


def _check_writable(outputs: dict[str, tuple[str, bool]]) -> None:
    """Fail in one line, before a long run, on an output that cannot be written: a folder where a
    file goes (or a file where a folder goes), or a place this process cannot write (tried by
    opening the file for appending, or a scratch file in the folder, removed at once). Leaves
    nothing behind but missing parent folders (as the run would make)."""
    import tempfile

    for option, (name, folder) in outputs.items():
        if not str(name).strip():
            raise ScenarioError(f"{option}: an empty path")
        if option in ("--plot", "--out") and Path(name).suffix.lower() not in FIGURE_SUFFIXES:
            raise ScenarioError(f"{option} {name}: a figure is written as {', '.join(FIGURE_SUFFIXES)}")
        path = Path(name)
        if path.exists() and path.is_dir() != folder:
            raise ScenarioError(f"{option} {name}: is a {'file' if folder else 'folder'}, "
                                f"a {'folder' if folder else 'file'} is needed here")
        try:
            (path if folder else path.parent).mkdir(parents=True, exist_ok=True)
            if path.is_file():
                with path.open("ab"):
                    pass
            else:
                with tempfile.TemporaryFile(dir=path if folder else path.parent):
                    pass
        except OSError as exc:
            raise ScenarioError(f"{option} {name}: cannot be written ({exc.strerror or exc})") from None


def _reproduce(args: argparse.Namespace) -> int:
    from . import evaluation

    if args.seeds is not None:
        return _study(args)
    if args.case == "example1":
        rows = evaluation.example1(duration=3.0 if args.quick else 10.0)
        print("Example 1: two prismatic links, task x = q1 + q2; internal coordinate s = (q1 - q2)/2")
        print(f"{'target':<13} {'start':<22} {'N':<5} {'law':<20} {'s final [m]':>12} {'max |s| [m]':>11} {'ṡ final [m/s]':>13} "
              f"{'task RMS [m]':>13}")
        for r in rows:
            print(f"{r['target']:<13} {r['start']:<22} {r['metric']:<5} {r['law']:<20} "
                  f"{r['internal_final_m']:>12.4g} {r['internal_max_abs_m']:>11.3g} {r['internal_velocity_final']:>13.3g} "
                  f"{r['task_rms_m']:>13.3g}")
        _write_json(args.json, rows)
        return 0
    writes = ([f"figures to {args.figures}/"] if not args.no_figures else []) + ([f"JSON to {args.json}"] if args.json else [])
    print(f"reproduce: Table 1 and the armature case; writing {', '.join(writes) or 'nothing (text only)'}", flush=True)
    runs = evaluation.reproduce(quick=args.quick, progress=not args.no_progress)
    print("Table 1 (simulated Panda; paper: Sarcos Master Arm)")
    print(evaluation.table(runs))
    duration = 1.0 if args.quick else evaluation.REACTION_WHEEL_S
    wheel = evaluation.reaction_wheel_case(duration=duration)
    print(f"N = I, 4 s cycle, perfect model, {duration:g} s simulated{' (--quick)' if args.quick else ''} — "
          "why the plant needs rotor armature:")
    for row in wheel:
        if row["rms_m"] is None:
            when = row.get("diverged_at_s")
            print(f"  armature {row['armature_kg_m2']:g} kg·m²: the wrist runs away and the closed loop fails"
                  + (f" at t = {when:.3f} s" if when is not None else "") + f" — {row['diverged'].splitlines()[0]}")
        else:
            print(f"  armature {row['armature_kg_m2']:<3g} kg·m²: max |q̇7| = {row['max_abs_v7']:.3g} rad/s, "
                  f"final |q7 − q7_rest| = {row['final_q7_offset']:.3g} rad, hand RMS = {1e3 * row['rms_m']:.3g} mm")
    if not args.no_figures:
        from .plots import write_figures

        for path in write_figures(runs, Path(args.figures)):
            print(f"wrote {path}")
    _write_json(args.json, [r.row() for r in runs] + wheel)
    return 0


def _study(args: argparse.Namespace) -> int:
    """``reproduce --seeds N``: Table 1 as distributions over model-error seeds (on the sweep)."""
    import time

    from . import sweep

    if args.case != "table1":
        raise ScenarioError("--seeds applies to table1 (the model error's seed), not to example1")
    specs = sweep.study_plan(args.seeds)
    start = time.perf_counter()
    results = sweep.run_specs(specs, args.store, args.workers, args.scheduler, progress=not args.no_progress)
    wall = time.perf_counter() - start
    table = sweep.study_table(specs, results)
    print(sweep.format_study(table))
    print(f"{len(specs)} runs in {args.store} ({wall:.0f} s wall for the runs not stored before)")
    if args.plot:
        print(f"wrote {sweep.plot_study(specs, results, args.plot)}")
    _write_json(args.json, {"table": table, "runs": len(specs), "wall_s": wall, "store": str(args.store)})
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import time

    from . import sweep

    sets = [sweep.parse_set(s) for s in args.set or []]
    specs = sweep.plan(args.scenario, sets, args.seeds)
    print(f"sweep {specs[0].scenario}: {len(specs)} runs "
          f"({' × '.join(f'{len(v)} {k}' for k, v in sets) or 'one configuration'}"
          f"{f' × {args.seeds} seeds' if args.seeds else ''}), store {args.store}: "
          f"{sweep.stored(specs, args.store)} stored already", flush=True)
    start = time.perf_counter()
    results = sweep.run_specs(specs, args.store, args.workers, args.scheduler, progress=not args.no_progress)
    summary = sweep.summarise(specs, results)
    print(sweep.format_summary(summary))
    print(f"{time.perf_counter() - start:.1f} s wall")
    if args.plot:
        print(f"wrote {sweep.plot(specs, results, args.plot, args.plot_metric)}")
    _write_json(args.json, summary)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from . import bench

    if args.what == "tick":
        rows = bench.bench_tick(n_states=args.states, repeats=args.repeats)
        print(bench.format_tick(rows))
    elif args.what == "startup":
        report = bench.bench_startup(repeats=args.repeats)
        print(bench.format_startup(report))
        _write_json(args.json, report)
        return 0
    elif args.what == "sweep":
        report = bench.bench_sweep(n_runs=args.runs, duration=args.seconds or 12.0, repeats=args.repeats)
        print(bench.format_sweep(report))
        _write_json(args.json, report)
        return 0
    elif args.what == "sim":
        report = bench.bench_sim(seconds=args.seconds or 3.0, repeats=args.repeats)
        print(bench.format_sim(report))
        _write_json(args.json, report)
        return 0
    elif args.what == "plants":
        report = bench.bench_plants(seconds=args.seconds or bench.PLANTS_SECONDS, scenarios=args.scenario)
        print(bench.format_plants(report))
        _write_json(args.json, report)
        return 0
    elif args.what == "whole-body":
        rows = bench.bench_whole_body(n_states=min(args.states, 200), repeats=args.repeats,
                                      variants=tuple(args.variant) if args.variant else None)
        print(bench.format_whole_body(rows))
    else:
        rows = bench.bench_solvers(n_states=min(args.states, 200), repeats=args.repeats)
        print(bench.format_solvers(rows))
        if args.plot:
            bench.plot_solvers(rows, Path(args.plot))
            print(f"wrote {args.plot}")
    _write_json(args.json, rows)
    return 0


def _run(args: argparse.Namespace) -> int:
    if args.list:
        for path in scenario_files():
            print(f"{path.stem:<24} {_description(path)}")
        return 0
    import numpy as np

    from .scenario import load_scenario

    if args.scenario is None:
        raise ScenarioError("name a scenario file or a shipped scenario (gaussqp run --list)")
    from .plants import scenario_on

    # mujoco: the same robot, floor and soles, stepped by MuJoCo (a closed chain or a Surface refused here)
    scenario = scenario_on(load_scenario(args.scenario), args.plant)
    result = scenario.run(duration=args.duration, progress=not args.no_progress)
    ctrl = scenario.controller
    print(f"{scenario.name}: {scenario.plant.name}, metric {ctrl.metric.name}, solver {ctrl.solver}, "
          f"{result.t[-1] + result.meta['control_dt']:g} s simulated at {result.realtime_factor:.1f}× real time")
    print("  RMS error of each task: over time, of its error vector's norm ‖x_d − x‖ (all its axes or joints together)")
    for task in ctrl.tasks:
        print(f"  task {task.name!r}: RMS error {result.rms_errors[task.name]:.4g} {task.unit}")
    relaxed = result.ticks.get("relaxed")
    if relaxed is not None and relaxed.any():
        where = result.t[relaxed]
        print(f"  relaxed (hard tasks made soft: the bounds could not all be met with them) on {int(relaxed.sum())} "
              f"ticks, from t = {where[0]:.3f} s to {where[-1]:.3f} s")
    unit = scenario.controller.robot.actuator_unit
    print(f"  |u| max {np.abs(result.u).max():.4g} {unit}, u in [{result.u.min():.4g}, {result.u.max():.4g}] {unit}")
    report = None
    if scenario.legged:
        from ..sim import contact_report

        report = contact_report(result, scenario.plant)
        for sole, r in report["soles"].items():
            margin = "—" if r["min_cop_margin_m"] is None else f"{round(1e3 * r['min_cop_margin_m'], 1) + 0.0:.1f} mm"
            if r["min_cop_margin_support_m"] is not None:
                margin += f" ({round(1e3 * r['min_cop_margin_support_m'], 1) + 0.0:.1f} mm while supporting)"
            kind = "foot" if r["contact_points"] == 1 else "sole"
            print(f"  {kind} {sole!r}: loaded {r['loaded_share']:.0%} of the run, min normal force "
                  f"{r['min_normal_force_n']:.1f} N, max slip {1e3 * r['max_slip_m']:.3f} mm, min CoP margin {margin}")
        print(f"  fell: {'YES' if report['fell'] else 'no'} (lowest base height {report['min_base_height_m']:.3f} m)")
    walk = None if scenario.walk is None else scenario.walk.report(result, scenario.plant)
    if walk is not None:
        print(f"  walk: {walk['steps_completed']} of {walk['steps_planned']} steps landed where planned, "
              f"{walk['distance_m']:.2f} m at {walk['mean_speed_mps']:.3f} m/s; CoM {1e3 * walk['com_rms_m']:.2f} mm RMS "
              f"from the pattern, ZMP {1e3 * walk['zmp_rms_m']:.1f} mm RMS; largest one-tick torque change away from "
              f"contact changes {walk['max_torque_jump']:.3g} {unit}; tick {1e6 * walk['tick_median_s']:.0f} µs (median)")
    elif "max_lateral_velocity_mps" in result.meta:  # a nonholonomic base (constraints.DifferentialDrive)
        base = result.meta["base"]
        print(f"  base: drove {base['distance_m']:.2f} m, turned {base['turn_rad']:.2f} rad; largest velocity across "
              f"its wheels {result.meta['max_lateral_velocity_mps']:.2g} m/s")
    elif not scenario.legged and result.closure_gap is not None and result.constraint_forces is not None:
        print(f"  loop closure: largest gap {result.closure_gap.max():.3g} m, "
              f"largest constraint force {np.abs(result.constraint_forces).max():.3g} N")
    if args.save:
        print(f"wrote {result.save(args.save)}")
    _write_json(args.json, {"scenario": scenario.name, "rms_errors": result.rms_errors,
                            "realtime_factor": result.realtime_factor, "contacts": report,
                            **({} if walk is None else {"walk": walk}), **result.meta})
    return 0


def _plot(args: argparse.Namespace) -> int:
    from ..log import load_log
    from .plots import log_overview

    log = load_log(args.log)
    print(f"wrote {log_overview(log, args.out)} ({len(log['t'])} ticks of {args.log})")
    return 0


def _view(args: argparse.Namespace) -> int:
    import time

    from . import demos

    scene, result = demos.build(args.name, duration=args.duration, plant=args.plant)
    units = result.meta.get("task_units", {})
    print(f"{args.name}: {result.t[-1] + result.meta['control_dt']:g} s simulated"
          f"{' in MuJoCo' if args.plant == 'mujoco' else ''}; RMS over time of each task's "
          "error norm ‖x_d − x‖: "
          + ", ".join(f"{k} {v:.3g} {units.get(k, '')}".rstrip() for k, v in result.rms_errors.items()))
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


DESCRIPTION = """gaussqp: robot control as the least motor effort under a metric N that meets the task
exactly (Peters, Mistry, Udwadia, Cory, Nakanishi & Schaal 2005), in closed form or as a QP."""


def _description(path: Path) -> str:
    try:
        return str(tomllib.loads(path.read_text()).get("description", ""))
    except (OSError, ValueError):
        return ""


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _view_arg(text: str) -> str:
    try:
        return view_name(text)
    except ScenarioError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


#: The most runs one ``--seeds`` may ask for (a plan is made and checked before anything runs).
MAX_SEEDS = 10_000


def _seeds(text: str) -> int:
    value = _count(text)
    if value > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"at most {MAX_SEEDS} seeds per command, got {value}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _cluster_options(parser: argparse.ArgumentParser, store: str) -> None:
    parser.add_argument("--store", default=store, metavar="PATH", help="SQLite file of the runs (resumes from it)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count, metavar="K", help="worker processes of a local Dask cluster "
                       "(default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors in one line, as every other error: ``gaussqp run: error: …
    (gaussqp run --help)``, exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``gaussqp`` argument parser (every sub-command, its options and their defaults)."""
    from .. import __version__

    fmt = argparse.ArgumentDefaultsHelpFormatter
    parser = _Parser(prog="gaussqp", description=DESCRIPTION, formatter_class=fmt)
    parser.add_argument("--version", action="version", version=f"gaussqp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    rep = sub.add_parser("reproduce", formatter_class=fmt, help="re-run the paper's evaluation or its Example 1",
                         description="table1: the figure-eight at 8 s and 4 s per cycle, laws (29) N = M^-2, (30) "
                         "N = M^-1 and (31) N = I, perfect and perturbed model; prints Table 1 in millimetres beside "
                         "the paper's, the armature (reaction-wheel) case, writes Figs. 2-4. example1: the paper's "
                         "two prismatic links, bare Theorem 1 against a joint-space stabiliser.")
    rep.add_argument("case", nargs="?", choices=["table1", "example1"], default="table1",
                     help="table1 = Table 1 and Figs. 2-4; example1 = the paper's Example 1")
    rep.add_argument("--quick", action="store_true", help="short runs for a smoke test: half a cycle per row")
    rep.add_argument("--json", metavar="PATH", help="also write every number as JSON to PATH")
    rep.add_argument("--figures", metavar="DIR", default="gaussqp-figures", help="folder for the PNG figures")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    rep.add_argument("--no-progress", action="store_true",
                     help="no progress bars (they are off anyway when stderr is not a terminal)")
    rep.add_argument("--seeds", type=_seeds, metavar="N",
                     help="table1 over N model-error seeds (3 metrics x 2 cycles x N runs on Dask, "
                     "tasks/table1.toml): distributions, the paper's ordering's frequency, paired tests")
    _cluster_options(rep, "reproduce.sqlite")
    rep.add_argument("--plot", metavar="PNG", help="with --seeds: box plot of the RMS per metric and cycle")
    rep.set_defaults(func=_reproduce)
    swp = sub.add_parser("sweep", formatter_class=fmt, help="run a scenario over varied keys and seeds, on Dask",
                         description="The Cartesian product of every --set KEY=V1,V2,... (any scenario key: "
                         "controller.metric, tasks.NAME.kp, tasks.NAME.target.period, robot.perturbed.mass, "
                         "simulation.duration, controller.solver, ...) and of --seeds N model-perturbation seeds "
                         "(robot.perturbed.seed = 0..N-1). Every value is checked by the scenario loader before "
                         "anything runs. Runs go to a Dask LocalCluster (--workers) or an existing scheduler; each "
                         "result is written to the SQLite store as it finishes, so the same command resumes an "
                         "interrupted sweep. Prints mean, std, median and 95 % intervals (the mean's by bootstrap) per "
                         "combination and "
                         "paired comparisons (Wilcoxon signed-rank) on the same seeds.")
    swp.add_argument("scenario", help="a .toml file, or the name of a shipped scenario (gaussqp run --list)")
    swp.add_argument("--set", action="append", metavar="KEY=V1,V2", help="a key and its values (repeatable)")
    swp.add_argument("--seeds", type=_seeds, metavar="N", help="vary the model-error seed over 0..N-1")
    _cluster_options(swp, "sweep.sqlite")
    swp.add_argument("--json", metavar="PATH", help="write the summary as JSON")
    swp.add_argument("--no-progress", action="store_true",
                     help="no progress (a bar on a terminal, else a line per 10 %% of the runs)")
    swp.add_argument("--plot", metavar="PNG", help="box plot of --plot-metric per combination")
    swp.add_argument("--plot-metric", default="rms_m", choices=["rms_m", "max_error_m", "max_torque_ratio",
                                                                "qp_share", "wall_s"], help="metric of the box plot")
    swp.set_defaults(func=_sweep)
    run = sub.add_parser("run", formatter_class=fmt, help="simulate a scenario file (tasks/*.toml)",
                         description="Simulate a declarative scenario: a .toml path, or a shipped scenario by name "
                         "(gaussqp run --list). Prints each task's RMS error and the torque range.")
    run.add_argument("scenario", nargs="?", help="a .toml file, or the name of a shipped scenario (e.g. figure_eight)")
    run.add_argument("--list", action="store_true", help="list the shipped scenarios and exit")
    run.add_argument("--duration", type=_positive, metavar="S", help="simulated seconds (default: the file's)")
    run.add_argument("--plant", choices=["scenario", "mujoco"], default="scenario",
                     help="scenario = the file's plant (gaussqp's own); mujoco = the same robot and floor stepped by "
                     'MuJoCo (pip install "gaussqp[mujoco]")')
    run.add_argument("--json", metavar="PATH", help="write the RMS errors and run settings as JSON")
    run.add_argument("--save", metavar="NPZ", help="write the logs (t, q, v, u, task positions and targets)")
    run.add_argument("--no-progress", action="store_true",
                     help="no progress bar (off anyway when stderr is not a terminal)")
    run.set_defaults(func=_run)
    plot = sub.add_parser("plot", formatter_class=fmt, help="plot a saved run (gaussqp run NAME --save LOG)",
                          description="The first pictures of a run saved by `gaussqp run NAME --save LOG` (or "
                          "SimulationResult.save / Log.save): each task's error, every actuator's command over its "
                          "bound, each contact's normal force, the active rows and each tick's compute time.")
    plot.add_argument("log", metavar="LOG", help="a .npz log")
    plot.add_argument("--out", metavar="PNG", required=True, help="the figure to write")
    plot.set_defaults(func=_plot)
    view = sub.add_parser("view", formatter_class=fmt, help="simulate a scene and watch it in Meshcat",
                          description="Simulate a scene, then serve it in Meshcat's live viewer (the URL is printed; "
                          "Ctrl-C stops it) or, with --html, write a standalone page with the motion animated.")
    view.add_argument("name", type=_view_arg, metavar="VIEW",
                      help="one of " + ", ".join(VIEWS) + " (figure-eight and figure_eight are the same name). "
                      + "; ".join(f"{k}: {v}" for k, v in VIEWS.items()) + " (the humanoids with each sole's "
                      "contact force and the CoM's ground projection over the support polygon)")
    view.add_argument("--html", metavar="PATH", help="write a standalone animated page to PATH instead of serving")
    view.add_argument("--duration", type=_positive, default=None, metavar="S",
                      help="simulated seconds (default: 4 for the arms, the scenario's own for Talos, go2 and the acrobot)")
    view.add_argument("--plant", choices=["scenario", "mujoco"], default="scenario",
                      help="scenario = the scene's own plant; mujoco = the same robot and floor stepped by MuJoCo, drawn "
                      "from its log (five_bar, wall and diff_drive refused: a loop closure, a Surface, a nonholonomic base)")
    view.set_defaults(func=_view)
    ben = sub.add_parser("bench", formatter_class=fmt, help="benchmarks: tick cost, QP backends",
                         description="tick: µs per control tick per metric against the Pinocchio floor on the same "
                         "states, and the simulation's real-time factor. solvers: every QP backend, auto and the "
                         "closed form on three problems (µs per tick, QP share, iterations, accuracy, failures). "
                         "whole-body: Talos scenarios — the CoM sway weighted and with strict priorities, the step "
                         "(one sole, bounds binding), the reach with 3 and 4 levels, the walk: µs per tick (median, p99, "
                         "max) and its parts against the Pinocchio floor, the share of ticks with an active inequality, "
                         "active-set changes per level and tick, the largest one-tick torque change, QP size, CoM RMS, "
                         "min normal force. sweep: "
                         "12 simulations in a plain loop and on Dask with 1 and 2 workers. sim: the real-time factor of an "
                         "arm and two humanoid scenarios on their own plant and on MuJoCo. plants: every shipped "
                         "scenario on its own plant and on MuJoCo — each task's RMS error on both and the difference, "
                         "whether it fell, the real-time factor, or why MuJoCo refused it.")
    ben.add_argument("what", choices=["tick", "solvers", "whole-body", "sweep", "startup", "sim", "plants"],
                     help="tick = control-tick cost; solvers = QP backends; whole-body = Talos scenarios, "
                     "weighted and strict priorities (--variant to pick); sweep = the sweep's per-run overhead against a plain "
                     "loop, and its speed-up from 1 to 2 workers; startup = seconds to import gaussqp, to print --help, "
                     "to a first use, and the first import after an install (the kernels' compile); sim = simulated seconds per "
                     "wall second per scenario and plant (own, MuJoCo); plants = every shipped scenario on both plants, "
                     "compared")
    ben.add_argument("--plot", metavar="PNG", help="solvers: also write a bar chart")
    ben.add_argument("--variant", action="append", metavar="NAME",
                     help="whole-body: only this variant (repeatable; default all: weighted, priorities, step, "
                     "reach-3-levels, reach-4-levels, walk)")
    ben.add_argument("--json", metavar="PATH", help="write the rows as JSON")
    ben.add_argument("--states", type=_count, default=400, help="states sampled from a closed-loop run")
    ben.add_argument("--repeats", type=_count, default=3, help="timing passes over the states (median reported)")
    ben.add_argument("--runs", type=_count, default=12, help="sweep: simulations timed each way")
    ben.add_argument("--seconds", type=_positive, metavar="S",
                     help="sweep, sim, plants: simulated seconds per run (default: sweep 12, sim 3, plants 3 or the "
                     "scenario's own when shorter)")
    ben.add_argument("--scenario", action="append", metavar="NAME",
                     help="plants: only this shipped scenario (repeatable; default every one of gaussqp run --list)")
    ben.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; a :class:`~gaussqp.GaussQPError` becomes a one-line message and exit
    code 2, Ctrl-C a one-line note (what a sweep has stored, how to resume) and exit code 130;
    output piped into a reader that stops early (``gaussqp run --list | head``) ends quietly."""
    args = build_parser().parse_args(argv)
    try:
        _unused(args)
        _check_writable(_outputs(args))
        return args.func(args)
    except GaussQPError as exc:
        print(f"gaussqp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gaussqp: interrupted{_resume_note(args)}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 0
    except OSError as exc:  # writing an output after the run (a full disk, a vanished folder)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"gaussqp: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


def console() -> None:
    """The ``gaussqp`` program: :func:`main`, and after Ctrl-C an exit that skips the interpreter's
    shutdown hooks (a Dask cluster interrupted while starting leaves one that would print a
    traceback after the one-line note)."""
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


def _resume_note(args: argparse.Namespace) -> str:
    """For a command with a store: how many runs it holds, and that the same command resumes."""
    if "--store" not in _outputs(args) or not Path(args.store).is_file():
        return ""
    from .sweep import RunStore

    store = RunStore(args.store)
    try:
        return f"; {len(store.keys())} runs stored in {args.store}, rerun the same command to resume"
    finally:
        store.close()


if __name__ == "__main__":
    console()

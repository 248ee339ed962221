"""Studies at scale: a scenario run over the Cartesian product of varied keys and model-error
seeds, on Dask, each result stored as it finishes (SQLite), resumable, then summarised.

The flow: :func:`plan` (the runs, validated by the scenario loader before anything runs) →
:func:`execute` (``distributed.Client.submit`` per run not yet in the store; results written by
this process as they complete, so the store has one writer) → :func:`summarise` (per combination
of the non-seed keys: mean, standard deviation, median, 95 % intervals over the seeds (the mean's by bootstrap); paired
comparisons on the same seeds with the Wilcoxon signed-rank test).

A run is a pure function of the scenario file's text and its overrides (the seed is one of
them): its result does not depend on the number of workers or on which one ran it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import sqlite3
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import GaussQPError, ScenarioError

#: The key ``--seeds N`` varies: the seed of the controller model's perturbation.
SEED_KEY = "robot.perturbed.seed"
#: Metrics every run stores (besides per-task RMS errors), and their units.
METRICS = {"rms_m": "m", "max_error_m": "m", "max_torque_ratio": "", "qp_share": "", "wall_s": "s"}
_LISTS = ("tasks", "constraints", "contacts", "pushes", "events")


# -- the plan ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One run: the scenario's text and the values it overrides (dotted keys, in order)."""

    scenario: str  #: file name (for messages and the store)
    text: str  #: the scenario file's contents (workers need no access to the file)
    overrides: tuple[tuple[str, object], ...]

    @property
    def key(self) -> str:
        """Hash of the configuration: the file's contents and every override, seed included."""
        blob = json.dumps({"scenario": hashlib.sha256(self.text.encode()).hexdigest(),
                           "set": [[k, v] for k, v in self.overrides]}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    @property
    def seed(self) -> int | None:
        """The model-perturbation seed this run uses, if ``--seeds`` varies it."""
        seed = next((v for k, v in self.overrides if k == SEED_KEY), None)
        return None if seed is None else int(seed)  # type: ignore[call-overload]

    @property
    def group(self) -> tuple[tuple[str, object], ...]:
        """The overrides other than the seed: runs of one group differ only by their seed."""
        return tuple((k, v) for k, v in self.overrides if k != SEED_KEY)


def parse_value(text: str):
    """A ``--set`` value as TOML (``4.0``, ``true``, ``"M^-1"``, ``[1, 2]``), else the bare text."""
    from .scenario import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def _split_values(text: str) -> list[str]:
    """``V1,V2,…`` split on commas outside brackets and quotes."""
    parts, depth, quote, cur = [], 0, None, ""
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        cur += ch
    parts.append(cur)
    return [p.strip() for p in parts]


def parse_set(option: str) -> tuple[str, list]:
    """``KEY=V1,V2,…`` → ``(KEY, [values])``; :class:`ScenarioError` if malformed."""
    key, sep, values = option.partition("=")
    key = key.strip()
    if not sep or not key or not values.strip():
        raise ScenarioError(f"--set {option!r}: expected KEY=V1,V2,… (e.g. controller.metric=M^-2,M^-1,I)")
    out = [parse_value(v) for v in _split_values(values)]
    if any(v == "" for v in out):
        raise ScenarioError(f"--set {option!r}: an empty value")
    seen = [json.dumps(v, sort_keys=True) for v in out]
    twice = sorted({v for v in seen if seen.count(v) > 1})
    if twice:
        raise ScenarioError(f"--set {option!r}: value(s) {', '.join(twice)} given twice (each run would be made once)")
    return key, out


def apply(data: dict, key: str, value) -> None:
    """Set dotted ``key`` in the scenario tables ``data``: sections and tables by name, entries of
    ``[[tasks]]`` (and the other arrays) by their ``name`` or their index — ``tasks.hand.kp``,
    ``tasks.0.target.period``, ``robot.perturbed.mass`` (a missing table is created; whether its
    keys are valid is the scenario loader's to say)."""
    parts = key.split(".")
    if any(not p for p in parts):
        raise ScenarioError(f"--set {key!r}: empty part in the key")
    node, path = data, []
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            names = [e.get("name") for e in node if isinstance(e, dict)]
            idx = names.index(part) if part in names else int(part) if part.isdigit() else None
            if idx is None or idx >= len(node):
                raise ScenarioError(f"--set {key!r}: no entry {part!r} in [[{'.'.join(path)}]] "
                                    f"(names {[n for n in names if n]}, or an index below {len(node)})")
            if last:
                node[idx] = value
                return
            node = node[idx]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                return
            if part not in node:
                if i == 0 and part in _LISTS:
                    raise ScenarioError(f"--set {key!r}: the scenario has no [[{part}]]")
                node[part] = {}
            node = node[part]
        else:
            raise ScenarioError(f"--set {key!r}: {'.'.join(path)} is a value ({node!r}), not a table")
        path.append(part)


def configure(text: str, overrides) -> dict:
    """The scenario's tables with ``overrides`` applied (the file itself untouched)."""
    from .scenario import tomllib

    data = tomllib.loads(text)
    for key, value in overrides:
        apply(data, key, value)
    return data


def plan(scenario: str | Path, sets: list[tuple[str, list]], seeds: int | None = None) -> list[RunSpec]:
    """The runs: the Cartesian product of every ``(key, values)`` in ``sets`` and, with ``seeds``,
    of the model-perturbation seeds ``0 … seeds − 1``. Every value is checked by building the
    scenario with it (the loader's own validation, naming file, section and key) before any run."""
    from .scenario import read_scenario

    path, _ = read_scenario(scenario)
    text = path.read_text(encoding="utf-8")
    keys = [k for k, _ in sets]
    if len(set(keys)) != len(keys):
        raise ScenarioError(f"--set: a key given twice ({keys})")
    if SEED_KEY in keys and seeds is not None:
        raise ScenarioError(f"--seeds varies {SEED_KEY}; do not also --set it")
    axes = list(sets)
    if seeds is not None:
        if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
            raise ScenarioError(f"--seeds must be a positive integer, got {seeds!r}")
        axes.append((SEED_KEY, list(range(seeds))))
    for key, values in axes:  # each value alone (then the first combination) through the loader
        for value in values[:1] if key == SEED_KEY else values:
            _check(path, text, ((key, value),), f"--set {key}={value!r}")
    specs = [RunSpec(path.name, text, tuple(zip([k for k, _ in axes], combo)))
             for combo in itertools.product(*[v for _, v in axes])]
    _check(path, text, specs[0].overrides, "the first combination")
    if seeds is not None:
        pert = configure(text, specs[0].overrides).get("robot", {}).get("perturbed", {})
        if not any(float(pert.get(k, 0.0)) > 0 for k in ("mass", "com", "inertia")):
            raise ScenarioError(f"--seeds varies the model error's seed, but {path.name} has no model error: give "
                                "[robot].perturbed mass/com/inertia (or --set robot.perturbed.mass=0.2)")
    return specs


def _check(path: Path, text: str, overrides, what: str) -> None:
    from .scenario import scenario_from_data

    try:
        scenario_from_data(path, configure(text, overrides))
    except GaussQPError as exc:
        raise (exc if str(exc).startswith("--set") else type(exc)(f"{what}: {exc}")) from None


# -- one run (on a worker) -----------------------------------------------------------------------
def versions() -> dict:
    """gaussqp's version and its numerical dependencies' (stored with every run)."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {"python": sys.version.split()[0]}
    for dist in ("gaussqp", "pin", "numpy", "numba", "scipy", "daqp", "dask", "distributed"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = None
    return out


def run_one(spec: RunSpec) -> dict:
    """Build and simulate one configuration; its metrics, or the error it raised (never raises)."""
    from ..sim import contact_report
    from .scenario import scenario_from_data

    start = time.perf_counter()
    try:
        scenario = scenario_from_data(Path(spec.scenario), configure(spec.text, spec.overrides))
        result = scenario.run()
        first = next(iter(result.task_position))
        err = np.linalg.norm(result.task_target[first] - result.task_position[first], axis=1)
        robot = scenario.plant
        hi, lo = robot.u_max, robot.u_min
        ratio = np.maximum(np.where(np.isfinite(hi), result.u / hi, 0.0), np.where(np.isfinite(lo), result.u / lo, 0.0))
        metrics = {"rms_m": result.rms_task_error, "max_error_m": float(err.max()),
                   "max_torque_ratio": float(ratio.max()), "qp_share": result.meta["qp_share"],
                   "rms_by_task": result.rms_errors, "realtime_factor": result.realtime_factor,
                   "sim_wall_s": result.wall_s}
        if scenario.legged:
            report = contact_report(result, scenario.plant)
            metrics["fell"] = bool(report["fell"])
        status, error = "ok", None
    except Exception as exc:  # a failed run is a result (stored with its message), not the sweep's end
        metrics, status, error = {}, "error", f"{type(exc).__name__}: {exc}"
    metrics["wall_s"] = time.perf_counter() - start
    return {"key": spec.key, "status": status, "error": error, "metrics": metrics, "versions": versions()}


# -- the store -----------------------------------------------------------------------------------
class RunStore:
    """SQLite file with one table ``runs``: one row per run, keyed by its configuration's hash."""

    SCHEMA = """CREATE TABLE IF NOT EXISTS runs (
        key TEXT PRIMARY KEY, scenario TEXT NOT NULL, config TEXT NOT NULL, seed INTEGER,
        status TEXT NOT NULL, error TEXT, metrics TEXT NOT NULL, wall_s REAL, versions TEXT NOT NULL,
        finished TEXT NOT NULL)"""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(self.path)
            foreign = {name for (name,) in self._db.execute("SELECT name FROM sqlite_master WHERE type='table'")} - {"runs"}
            self._db.execute(self.SCHEMA)
            columns = [row[1] for row in self._db.execute("PRAGMA table_info(runs)")]
            self._db.commit()
        except sqlite3.DatabaseError as exc:
            raise ScenarioError(f"store {self.path}: not a gaussqp sweep store ({exc})") from None
        expected = ["key", "scenario", "config", "seed", "status", "error", "metrics", "wall_s", "versions", "finished"]
        if columns != expected or foreign:
            self._db.close()
            raise ScenarioError(f"store {self.path}: not a gaussqp sweep store (tables {sorted(foreign | {'runs'})}, "
                                f"runs columns {columns}); give another --store")

    def keys(self) -> set[str]:
        """Keys of every stored run."""
        return {k for (k,) in self._db.execute("SELECT key FROM runs")}

    def put(self, spec: RunSpec, result: dict) -> bool:
        """Store a finished run; False if the store has it already (a run is never stored twice)."""
        cur = self._db.execute(
            "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (spec.key, spec.scenario, json.dumps(dict(spec.overrides)), spec.seed, result["status"], result["error"],
             json.dumps(result["metrics"]), result["metrics"].get("wall_s"), json.dumps(result["versions"]),
             time.strftime("%Y-%m-%dT%H:%M:%S")))
        self._db.commit()
        return cur.rowcount == 1

    def results(self, specs: list[RunSpec]) -> dict[str, dict]:
        """Stored rows of ``specs`` by key: ``status``, ``error``, ``metrics``."""
        want = {s.key for s in specs}
        rows = self._db.execute("SELECT key, status, error, metrics, finished FROM runs")
        return {k: {"status": st, "error": er, "metrics": json.loads(m), "finished": f}
                for k, st, er, m, f in rows if k in want}

    def close(self) -> None:
        """Close the database."""
        self._db.close()


# -- execution on Dask ---------------------------------------------------------------------------
@dataclass
class Progress:
    """Runs done / total and an ETA: a tqdm bar on a terminal, a line per 10 % otherwise."""

    total: int
    done: int = 0
    start: float = field(default_factory=time.perf_counter)
    _bar: Any = None
    _shown: int = -1

    def __post_init__(self) -> None:
        if sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, unit="run", desc="sweep")

    def step(self) -> None:
        """One run done."""
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
            return
        decile = 10 * self.done // max(self.total, 1)
        if decile != self._shown:
            self._shown = decile
            elapsed = time.perf_counter() - self.start
            eta = elapsed / self.done * (self.total - self.done)
            print(f"sweep: {self.done}/{self.total} runs, {elapsed:.0f} s elapsed, ETA {eta:.0f} s",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()


def client_for(workers: int | None = None, scheduler: str | None = None):
    """A ``distributed.Client``: on the cluster at ``scheduler`` (``tcp://host:port``), or on a
    ``LocalCluster`` of ``workers`` single-threaded worker processes (default: one per core)."""
    import logging
    import os

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError, TypeError) as exc:  # (ValueError: a malformed address)
            raise ScenarioError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    n = workers or os.cpu_count() or 1
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ScenarioError(f"--workers must be a positive integer, got {workers!r}")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster)


def _quiet_shutdown() -> None:
    """Runs in each worker just before its cluster closes: a worker's heartbeat can race the
    scheduler's close and log a harmless ``Failed to communicate with scheduler`` traceback
    (dask/distributed#7105), so the closing cluster's workers log only what is critical."""
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def close(client, own_cluster: bool) -> None:
    """Close ``client`` and, when this process made it, its ``LocalCluster`` (workers quietened
    first: see ``_quiet_shutdown``). A cluster at a user's ``--scheduler`` is left running."""
    cluster = getattr(client, "cluster", None) if own_cluster else None
    if cluster is not None:
        try:
            client.run(_quiet_shutdown)
        except (OSError, TimeoutError):  # a worker already gone: nothing left to quieten
            pass
    client.close()
    if cluster is not None:
        cluster.close()


def execute(specs: list[RunSpec], store: RunStore, client, progress: bool = True) -> int:
    """Submit every run the store lacks; store each result as it completes. Returns how many ran."""
    from distributed import as_completed

    have = store.keys()
    todo = list({s.key: s for s in specs if s.key not in have}.values())
    if not todo:
        return 0
    futures = {client.submit(run_one, s, key=f"gaussqp-run-{s.key}", pure=False): s for s in todo}
    bar = Progress(len(todo)) if progress else None
    try:
        for future in as_completed(futures):
            spec = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the run's worker died more often than Dask allows (KilledWorker)
                result = {"status": "error", "error": f"{type(exc).__name__}: {exc}", "metrics": {},
                          "versions": versions()}
            store.put(spec, result)
            if bar:
                bar.step()
    finally:
        if bar:
            bar.close()
    return len(todo)


def stored(specs: list[RunSpec], store: str | Path) -> int:
    """How many of ``specs`` the store already has (they will not run again)."""
    db = RunStore(store)
    try:
        return len(db.keys() & {s.key for s in specs})
    finally:
        db.close()


def run_specs(specs: list[RunSpec], store: str | Path, workers=None, scheduler=None,
              progress: bool = True) -> dict[str, dict]:
    """Execute ``specs`` (those the store lacks) and return every stored result of theirs."""
    db = RunStore(store)
    try:
        if not db.keys() >= {s.key for s in specs}:
            client = client_for(workers, scheduler)
            try:
                execute(specs, db, client, progress)
            finally:
                close(client, own_cluster=scheduler is None)
        return db.results(specs)
    finally:
        db.close()


def sweep(scenario, sets, seeds=None, store: str | Path = "sweep.sqlite", workers=None, scheduler=None,
          progress: bool = True) -> tuple[list[RunSpec], dict[str, dict]]:
    """Plan, execute (on a new LocalCluster or the given scheduler) and read back the results."""
    specs = plan(scenario, sets, seeds)
    return specs, run_specs(specs, store, workers, scheduler, progress)


# -- the summary ---------------------------------------------------------------------------------
#: Resamples of the bootstrap interval of a mean (fixed seed: a summary is reproducible).
BOOTSTRAP_RESAMPLES = 9999


def _stats(values: list[float]) -> dict:
    """Mean, standard deviation, median, ``range95`` (the 2.5th and 97.5th percentiles of the runs)
    and ``ci95_mean``: the 95 % percentile-bootstrap interval of the mean (Efron & Tibshirani 1993,
    ch. 13). Every metric here is positive, and a bootstrap interval of a mean of positive values
    stays inside the values' range, where Student's ``mean ± t·s/√n`` goes below zero on a few
    skewed seeds; with n < 5 seeds the interval is wide and rough, not a guarantee."""
    from scipy import stats

    x = np.asarray(values, dtype=float)
    n = x.size
    out: dict[str, Any] = {"n": n, "mean": float(x.mean()), "median": float(np.median(x))}
    if n > 1 and np.ptp(x) > 0:
        ci = stats.bootstrap((x,), np.mean, confidence_level=0.95, n_resamples=BOOTSTRAP_RESAMPLES,
                             method="percentile", random_state=0).confidence_interval
        out.update(std=float(x.std(ddof=1)), ci95_mean=[float(ci.low), float(ci.high)],
                   range95=[float(np.percentile(x, 2.5)), float(np.percentile(x, 97.5))])
    else:  # one run, or every run alike: no spread to resample
        out.update(std=0.0, ci95_mean=[out["mean"]] * 2, range95=[out["mean"]] * 2)
    return out


def metric_label(metric: str) -> str:
    """A metric's printed name with the unit its values are printed in: ``rms_m`` → ``rms [mm]``
    (stored in metres, printed in millimetres), ``qp_share`` → ``qp_share [1]``, ``wall_s`` →
    ``wall [s]``."""
    unit = METRICS.get(metric, "")
    if unit == "m":
        return f"{metric[:-2]} [mm]"
    if unit:
        return f"{metric.removesuffix('_' + unit)} [{unit}]"
    return f"{metric} [1]"


def _ident(value) -> str:
    """A hashable identity of a TOML value (lists and tables included)."""
    return json.dumps(value, sort_keys=True)


def _without(group: tuple, key: str) -> tuple:
    return tuple((k, v) for k, v in group if k != key)


def _by_seed(specs: list[RunSpec], results: dict[str, dict], key: str, value, rest: tuple) -> dict:
    """Metrics by seed of the successful runs with ``key = value`` and the other keys ``rest``."""
    return {s.seed: results[s.key]["metrics"] for s in specs
            if _ident(dict(s.group)[key]) == _ident(value) and _ident(_without(s.group, key)) == _ident(rest)
            and s.key in results and results[s.key]["status"] == "ok"}


def summarise(specs: list[RunSpec], results: dict[str, dict], metrics=tuple(METRICS)) -> dict:
    """Per group (the non-seed overrides): run counts, failures and :func:`_stats` of each metric
    over the seeds; per varied key, paired comparisons of its values on the seeds both ran."""
    from scipy import stats

    groups: dict[str, tuple[tuple, list[RunSpec]]] = {}
    for s in specs:  # (by identity: a value may be a list, a vector gain)
        groups.setdefault(_ident(s.group), (s.group, []))[1].append(s)
    out_groups = []
    for group, members in groups.values():
        ok = [results[s.key] for s in members if s.key in results and results[s.key]["status"] == "ok"]
        failed = [results[s.key]["error"] for s in members if s.key in results and results[s.key]["status"] != "ok"]
        out_groups.append({"set": dict(group), "runs": len(members), "ok": len(ok), "failed": len(failed),
                           "errors": sorted(set(failed))[:5],
                           "metrics": {m: _stats([r["metrics"][m] for r in ok]) for m in metrics if ok}})
    pairs = []
    keys = list(dict.fromkeys(k for s in specs for k, _ in s.group))
    varied = [k for k in keys if len({_ident(dict(s.group)[k]) for s in specs}) > 1]
    for key in varied:
        values = list({_ident(dict(s.group)[key]): dict(s.group)[key] for s in specs}.values())
        others = list({_ident(_without(s.group, key)): _without(s.group, key) for s in specs}.values())
        for a, b in itertools.combinations(values, 2):
            for rest in others:
                ra, rb = (_by_seed(specs, results, key, x, rest) for x in (a, b))
                seeds = sorted(set(ra) & set(rb))
                if len(seeds) < 2:
                    continue
                for m in ("rms_m", "max_error_m"):
                    d = np.array([ra[s][m] - rb[s][m] for s in seeds])
                    p = float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else 1.0
                    pairs.append({"key": key, "a": a, "b": b, "with": dict(rest), "metric": m, "seeds": len(seeds),
                                  "a_lower_fraction": float(np.mean(d < 0)), "mean_difference": float(d.mean()),
                                  "wilcoxon_p": p})
    return {"groups": out_groups, "paired": pairs}


def format_summary(summary: dict, metrics=("rms_m", "max_error_m", "max_torque_ratio", "qp_share")) -> str:
    """The summary as text: one line per group and metric, then the paired comparisons."""
    lines = []
    for g in summary["groups"]:
        label = ", ".join(f"{k}={v}" for k, v in g["set"].items()) or "(no key varied)"
        lines.append(f"{label}: {g['ok']}/{g['runs']} runs ok" + (f", {g['failed']} failed: {g['errors'][0]}"
                                                                 if g["failed"] else ""))
        for m in metrics:
            if m not in g["metrics"]:
                continue
            s = g["metrics"][m]
            scale = 1e3 if METRICS.get(m) == "m" else 1.0
            lines.append(f"  {metric_label(m):<22} mean {s['mean'] * scale:9.4g} ± {s['std'] * scale:<8.3g} median "
                         f"{s['median'] * scale:9.4g}  95 % CI of mean (bootstrap) [{s['ci95_mean'][0] * scale:.4g}, "
                         f"{s['ci95_mean'][1] * scale:.4g}]  95 % of runs [{s['range95'][0] * scale:.4g}, "
                         f"{s['range95'][1] * scale:.4g}]")
    if summary["paired"]:
        lines.append("paired (same seeds): fraction of seeds where a < b, mean a − b, Wilcoxon signed-rank p")
        for p in summary["paired"]:
            rest = ", ".join(f"{k}={v}" for k, v in p["with"].items())
            scale = 1e3 if METRICS.get(p["metric"]) == "m" else 1.0
            lines.append(f"  {p['key']}: {p['a']} vs {p['b']}" + (f" ({rest})" if rest else "")
                         + f", {metric_label(p['metric'])}: {p['a_lower_fraction']:.0%} of {p['seeds']} seeds, "
                           f"mean diff {p['mean_difference'] * scale:+.4g}{' mm' if scale != 1 else ''}, "
                           f"p = {p['wilcoxon_p']:.3g}")
    return "\n".join(lines)


def plot(summary_specs: list[RunSpec], results: dict[str, dict], path: str | Path, metric: str = "rms_m",
         title: str | None = None) -> Path:
    """Box plot of ``metric`` over seeds, one box per group (Table 1 turned into distributions)."""
    from .plots import plt, save  # (plots selects the Agg backend first)

    groups: dict[tuple, list[float]] = {}
    for s in summary_specs:
        r = results.get(s.key)
        if r and r["status"] == "ok":
            groups.setdefault(s.group, []).append(r["metrics"][metric])
    scale, unit = (1e3, " [mm]") if METRICS.get(metric) == "m" else (1.0, "")
    fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(groups) + 2), 4.0))
    labels = ["\n".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in g) or "all" for g in groups]
    ax.boxplot([np.asarray(v) * scale for v in groups.values()], showmeans=True)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    ax.set_ylabel(metric + unit)
    ax.set_title(title or f"{summary_specs[0].scenario}: {metric} over seeds")
    ax.grid(axis="y", alpha=0.3)
    return save(fig, path)


# -- the study: Table 1 over model-error seeds -----------------------------------------------------
#: Table 1's cycles [s] and the runs' length: two cycles each, as in :mod:`gaussqp.apps.evaluation`.
STUDY_CYCLES = (8.0, 4.0)
STUDY_METRICS = ("M^-2", "M^-1", "I")


def study_plan(seeds: int) -> list[RunSpec]:
    """``tasks/table1.toml`` × the three metrics × both cycles (two cycles simulated) × ``seeds``."""
    specs: list[RunSpec] = []
    for period in STUDY_CYCLES:
        specs += plan("table1", [("controller.metric", list(STUDY_METRICS)),
                                 ("tasks.hand.target.period", [period]), ("simulation.duration", [2 * period])], seeds)
    return specs


def study_table(specs: list[RunSpec], results: dict[str, dict]) -> dict:
    """Per cycle and metric: RMS statistics over the seeds [m]; per cycle: how often the paper's
    order ``M⁻² < M⁻¹ < I`` holds on a seed, and each pair's paired comparison."""
    from scipy import stats

    def rms(period, metric):
        return {s.seed: results[s.key]["metrics"]["rms_m"] for s in specs
                if dict(s.overrides)["controller.metric"] == metric
                and dict(s.overrides)["tasks.hand.target.period"] == period
                and s.key in results and results[s.key]["status"] == "ok"}

    out: dict[str, Any] = {"cycles": {}}
    for period in STUDY_CYCLES:
        by = {m: rms(period, m) for m in STUDY_METRICS}
        seeds = sorted(set.intersection(*[set(v) for v in by.values()]))
        failed = sum(1 for s in specs if dict(s.overrides)["tasks.hand.target.period"] == period
                     and results.get(s.key, {}).get("status") != "ok")
        cell: dict[str, Any] = {"seeds": len(seeds), "failed": failed,
                "metrics": {m: _stats([by[m][s] for s in seeds]) for m in STUDY_METRICS} if seeds else {}}
        order = [by["M^-2"][s] < by["M^-1"][s] < by["I"][s] for s in seeds]
        cell["paper_order_fraction"] = float(np.mean(order)) if seeds else None
        cell["pairs"] = []
        for a, b in itertools.combinations(STUDY_METRICS, 2):
            d = np.array([by[a][s] - by[b][s] for s in seeds])
            p = float(stats.wilcoxon(d).pvalue) if len(seeds) > 1 and np.any(d != 0) else 1.0
            cell["pairs"].append({"a": a, "b": b, "a_lower_fraction": float(np.mean(d < 0)) if seeds else None,
                                  "median_difference_m": float(np.median(d)) if seeds else None, "wilcoxon_p": p})
        out["cycles"][str(period)] = cell
    return out


def format_study(table: dict) -> str:
    """The study's table as text (mm), with the paper's order's frequency and the paired tests."""
    lines = ["Table 1 over model-error seeds: RMS hand error [mm] with the controller's model perturbed "
             "(±20 % mass and inertia, ±1 cm CoM per link, a new draw per seed); two cycles per run, RK4 plant."]
    for period, cell in table["cycles"].items():
        lines.append(f"{float(period):g} s per cycle — {cell['seeds']} seeds" + (f", {cell['failed']} runs failed"
                                                                                 if cell["failed"] else ""))
        lines.append(f"  {'N':<6} {'mean':>8} {'std':>8} {'median':>8} {'95% CI of mean':>19} {'95% of seeds':>19}")
        for m, s in cell["metrics"].items():
            lines.append(f"  {m:<6} {1e3 * s['mean']:8.4f} {1e3 * s['std']:8.4f} {1e3 * s['median']:8.4f} "
                         f"  [{1e3 * s['ci95_mean'][0]:7.4f}, {1e3 * s['ci95_mean'][1]:7.4f}]"
                         f"  [{1e3 * s['range95'][0]:7.4f}, {1e3 * s['range95'][1]:7.4f}]")
        if cell["paper_order_fraction"] is not None:
            lines.append(f"  the paper's order M^-2 < M^-1 < I holds on {cell['paper_order_fraction']:.0%} of seeds")
        for p in cell["pairs"]:
            if p["a_lower_fraction"] is not None:
                lines.append(f"  {p['a']} < {p['b']} on {p['a_lower_fraction']:.0%} of seeds, median difference "
                             f"{1e3 * p['median_difference_m']:+.4f} mm, Wilcoxon signed-rank p = {p['wilcoxon_p']:.3g}")
    return "\n".join(lines)


def plot_study(specs: list[RunSpec], results: dict[str, dict], path: str | Path) -> Path:
    """The study's figure: left, each metric's RMS over the seeds per cycle (boxes); right, the
    paired differences to ``M⁻¹`` on the same seed (what the Wilcoxon tests look at)."""
    from .plots import plt, save  # (plots selects the Agg backend first)

    def rms(period, metric):
        return {s.seed: 1e3 * results[s.key]["metrics"]["rms_m"] for s in specs
                if dict(s.overrides)["controller.metric"] == metric
                and dict(s.overrides)["tasks.hand.target.period"] == period
                and s.key in results and results[s.key]["status"] == "ok"}

    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.2))
    labels, boxes, diffs, diff_labels = [], [], [], []
    for period in STUDY_CYCLES:
        by = {m: rms(period, m) for m in STUDY_METRICS}
        for m in STUDY_METRICS:
            labels.append(f"N = {m}\n{period:g} s cycle")
            boxes.append(list(by[m].values()))
        for m in ("M^-2", "I"):
            seeds = sorted(set(by[m]) & set(by["M^-1"]))
            diffs.append([by[m][s] - by["M^-1"][s] for s in seeds])
            diff_labels.append(f"{m} − M^-1\n{period:g} s cycle")
    left.boxplot(boxes, showmeans=True)
    left.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    left.set_ylabel("hand RMS error [mm]")
    left.set_title("RMS over model-error seeds", fontsize=10)
    right.boxplot(diffs, showmeans=True)
    right.axhline(0.0, color="grey", lw=0.8)
    right.set_xticks(range(1, len(diff_labels) + 1), diff_labels, fontsize=7)
    right.set_ylabel("paired difference on the same seed [mm]")
    right.set_title("against N = M^-1, seed by seed (< 0: lower error)", fontsize=10)
    for ax in (left, right):
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle("Table 1 as distributions: the figure-eight with the controller's model perturbed", fontsize=11)
    return save(fig, path)

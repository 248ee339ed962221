"""`gaussqp sweep` with the real parts: a LocalCluster, a separately started scheduler and worker,
a sweep killed and resumed, a worker killed mid-run — and the statistics against scipy."""

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from gaussqp import ScenarioError, load_robot
from gaussqp.apps import evaluation, sweep
from gaussqp.apps.cli import main

SHORT = [("controller.metric", ["M^-2", "I"]), ("simulation.duration", [0.2])]


def _rows(store):
    with sqlite3.connect(store) as db:
        return db.execute("SELECT key, seed, status, metrics, finished FROM runs").fetchall()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_plan_refuses_bad_keys_and_values_before_running(tmp_path):
    with pytest.raises(ScenarioError, match="metrc"):
        sweep.plan("table1", [sweep.parse_set("controller.metrc=I")])
    with pytest.raises(ScenarioError, match="no entry 'foot'"):
        sweep.plan("table1", [sweep.parse_set("tasks.foot.kp=1")])
    with pytest.raises(ScenarioError, match="period must be > 0"):
        sweep.plan("table1", [sweep.parse_set("tasks.hand.target.period=4,-1")])
    with pytest.raises(ScenarioError, match="no model error"):
        sweep.plan("figure_eight", [], seeds=3)  # nothing to draw a seed for
    with pytest.raises(ScenarioError, match="KEY=V1"):
        sweep.parse_set("controller.metric")
    assert sweep.parse_set('tasks.hand.kp=[1, 2, 3],4') == ("tasks.hand.kp", [[1, 2, 3], 4])
    specs = sweep.plan("table1", [sweep.parse_set("controller.metric=M^-2,M^-1,I")], seeds=4)
    assert len(specs) == 12 and len({s.key for s in specs}) == 12
    assert {s.seed for s in specs} == {0, 1, 2, 3}


def test_a_run_is_the_evaluation_row_and_a_failure_is_stored_not_raised():
    """tasks/table1.toml at seed 0 is gaussqp.apps.evaluation's perturbed row (same plant, model,
    start and integrator): the same RMS to rounding."""
    spec = sweep.plan("table1", [("controller.metric", ["M^-1"]), ("tasks.hand.target.period", [4.0]),
                                 ("simulation.duration", [0.5])], seeds=1)[0]
    row = sweep.run_one(spec)
    assert row["status"] == "ok"
    plant = load_robot("panda", armature=evaluation.ARMATURE)
    ref = evaluation.run_figure_eight(plant, plant.perturbed(0, **evaluation.PERTURBATION), "M^-1", 4.0, cycles=0.125)
    assert row["metrics"]["rms_m"] == pytest.approx(ref.rms_task_error, rel=1e-9)
    bad = sweep.plan("table1", [("simulation.duration", [0.05]), ("tasks.hand.kp", [1e12])])[0]
    out = sweep.run_one(bad)  # a controller this stiff blows up the closed loop: an error row
    assert out["status"] == "error" and "Error" in out["error"] and out["metrics"]["wall_s"] > 0


def test_local_cluster_results_do_not_depend_on_the_workers(tmp_path):
    store = tmp_path / "runs.sqlite"
    specs, results = sweep.sweep("table1", SHORT, seeds=2, store=store, workers=2, progress=False)
    assert len(_rows(store)) == 4 and all(r["status"] == "ok" for r in results.values())
    for spec in specs:  # the same configuration in this process: the same numbers, to the bit
        assert sweep.run_one(spec)["metrics"]["rms_m"] == results[spec.key]["metrics"]["rms_m"]
    summary = sweep.summarise(specs, results)
    m2 = next(g for g in summary["groups"] if g["set"]["controller.metric"] == "M^-2")
    values = [results[s.key]["metrics"]["rms_m"] for s in specs if dict(s.overrides)["controller.metric"] == "M^-2"]
    assert m2["metrics"]["rms_m"]["mean"] == pytest.approx(np.mean(values), rel=1e-12)
    assert m2["metrics"]["rms_m"]["std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)


def test_statistics_against_a_bootstrap_written_here():
    """The mean's interval is the percentile bootstrap: against one written here with numpy's own
    resampling (a different random stream: agreement to the Monte-Carlo error, measured 4e-4
    relative at 9999 resamples); the spread of the runs and the median exactly."""
    x = np.random.default_rng(0).normal(1.0, 0.1, 50)
    s = sweep._stats(list(x))
    means = x[np.random.default_rng(1).integers(0, x.size, (20000, x.size))].mean(axis=1)
    assert s["ci95_mean"] == pytest.approx(list(np.percentile(means, [2.5, 97.5])), rel=2e-3)
    assert s["range95"] == pytest.approx(list(np.percentile(x, [2.5, 97.5])), rel=1e-12)
    assert s["median"] == np.median(x) and s["std"] == pytest.approx(x.std(ddof=1), rel=1e-12)


def test_the_interval_of_a_positive_quantity_stays_positive():
    """Three skewed seeds (one bad run): Student's mean ± t·s/√n goes below zero; the bootstrap
    interval stays within the runs' range."""
    from scipy import stats

    x = [0.001, 0.002, 0.05]
    assert stats.t.interval(0.95, 2, loc=np.mean(x), scale=stats.sem(x))[0] < 0
    lo, hi = sweep._stats(x)["ci95_mean"]
    assert min(x) <= lo < np.mean(x) < hi <= max(x) * (1 + 1e-12)  # (the mean of three equal values, rounded)
    assert sweep._stats([0.003, 0.003])["ci95_mean"] == [0.003, 0.003]  # no spread: nothing to resample


def test_separate_scheduler_and_worker_through_the_cli(tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(3.0)
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        store, out = tmp_path / "remote.sqlite", tmp_path / "summary.json"
        code = main(["sweep", "table1", "--set", "controller.metric=M^-2,I", "--set", "simulation.duration=0.2",
                     "--scheduler", address, "--store", str(store), "--json", str(out), "--no-progress"])
        assert code == 0
        rows = _rows(store)
        assert len(rows) == 2 and {r[2] for r in rows} == {"ok"}
        summary = json.loads(out.read_text())
        assert [g["ok"] for g in summary["groups"]] == [1, 1]
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)


def test_a_killed_sweep_resumes_without_losing_or_repeating_a_run(tmp_path):
    store = tmp_path / "resume.sqlite"
    cmd = [sys.executable, "-m", "gaussqp.apps.cli", "sweep", "table1", "--set", "controller.metric=M^-2,M^-1,I",
           "--set", "simulation.duration=0.6", "--seeds", "3", "--workers", "1", "--store", str(store),
           "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and (not store.exists() or len(_rows(store)) < 2):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI, its scheduler and its worker, mid-sweep
    proc.wait()
    before = {r[0]: r[4] for r in _rows(store)}
    assert 2 <= len(before) < 9
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} stored already" in again.stdout
    after = _rows(store)
    assert len(after) == 9 and len({r[0] for r in after}) == 9 and {r[2] for r in after} == {"ok"}
    assert all(dict((r[0], r[4]) for r in after)[k] == t for k, t in before.items())  # not run again


def test_a_worker_killed_mid_run_is_rescheduled_and_stored_once(tmp_path):
    from distributed import Client, LocalCluster

    specs = sweep.plan("table1", [("controller.metric", ["M^-2", "M^-1", "I"]), ("simulation.duration", [1.0])],
                       seeds=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        done = threading.Event()

        def drive():  # the store is opened in the thread that writes it (sqlite3's rule)
            sweep.execute(specs, sweep.RunStore(tmp_path / "kill.sqlite"), client, progress=False)
            done.set()

        worker = threading.Thread(target=drive)
        worker.start()
        deadline = time.time() + 120
        while time.time() < deadline and not client.processing().get(next(iter(client.processing()), None)):
            time.sleep(0.05)
        busy = [addr for addr, keys in client.processing().items() if keys]
        assert busy, "no worker was running a task"
        pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
        os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; the scheduler reschedules its task
        worker.join(timeout=300)
        assert done.is_set()
    rows = _rows(tmp_path / "kill.sqlite")
    assert len(rows) == 6 and len({r[0] for r in rows}) == 6
    assert {r[2] for r in rows} == {"ok"}

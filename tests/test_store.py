"""The sweep's store (gaussqp.apps.sweep.RunStore, RunSpec.key) on its own, without Dask: a key
that changes with every part of a configuration and with nothing else, rows that come back as
they went in (read here with sqlite3, not through the store), a run never stored twice, a
store that survives being closed (what resuming needs), and configured values that reach the
scenario. Fast: no simulation."""

import json
import sqlite3

import pytest

from gaussqp import ScenarioError
from gaussqp.apps import sweep
from gaussqp.apps.sweep import RunSpec, RunStore

TEXT = "[robot]\nname = \"panda\"\n"


def spec(text=TEXT, **overrides):
    return RunSpec("x.toml", text, tuple(overrides.items()))


def result(status="ok", error=None, **metrics):
    return {"status": status, "error": error, "metrics": metrics, "versions": {"gaussqp": "test"}}


def test_the_key_is_the_configuration_and_only_it():
    base = spec(**{"controller.metric": "I", sweep.SEED_KEY: 3})
    same = spec(**{"controller.metric": "I", sweep.SEED_KEY: 3})
    assert base.key == same.key and len(base.key) == 20
    others = [spec(**{"controller.metric": "M^-1", sweep.SEED_KEY: 3}),  # another value
              spec(**{"controller.metric": "I", sweep.SEED_KEY: 4}),  # another seed
              spec(**{"controller.metric": "I"}),  # no seed
              spec(**{"controller.solver": "I", sweep.SEED_KEY: 3}),  # another key, same value
              spec(TEXT + "# edited\n", **{"controller.metric": "I", sweep.SEED_KEY: 3})]  # another file
    assert len({base.key} | {o.key for o in others}) == 1 + len(others)
    assert RunSpec("elsewhere.toml", base.text, base.overrides).key == base.key  # the contents count, not the name
    assert base.seed == 3 and others[2].seed is None
    assert base.group == (("controller.metric", "I"),)


def test_rows_are_stored_as_given_and_never_twice(tmp_path):
    path = tmp_path / "runs.sqlite"
    store = RunStore(path)
    a, b, c = spec(**{sweep.SEED_KEY: 0}), spec(**{sweep.SEED_KEY: 1}), spec(**{sweep.SEED_KEY: 2})
    assert store.put(a, result(rms_m=1.25e-4, qp_share=0.5, wall_s=2.0))
    assert store.put(b, result("error", "SolverError: no", wall_s=0.1))
    assert not store.put(a, result(rms_m=9.0, wall_s=1.0))  # a run is never stored twice …
    assert store.keys() == {a.key, b.key}
    got = store.results([a, b, c])
    assert set(got) == {a.key, b.key}  # … nor one that never ran
    assert got[a.key]["status"] == "ok" and got[a.key]["error"] is None
    assert got[a.key]["metrics"] == {"rms_m": 1.25e-4, "qp_share": 0.5, "wall_s": 2.0}  # the first one kept
    assert got[b.key] == {"status": "error", "error": "SolverError: no", "metrics": {"wall_s": 0.1},
                          "finished": got[b.key]["finished"]}
    assert set(store.results([b])) == {b.key}
    store.close()
    with sqlite3.connect(path) as db:  # the file itself, read without the store
        rows = {k: (scen, json.loads(cfg), seed, st, json.loads(m), w)
                for k, scen, cfg, seed, st, m, w in db.execute(
                    "SELECT key, scenario, config, seed, status, metrics, wall_s FROM runs")}
    assert rows[a.key] == ("x.toml", {sweep.SEED_KEY: 0}, 0, "ok", {"rms_m": 1.25e-4, "qp_share": 0.5, "wall_s": 2.0},
                           2.0)
    assert rows[b.key][2:4] == (1, "error")
    again = RunStore(path)  # a resumed sweep sees what was stored
    assert again.keys() == {a.key, b.key} and again.put(c, result(wall_s=0.3)) and len(again.keys()) == 3
    again.close()


def test_a_file_that_is_not_a_store_is_refused(tmp_path):
    path = tmp_path / "not.sqlite"
    path.write_bytes(b"this is not SQLite" * 100)
    with pytest.raises(ScenarioError, match="not a gaussqp sweep store"):
        RunStore(path)


def test_configured_values_reach_the_scenario():
    """configure() puts each dotted key's value where the scenario reads it (a task by name, the
    controller, the seed under robot.perturbed), leaving the rest of the file as it was."""
    from gaussqp.apps.scenario import read_scenario

    path, _ = read_scenario("table1")
    text = path.read_text(encoding="utf-8")
    data = sweep.configure(text, (("controller.metric", "I"), ("tasks.hand.kp", 37.0), (sweep.SEED_KEY, 5)))
    plain = sweep.configure(text, ())
    assert data["controller"]["metric"] == "I" and plain["controller"]["metric"] != "I"
    hand = next(t for t in data["tasks"] if t.get("name") == "hand")
    assert hand["kp"] == 37.0
    assert data["robot"]["perturbed"]["seed"] == 5
    data["controller"]["metric"] = plain["controller"]["metric"]
    next(t for t in data["tasks"] if t.get("name") == "hand")["kp"] = next(
        t for t in plain["tasks"] if t.get("name") == "hand")["kp"]
    data["robot"]["perturbed"].pop("seed")
    plain["robot"]["perturbed"].pop("seed", None)
    assert data == plain

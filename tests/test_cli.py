"""The command line, end to end on the quick settings."""

import json

import pytest

from gaussqp.cli import main


def test_reproduce_quick_writes_table_json_and_figures(tmp_path, capsys):
    out = tmp_path / "rows.json"
    assert main(["reproduce", "--quick", "--json", str(out), "--figures", str(tmp_path / "figs"), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "Slow RMS [m]" in text and "0.0122" in text and "armature 0 " in text
    every = json.loads(out.read_text())
    assert all({"metric", "cycle_s", "model", "rms_m"} <= set(r) for r in every)
    rows = [r for r in every if r["case"] == "table1"]
    assert len(rows) == 12 and [r["armature_kg_m2"] for r in every if r["case"] == "reaction_wheel"] == [0.1, 0.0]
    assert {(r["metric"], r["cycle_s"], r["model"]) for r in rows} == {
        (m, c, mod) for m in ("M^-2", "M^-1", "I") for c in (8.0, 4.0) for mod in ("perfect", "perturbed")}
    assert all(0 < r["rms_m"] < 0.05 for r in rows)
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert len(pngs) == 6
    assert all((tmp_path / "figs" / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_reproduce_example1(capsys):
    assert main(["reproduce", "example1", "--quick"]) == 0
    assert "internal coordinate" in capsys.readouterr().out


def test_bench_tick_small(tmp_path, capsys):
    out = tmp_path / "tick.json"
    assert main(["bench", "tick", "--states", "20", "--repeats", "1", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert [r["metric"] for r in rows] == ["M^-2", "M^-1", "I"]
    for r in rows:
        assert r["ratio"] == pytest.approx(r["tick_us_median"] / r["floor_us_median"])


def test_error_exit_code(capsys, monkeypatch):
    import gaussqp.evaluation as ev
    from gaussqp.errors import ScenarioError

    def boom(**kwargs):
        raise ScenarioError("bad scenario")

    monkeypatch.setattr(ev, "reproduce", boom)
    assert main(["reproduce", "--no-figures"]) == 2
    assert "gaussqp: error: bad scenario" in capsys.readouterr().err

"""The command line, end to end on the quick settings."""

import json
from pathlib import Path

import pytest

import gaussqp
from gaussqp import load_robot
from gaussqp.apps import evaluation
from gaussqp.apps.cli import main


def test_reproduce_quick_writes_table_json_and_figures(tmp_path, capsys):
    out = tmp_path / "rows.json"
    assert main(["reproduce", "--quick", "--json", str(out), "--figures", str(tmp_path / "figs"), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "8 s cycle [mm]" in text and "12.2" in text and "armature 0 " in text and "QUICK RUN" in text
    assert "rk4" in text
    every = json.loads(out.read_text())
    assert all({"metric", "cycle_s", "model", "rms_m"} <= set(r) for r in every)
    rows = [r for r in every if r["case"] == "table1"]
    assert len(rows) == 12 and [r["armature_kg_m2"] for r in every if r["case"] == "reaction_wheel"] == [0.1, 0.0]
    assert {(r["metric"], r["cycle_s"], r["model"]) for r in rows} == {
        (m, c, mod) for m in ("M^-2", "M^-1", "I") for c in (8.0, 4.0) for mod in ("perfect", "perturbed")}
    # the numbers are the library's own: one row recomputed through the evaluation's API
    plant = load_robot("panda", armature=evaluation.ARMATURE)
    row = next(r for r in rows if (r["metric"], r["cycle_s"], r["model"]) == ("M^-1", 4.0, "perturbed"))
    again = evaluation.run_figure_eight(plant, plant.perturbed(evaluation.PERTURB_SEED, **evaluation.PERTURBATION),
                                        "M^-1", 4.0, cycles=0.5)
    assert row["rms_m"] == pytest.approx(again.rms_task_error, rel=1e-9)
    # and the model error dominates: every perturbed row ≥ 100× its perfect row (measured 182–746×)
    rms = {(r["metric"], r["cycle_s"], r["model"]): r["rms_m"] for r in rows}
    assert all(rms[(m, c, "perturbed")] > 100 * rms[(m, c, "perfect")] for m, c, _ in rms)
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
    import gaussqp.apps.evaluation as ev
    from gaussqp.errors import ScenarioError

    def boom(**kwargs):
        raise ScenarioError("bad scenario")

    monkeypatch.setattr(ev, "reproduce", boom)
    assert main(["reproduce", "--no-figures"]) == 2
    assert "gaussqp: error: bad scenario" in capsys.readouterr().err


def test_help_is_plain_text_with_every_choice_explained(capsys):
    for argv in (["--help"], ["reproduce", "--help"], ["run", "--help"], ["view", "--help"], ["bench", "--help"]):
        with pytest.raises(SystemExit) as done:
            main(argv)
        assert done.value.code == 0
        text = capsys.readouterr().out
        assert "``" not in text and ":class:" not in text and ":func:" not in text
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    view_help = " ".join(capsys.readouterr().out.split())
    assert all(name in view_help for name in ("figure_eight:", "muscle_arm:", "five_bar:", "wall:"))
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith(f"gaussqp {gaussqp.__version__}")


def test_run_lists_and_finds_shipped_scenarios(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--list"]) == 0
    assert "figure_eight" in capsys.readouterr().out
    assert main(["run", "prismatic_example1", "--duration", "0.05", "--no-progress"]) == 0
    assert "RMS error" in capsys.readouterr().out
    assert main(["run", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_a_non_editable_install_finds_its_robots_and_scenarios(tmp_path):
    """Install the wheel's contents (no dependencies) into a folder and use it from elsewhere."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    target = tmp_path / "site"
    build = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "-q",
                            "--target", str(target), str(root)], capture_output=True, text=True)
    if build.returncode != 0 and "hatchling" in build.stderr:
        build = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                                str(root)], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    code = ("import gaussqp, sys; assert gaussqp.__file__.startswith(sys.argv[1]), gaussqp.__file__; "
            "from gaussqp.apps.scenario import load_scenario, scenario_files; "
            "assert {p.stem for p in scenario_files()} >= {'figure_eight', 'five_bar_circle'}; "
            "s = load_scenario('figure_eight'); print(s.name); "
            "print(gaussqp.load_robot('muscle_arm').nu)")
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(target)
    out = subprocess.run([sys.executable, "-c", code, str(target)], cwd=tmp_path, capture_output=True, text=True,
                         env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["figure_eight", "4"]


def test_bench_whole_body_refuses_an_unknown_variant_before_running():
    from gaussqp.apps import bench
    from gaussqp.errors import ScenarioError

    with pytest.raises(ScenarioError, match="reach-4-levels"):
        bench.bench_whole_body(variants=("run",))


def test_one_spelling_and_close_matches(tmp_path, capsys):
    """A hyphen reads as an underscore in scene and scenario names; unknown robots, scenarios,
    views and scenario keys get their close matches."""
    from gaussqp.apps import names
    from gaussqp.apps.demos import DEMOS
    from gaussqp.errors import ScenarioError, UnknownRobotError

    assert set(DEMOS) == set(names.VIEWS)  # every view named once, built once
    assert names.view_name("talos-step") == names.view_name("talos_step") == "talos_step"
    assert names.resolve("figure-eight") == names.resolve("figure_eight.toml") == names.resolve("tasks/figure_eight")
    for call, hint in ((lambda: names.view_name("talos_stpe"), "'talos_step'"),
                       (lambda: names.resolve("figure_eigth"), "'figure_eight'"),
                       (lambda: load_robot("pand"), "'panda'")):
        with pytest.raises((ScenarioError, UnknownRobotError), match="did you mean") as err:
            call()
        assert hint in str(err.value)
    bad = tmp_path / "typo.toml"
    text = (names.resolve("figure_eight")).read_text()
    bad.write_text(text.replace("\nkp = 100.0", "\nkq = 100.0", 1))
    assert main(["run", str(bad)]) == 2
    assert "unknown key(s) ['kq']; for 'kq', did you mean 'kp'?" in capsys.readouterr().err
    bad.write_text(text.replace("[robot]\nname", "[robot]\nnme", 1))
    assert main(["run", str(bad)]) == 2
    assert "missing key 'name'; is it 'nme'?" in capsys.readouterr().err


def test_help_shows_percent_signs_once(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = capsys.readouterr().out
    assert "95 %" in text and "%%" not in text


@pytest.mark.parametrize("argv,fragment", [
    (["run", "figure_eight", "--duration", "-1"], "must be a finite number > 0"),
    (["sweep", "figure_eight", "--set", "tasks.hand.kp=1", "--scheduler", "nonsense"], "--scheduler nonsense"),
    (["sweep", "figure_eight", "--set", "tasks.hand.kp=1,1"], "given twice"),
    (["sweep", "figure_eight", "--set", "simulation.duration=0.05", "--plot", "p.txt"], "a figure is written as"),
    (["sweep", "figure_eight", "--set", "simulation.duration=0.05", "--store", "foreign.sqlite"],
     "not a gaussqp sweep store"),
    (["sweep", "figure_eight", "--seeds", "100000000", "--set", "robot.perturbed.mass=0.1"], "at most 10000 seeds"),
    (["run", "--list", "extra"], "takes no scenario"),
    (["run", "figure_eight", "--json", ""], "an empty path"),
    (["reproduce", "--seeds", "2", "--quick"], "--quick does not apply"),
    (["run", "figure_eight", "--duration", "0.002", "--json", "/dev/full"], "No space left"),
    ([], "required: COMMAND"),
])
def test_every_refusal_is_one_line_with_exit_code_2(argv, fragment, tmp_path, monkeypatch, capsys):
    """Found by a hostile pass: each once a traceback, a silent no-op or a multi-line usage dump."""
    import sqlite3

    monkeypatch.chdir(tmp_path)
    sqlite3.connect("foreign.sqlite").execute("CREATE TABLE runs (x)").connection.commit()
    if argv and argv[-1] == "/dev/full" and not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    try:
        code = main(argv)
    except SystemExit as done:  # argparse's own refusals
        code = done.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("gaussqp") and fragment in err, err


def test_a_list_value_in_set_is_a_vector_gain(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "figure_eight", "--set", "tasks.hand.kp=[50, 60, 70],100", "--set",
                 "simulation.duration=0.02", "--workers", "1", "--no-progress"]) == 0
    assert capsys.readouterr().out.count("runs ok") == 2

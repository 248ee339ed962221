"""Scenario files (tasks/*.toml): every shipped file runs; bad files say what is wrong, where."""

import numpy as np
import pytest

import gaussqp
from gaussqp.apps.cli import main
from gaussqp.apps.scenario import load_scenario, scenario_files

FILES = scenario_files()


def test_scenarios_are_shipped():
    assert {p.stem for p in FILES} >= {"figure_eight", "panda_payload_bounds", "muscle_arm_circle",
                                        "prismatic_example1", "five_bar_circle"}


#: RMS error of each tracked task over a scenario's first 0.2 s, as measured (task units: m,
#: rad). A run must stay below 3 × these (and 1e-9, where rounding is all there is): a gain or
#: sign slip makes them orders of magnitude larger, which 1e-2 for all would not have seen.
MEASURED_RMS = {
    "acrobot_swing_up": {"swing-up": 3.008},
    "diff_drive_reach": {"hand": 9.17e-07, "heading": 6.822e-07},
    "figure_eight": {"hand": 2.281e-05},
    "five_bar_circle": {"tip": 1.695e-05},
    "muscle_arm_circle": {"hand": 2.695e-05},
    "panda_payload_bounds": {"hand": 1.06e-04},
    "prismatic_example1": {"x": 1.381e-05},
    "table1": {"hand": 1.209e-03},
    "talos_com_sway": {"com": 2.853e-03},
    "talos_com_sway_priorities": {"com": 2.853e-03},
    "talos_push": {"com": 1.917e-10, "torso": 5.19e-03},
    "talos_reach_priorities": {"com": 2.848e-08, "torso": 5.089e-03, "pelvis": 3.647e-10, "hand": 1.09e-05},
    "talos_reach_torso_priorities": {"com": 2.779e-08, "torso": 5.986e-03, "pelvis": 4.377e-10, "hand": 1.093e-05},
    "talos_reach_weighted": {"com": 1.246e-03, "hand": 4.383e-04, "torso": 5.096e-03},
    "talos_shift_and_step": {"com": 8.212e-12, "right foot": 7.27e-09},
    "go2_stand": {"com": 1.436e-11, "base": 3.221e-13},
    "go2_trot": {"com": 1.145e-05, "FL foot": 1.372e-08, "FR foot": 1.372e-08, "RL foot": 1.372e-08,
                 "RR foot": 1.372e-08, "base": 3.35e-11},
    "g1_walk": {"com": 1.372e-06, "left foot": 1.617e-08, "right foot": 1.612e-08, "pelvis": 1.519e-07,
                "torso": 2.385e-09},
    "talos_walk": {"com": 9.715e-07, "left foot": 2.087e-09, "right foot": 3.042e-09, "pelvis": 8.38e-11,
                   "torso": 5.089e-03},
    "talos_walk_push": {"com": 9.718e-07, "left foot": 2.103e-09, "right foot": 3.066e-09, "pelvis": 8.368e-11,
                        "torso": 5.089e-03},
}


def test_every_shipped_scenario_has_measured_errors():
    assert {p.stem for p in FILES} == set(MEASURED_RMS)


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_scenario_runs(path):
    scenario = load_scenario(path)
    result = scenario.run(duration=0.2)
    assert np.all(np.isfinite(result.u))
    # the tracked tasks (a posture, wrench or momentum regulariser is not tracked: it only fills the null space)
    tracked = [t.name for t in scenario.controller.tasks
               if type(t).__name__ not in ("PostureTask", "ContactWrenchTask", "AngularMomentumTask")]
    expected = MEASURED_RMS[path.stem]
    assert sorted(tracked) == sorted(expected)
    for name in tracked:
        limit = max(3.0 * expected[name], 1e-9)
        assert result.rms_errors[name] < limit, f"{name}: RMS {result.rms_errors[name]:.4g}, measured {expected[name]:.4g}"


def test_figure_eight_scenario_is_the_evaluation(panda):
    """The file reproduces the evaluation's controller: same torques on the same state."""
    from gaussqp.apps import evaluation

    scenario = load_scenario(next(p for p in FILES if p.stem == "figure_eight"))
    reference = evaluation.figure_eight_controller(panda, "M^-1", evaluation.hand_path(panda, 4.0))
    q, v = panda.q_rest + 0.05, np.full(7, 0.1)
    np.testing.assert_allclose(scenario.controller.compute(q, v, 0.7).u, reference.compute(q, v, 0.7).u, rtol=1e-12)


def write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


BASE = """
[robot]
name = "prismatic2"
[[tasks]]
type = "frame_position"
frame = "end_effector"
axes = "x"
target = { type = "constant", value = [0.5] }
[simulation]
duration = 0.1
"""


@pytest.mark.parametrize("edit,match", [
    (lambda s: s + "\n[extra]\n", r"unknown section\(s\) \['extra'\]"),
    (lambda s: s.replace('axes = "x"', 'axes = "x"\nkpp = 3'), r"\[\[tasks\]\] #1: unknown key\(s\) \['kpp'\]"),
    (lambda s: s.replace('"frame_position"', '"frame_force"'), r"type must be one of \[.*'frame_position'.*got 'frame_force'"),
    (lambda s: s.replace('"end_effector"', '"no_frame"'), "no frame 'no_frame'"),
    (lambda s: s.replace("duration = 0.1", ""), r"\[simulation\]: missing key 'duration'"),
    (lambda s: s.replace('"prismatic2"', '"robot_x"'), "unknown robot 'robot_x'"),
    (lambda s: s.replace("[simulation]", "[simulation"), "not valid TOML"),
    (lambda s: s + '\n[controller]\nmetric = "M^-3"\n', "unknown metric"),
])
def test_bad_scenarios_name_the_culprit(tmp_path, edit, match):
    path = write(tmp_path, edit(BASE))
    with pytest.raises(gaussqp.GaussQPError, match=match) as err:
        load_scenario(path)
    assert str(path) in str(err.value)


def test_missing_file():
    with pytest.raises(gaussqp.ScenarioError, match="does not exist"):
        load_scenario("/nowhere/x.toml")


def test_cli_run(tmp_path, capsys):
    out, npz = tmp_path / "run.json", tmp_path / "run.npz"
    path = write(tmp_path, BASE)
    assert main(["run", str(path), "--no-progress", "--json", str(out), "--save", str(npz)]) == 0
    assert "RMS error" in capsys.readouterr().out
    assert gaussqp.SimulationResult.load(npz).q.shape == (100, 2)
    assert main(["run", str(tmp_path / "none.toml")]) == 2


# -- malformed files (issue 7 §5): every one is a GaussQPError naming file, section and key --------
import re  # noqa: E402

from conftest import examples  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

VALUES = ['"high"', "true", "false", "[[[[1.0]]]]", "inf", "-inf", "nan", "1e15", "-1", "0", "[1, 2]", "[]",
          '"start"', "{}", '{ type = "constant" }', '["a", "b"]', "[1.0, true]", "3", "0.5"]
ASSIGNMENT = re.compile(r"^(\s*)(\w+)(\s*=\s*)(.+?)(\s*#.*)?$", re.MULTILINE)


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_malformed_scenarios_are_errors_not_tracebacks(tmp_path, data):
    source = data.draw(st.sampled_from(FILES), label="file").read_text()
    lines = list(ASSIGNMENT.finditer(source))
    hit = data.draw(st.sampled_from(lines), label="line")
    value = data.draw(st.sampled_from(VALUES), label="value")
    text = source[:hit.start(4)] + value + source[hit.end(4):]
    path = tmp_path / "mutant.toml"
    path.write_text(text)
    try:
        scenario = load_scenario(path)
    except gaussqp.GaussQPError as exc:
        assert str(path) in str(exc)
        return
    try:
        scenario.run(duration=0.005)
    except gaussqp.GaussQPError:
        pass


@pytest.mark.parametrize("content,match", [
    (b"\xff\xfe[robot]\n", "not UTF-8"),
    (("x = " + "[" * 5000 + "]" * 5000 + "\n").encode(), "nested too deeply|not valid TOML"),
    (BASE.replace('name = "prismatic2"', 'name = "prismatic2"\narmature = "heavy"').encode(),
     r"\[robot\]: armature must be a number"),
    (BASE.replace("duration = 0.1", 'duration = "long"').encode(), r"\[simulation\]: duration must be a number"),
    (BASE.replace("duration = 0.1", "duration = inf").encode(), r"\[simulation\]: duration must be finite"),
    (BASE.replace("duration = 0.1", "duration = 1e15").encode(), "GiB of logs"),
    (BASE.replace("duration = 0.1", "duration = 0.1\ndt = 0").encode(), r"\[simulation\]: dt must be > 0"),
    (BASE.replace('axes = "x"', 'axes = "x"\nkp = "high"').encode(), r"\[\[tasks\]\] #1: kp must be a number"),
    (BASE.replace('axes = "x"', 'axes = "x"\nkp = true').encode(), r"\[\[tasks\]\] #1: kp must be a number"),
    (BASE.replace("duration = 0.1", "duration = 0.1\nq0 = [0.1]").encode(), r"q0 must have 2 entries"),
    (BASE.replace("value = [0.5]", 'value = "far"').encode(), "a position is a list of numbers"),
])
def test_bad_values_name_file_section_and_key(tmp_path, content, match):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    with pytest.raises(gaussqp.GaussQPError, match=match) as err:
        load_scenario(path).run(duration=0.01)
    assert str(path) in str(err.value) or "GiB" in str(err.value)


def test_a_shipped_scenario_is_found_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("figure_eight", "figure_eight.toml", "tasks/figure_eight.toml"):
        assert load_scenario(name).name == "figure_eight"
    with pytest.raises(gaussqp.ScenarioError, match="is a folder"):
        load_scenario(tmp_path)
    with pytest.raises(gaussqp.ScenarioError, match="did you mean"):
        load_scenario("figure_eigth")


def test_a_scenario_runs_again_from_its_own_start():
    """Run twice: the step's contact events (the right sole removed, then made again) and a task
    event work the second time too, from the contacts and targets as loaded — the same motion."""
    scenario = load_scenario("talos_shift_and_step")
    com = scenario.controller.task("com")
    scenario.sim_options["events"].append((0.05, lambda ctrl, now: ctrl.task("com").set_gains(50.0, 10.0)))
    gain = com.Kp.copy()
    first = scenario.run(duration=2.0)  # (the right sole gone from 1.8 s)
    assert not np.array_equal(scenario.controller.task("com").Kp, gain)  # the event changed it
    second = scenario.run(duration=2.0)
    np.testing.assert_allclose(second.q, first.q, atol=1e-12)
    np.testing.assert_allclose(second.u, first.u, atol=1e-9)

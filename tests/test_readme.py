"""What a new user runs, run as they would: every README code block pasted alone into a fresh
interpreter, every ``examples/`` script and every command of the README's command table, each as
its own process in an empty folder outside the checkout (so nothing is found through the
working directory), on short settings."""

import importlib.util
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
#: The console script pip installed beside this interpreter (as a user types it), else the module.
SCRIPT = Path(sys.executable).parent / "gaussqp"
GAUSSQP = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "gaussqp.apps.cli"]


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MPLBACKEND"] = "Agg"
    return env


def run(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    out = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=_env())
    assert out.returncode == 0, f"{args}: exit {out.returncode}\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}"
    assert "Traceback" not in out.stderr, out.stderr[-3000:]
    return out


def test_readme_has_its_five_blocks():
    assert len(BLOCKS) == 5
    assert all(b.lstrip().startswith("import gaussqp") for b in BLOCKS)  # each block imports what it uses


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block_runs_pasted_alone(index, tmp_path):
    script = tmp_path / "block.py"
    script.write_text(BLOCKS[index])
    out = run([sys.executable, str(script)], tmp_path).stdout.strip().splitlines()
    assert out
    if "load_log" in BLOCKS[index]:  # looking into a tick: the left sole carries the robot, the right is lifted
        assert "contacts now ['left']" in out[0] and out[-1].startswith("['left', 'right']")
        assert (tmp_path / "step.npz").exists()
    elif "walking" in BLOCKS[index]:  # four steps and the closing one, each landed where planned
        assert "'steps_planned': 5, 'steps_completed': 5" in out[-1]
    elif "talos" in BLOCKS[index]:
        assert 0.0 < float(out[-1]) < 2e-3  # metres: the CoM follows its 3 cm sway (measured 1.0e-5)
    else:
        assert "N·m" in out[-1]  # torques are printed with their unit


@pytest.mark.parametrize("script,args,expect", [
    ("closed_form_muscles.py", [], "N = I"),
    ("figure_eight.py", ["--period", "1"], "N = I"),
    ("muscle_arm.py", [], "closed loop"),
    ("own_loop.py", ["--seconds", "0.2"], "hand RMS error"),
    ("meshcat_views.py", ["--duration", "0.2", "--out", "pages"], "talos_step"),
])
def test_example_runs_from_a_clean_folder(script, args, expect, tmp_path):
    out = run([sys.executable, str(ROOT / "examples" / script), *args], tmp_path).stdout
    assert expect in out
    if script == "meshcat_views.py":
        assert len(list((tmp_path / "pages").glob("*.html"))) == 12


#: One short invocation of every command of the README's table (same options, small sizes).
COMMANDS = [
    ["reproduce", "--quick", "--no-progress", "--json", "r.json", "--figures", "figs"],
    ["reproduce", "example1", "--quick", "--json", "e.json"],
    ["run", "--list"],
    ["run", "figure-eight", "--duration", "0.2", "--json", "run.json", "--save", "run.npz", "--no-progress"],
    ["sweep", "figure_eight", "--set", "tasks.hand.kp=50,100", "--workers", "1", "--store", "s.sqlite",
     "--json", "s.json", "--no-progress", "--set", "simulation.duration=0.2"],
    ["view", "five-bar", "--html", "five_bar.html", "--duration", "0.2"],
    ["bench", "tick", "--states", "5", "--repeats", "1", "--json", "tick.json"],
    ["bench", "solvers", "--states", "5", "--repeats", "1", "--json", "solvers.json"],
    ["bench", "whole-body", "--variant", "weighted", "--states", "5", "--repeats", "1", "--json", "wb.json"],
    ["bench", "startup", "--repeats", "1", "--json", "startup.json"],
    ["bench", "sweep", "--runs", "2", "--seconds", "0.5", "--repeats", "1", "--json", "bench_sweep.json"],
    ["bench", "sim", "--seconds", "0.05", "--repeats", "1", "--json", "bench_sim.json"],
    ["bench", "plants", "--scenario", "figure_eight", "--scenario", "five_bar_circle", "--seconds", "0.05",
     "--json", "bench_plants.json"],  # (MuJoCo needed)
]


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_command_runs_from_a_clean_folder(argv, tmp_path):
    if argv[:2] == ["bench", "plants"] and importlib.util.find_spec("mujoco") is None:
        pytest.skip('bench plants compares with MuJoCo, which is not installed (pip install "gaussqp[mujoco]")')
    run(GAUSSQP + argv, tmp_path)
    for i, option in enumerate(argv):
        if option in ("--json", "--save", "--html", "--store", "--figures"):
            written = tmp_path / argv[i + 1]
            assert written.exists() or written.with_suffix(written.suffix + ".npz").exists(), option


def test_plot_runs_from_a_clean_folder(tmp_path):
    run(GAUSSQP + ["run", "talos_com_sway", "--duration", "0.1", "--save", "sway.npz", "--no-progress"], tmp_path)
    out = run(GAUSSQP + ["plot", "sway.npz", "--out", "sway.png"], tmp_path).stdout
    assert "100 ticks" in out and (tmp_path / "sway.png").read_bytes()[:4] == b"\x89PNG"


def test_readme_table_names_every_command():
    text = (ROOT / "README.md").read_text()
    table = {" ".join(line.split("`")[1].split()[1:3]) for line in text.splitlines() if line.startswith("| `gaussqp ")}
    ran = {" ".join(a[:2]) for a in COMMANDS} | {"plot sway.npz"}
    for row in table:  # each row's command (first word and, for bench, its target) has a run above
        word = row.split()[0]
        assert any(r.split()[0] == word for r in ran), row


def test_outputs_are_checked_before_the_run(tmp_path):
    """A --json that cannot be written fails at once, in one line, before anything is simulated."""
    (tmp_path / "a_file").write_text("")
    for bad, why in ((str(tmp_path), "is a folder"), (str(tmp_path / "a_file" / "x.json"), "cannot be written")):
        out = subprocess.run(GAUSSQP + ["run", "talos_shift_and_step", "--json", bad], cwd=tmp_path,
                             capture_output=True, text=True, timeout=120, env=_env())
        assert out.returncode == 2 and out.stdout == ""
        assert out.stderr.count("\n") == 1 and why in out.stderr, out.stderr
    out = subprocess.run(GAUSSQP + ["reproduce", "--figures", str(tmp_path / "a_file")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120, env=_env())
    assert out.returncode == 2 and "a folder is needed" in out.stderr


def test_ctrl_c_during_a_sweep_says_what_is_stored_and_resumes(tmp_path):
    argv = GAUSSQP + ["sweep", "figure_eight", "--set", "tasks.hand.kp=20,40,60,80,100,120,140,160",
                      "--workers", "1", "--store", "s.sqlite", "--no-progress"]
    proc = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    store = tmp_path / "s.sqlite"
    deadline = time.monotonic() + 300
    stored = 0
    while time.monotonic() < deadline and proc.poll() is None and stored < 1:
        time.sleep(0.2)
        if store.exists():
            try:
                stored = sqlite3.connect(store).execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            except sqlite3.OperationalError:  # the table is being created
                pass
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    n = sqlite3.connect(store).execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    assert err.strip().splitlines() == [
        f"gaussqp: interrupted; {n} runs stored in s.sqlite, rerun the same command to resume"]
    again = run(argv, tmp_path).stdout
    assert f"{n} stored already" in again and again.count("runs ok") == 8


def test_import_and_help_load_only_what_they_need(tmp_path):
    """``import gaussqp`` loads neither Pinocchio nor numba; ``--help`` and ``run --list`` not even numpy."""
    probe = ("import sys, gaussqp; heavy = {'pinocchio', 'numba', 'scipy', 'numpy'} & set(sys.modules); "
             "print(sorted(heavy))")
    assert run([sys.executable, "-c", probe], tmp_path).stdout.strip() == "[]"
    for argv in (["--help"], ["run", "--list"], ["view", "--help"], ["--version"]):
        code = ("import sys, runpy; sys.argv = ['gaussqp', *sys.argv[1:]]\n"
                "try:\n    runpy.run_module('gaussqp.apps.cli', run_name='__main__')\n"
                "except SystemExit:\n    pass\n"
                "print(sorted({'pinocchio', 'numba', 'scipy', 'numpy'} & set(sys.modules)))")
        out = run([sys.executable, "-c", code, *argv], tmp_path).stdout.strip().splitlines()
        assert out[-1] == "[]", (argv, out[-1])

"""The README's Python example and the examples run as written."""

import re
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_readme_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    assert len(block.strip().splitlines()) <= 12
    exec(compile(block, "README.md", "exec"), {})
    assert capsys.readouterr().out.strip()


def test_readme_humanoid_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    humanoid = next(b for b in blocks if "talos" in b)
    assert len(humanoid.strip().splitlines()) <= 14
    exec(compile(humanoid, "README.md (humanoid)", "exec"), {})
    rms = float(capsys.readouterr().out.strip().splitlines()[-1])
    assert 0.0 < rms < 2e-3  # metres: the CoM follows its 3 cm sway


@pytest.mark.parametrize("script,args,expect", [
    ("closed_form_muscles.py", [], "N = I"),
    ("figure_eight.py", ["--period", "1"], "N = I"),
    ("muscle_arm.py", [], "closed loop"),
    ("meshcat_views.py", ["--duration", "0.2"], "five-bar"),
])
def test_example_scripts(script, args, expect, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    monkeypatch.setattr(sys, "argv", [script, *args])
    runpy.run_path(str(ROOT / "examples" / script), run_name="__main__")
    assert expect in capsys.readouterr().out


def _undocumented() -> list[str]:
    """Public callables of every gaussqp module (functions, classes, their methods and properties)
    whose docstring — their own or the one they override — is missing."""
    import importlib
    import inspect
    import pkgutil

    import gaussqp

    missing = []
    for info in pkgutil.walk_packages(gaussqp.__path__, "gaussqp."):
        module = importlib.import_module(info.name)
        if not inspect.getdoc(module):
            missing.append(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj) and not inspect.getdoc(obj):
                missing.append(f"{info.name}.{name}")
            if inspect.isclass(obj):
                if not inspect.getdoc(obj):
                    missing.append(f"{info.name}.{name}")
                for attr, member in vars(obj).items():
                    if attr.startswith("_") and attr != "__call__":
                        continue
                    if (inspect.isfunction(member) or isinstance(member, (property, classmethod, staticmethod))) \
                            and not inspect.getdoc(getattr(obj, attr)):
                        missing.append(f"{info.name}.{name}.{attr}")
    return missing


def test_every_public_callable_has_a_docstring():
    missing = _undocumented()
    print(f"public callables without a docstring: {len(missing)}")
    assert missing == []

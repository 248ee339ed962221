"""Every public callable is documented (the README's blocks and the examples run in ``test_readme.py``)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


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


def test_the_plants_table_in_the_docs_is_the_commands_output():
    """``docs/benchmarks.md`` shows the table ``gaussqp bench plants`` printed (``docs/results/bench_plants.txt``),
    which is :func:`~gaussqp.apps.bench.format_plants` of the run's JSON (``docs/results/bench_plants.json``)."""
    import json

    from gaussqp.apps.bench import format_plants

    report = json.loads((ROOT / "docs" / "results" / "bench_plants.json").read_text())
    table = "\n".join(line for line in format_plants(report).splitlines() if line.startswith("|"))
    assert table.count("\n") > 20 and "| five_bar_circle | 3 | tip | m |" in table
    assert table in (ROOT / "docs" / "results" / "bench_plants.txt").read_text()
    assert table in (ROOT / "docs" / "benchmarks.md").read_text()

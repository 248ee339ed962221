"""The names a user types: shipped scenarios (``tasks/*.toml``) and Meshcat views, in one spelling.

A name is written with underscores (``figure_eight``, ``talos_step``); a hyphen is read as an
underscore everywhere (``figure-eight`` finds the same file or view). An unknown name gets the
close matches (``difflib``) in its error. This module imports nothing heavy, so ``gaussqp run
--list`` and ``gaussqp --help`` start at once.
"""

from __future__ import annotations

import difflib
import sys
from collections.abc import Iterable
from pathlib import Path

from ..errors import ScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["VIEWS", "canonical", "close_matches", "resolve", "scenario_files", "tomllib", "view_name"]

#: The Meshcat scenes of ``gaussqp view`` (built by :mod:`gaussqp.apps.demos`) and what each shows.
VIEWS = {
    "figure_eight": "the Panda's hand on the paper's path",
    "muscle_arm": "four muscles that only pull, coloured by activation",
    "five_bar": "a closed chain tracing a circle",
    "acrobot": "tasks/acrobot_swing_up.toml: a double pendulum with an elbow motor only, swung up by energy "
               "pumping and balanced upright, the tip's path drawn",
    "diff_drive": "tasks/diff_drive_reach.toml: the Panda on a differential-drive base reaching 1.5 m to its left, "
                  "the wheels rolling without slipping, the hand's path drawn",
    "wall": "the hand sliding along a wall while pressing on it",
    "talos_sway": "tasks/talos_com_sway.toml",
    "talos_step": "tasks/talos_shift_and_step.toml",
    "talos_reach": "tasks/talos_reach_priorities.toml",
    "talos_push": "tasks/talos_push.toml",
    "talos_walk": "tasks/talos_walk.toml, its footsteps and planned ZMP and CoM paths on the floor, the measured "
                  "centre of pressure and CoM as moving markers with their tracks",
    "go2_trot": "tasks/go2_trot.toml, the quadruped trotting on point feet: each foot's contact force, the CoM's "
                "ground projection and the gait's planned footholds",
}


def canonical(name: str) -> str:
    """``name`` in the one spelling: hyphens read as underscores."""
    return name.replace("-", "_")


def close_matches(name: str, choices: Iterable[str], n: int = 3) -> str:
    """``"; did you mean 'a' or 'b'?"`` for the (at most ``n``) choices close to ``name``, closest
    first (empty if none are)."""
    hint = difflib.get_close_matches(canonical(name), [canonical(c) for c in choices], n=n, cutoff=0.5)
    return f"; did you mean {' or '.join(repr(h) for h in hint)}?" if hint else ""


def view_name(name: str) -> str:
    """The view ``name`` in its one spelling; :class:`~gaussqp.ScenarioError` with close matches
    if there is no such view."""
    view = canonical(name)
    if view not in VIEWS:
        raise ScenarioError(f"unknown view {name!r}{close_matches(name, VIEWS)} (views: {', '.join(VIEWS)})")
    return view


def scenario_files() -> list[Path]:
    """The scenario files gaussqp ships (repository ``tasks/`` or the installed copy)."""
    here = Path(__file__).resolve().parents[1]  # the gaussqp package
    for folder in (here / "scenarios", here.parent / "tasks"):
        if folder.is_dir():
            return sorted(folder.glob("*.toml"))
    return []


def resolve(name: str | Path) -> Path:
    """A scenario by path, or a shipped one by name: ``"figure_eight"``, ``"figure-eight"``,
    ``"figure_eight.toml"`` or ``"tasks/figure_eight.toml"`` all find the copy installed with
    gaussqp from any folder."""
    path = Path(name)
    if path.is_file():
        return path
    if path.is_dir():
        raise ScenarioError(f"{path} is a folder; give one scenario file (`gaussqp run --list` lists the shipped ones)")
    shipped = {p.stem: p for p in scenario_files()}
    stem = canonical(path.name[:-5] if path.name.endswith(".toml") else path.name)
    if stem in shipped and (path.parent == Path(".") or path.parent.name == "tasks"):
        return shipped[stem]
    raise ScenarioError(f"scenario file {path} does not exist{close_matches(stem, shipped)} "
                        f"(shipped: {', '.join(sorted(shipped))}; `gaussqp run --list` says what each does)")

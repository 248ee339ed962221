"""A run's log: what every tick decided and what the plant did, as named arrays with units.

A :class:`Log` is a read-only mapping ``name → array`` whose first axis is the tick (``t``, ``q``,
``v``, ``u``, ``qdd``, ``residual/<task>``, ``level_residual/<k>``, ``wrench/<contact>``,
``active_count``, ``iterations``, ``relaxed``, ``qp``, ``tick_time_s``, ``task_position/<task>``,
``task_target/<task>``, and for a plant with contacts or loops ``plant_force`` and ``gap``), with
:attr:`Log.units` (SI, by name) and :attr:`Log.meta` (the run's settings). :meth:`Log.save`
writes one ``.npz`` file; :func:`load_log` reads it back (numpy's own format: arrays exact, no
extra dependency). :meth:`Log.to_pandas` gives a table with one column per component, where
pandas is installed. ``gaussqp plot LOG --out PNG`` draws the first pictures to look at.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from .errors import DefinitionError, StorageError, UnknownEntryError


class Log(Mapping):
    """Named arrays of one run (first axis: ticks), their units and the run's settings."""

    def __init__(self, arrays: dict[str, np.ndarray], units: dict[str, str], meta: dict) -> None:
        self._arrays = {str(k): np.asarray(v) for k, v in arrays.items()}
        self.units = dict(units)  #: unit of each array, by name ("" for a pure number)
        self.meta = dict(meta)  #: the run's settings: robot, metric, dt, the solve paths' names, …

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._arrays:
            raise UnknownEntryError(f"no log entry {name!r}; the log has {sorted(self._arrays)}")
        return self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        return f"Log({len(self['t'])} ticks, {len(self)} entries)"

    def group(self, prefix: str) -> dict[str, np.ndarray]:
        """The entries ``prefix/<name>`` by ``<name>`` (e.g. ``group("wrench")``: each contact's wrench)."""
        head = prefix.rstrip("/") + "/"
        return {k[len(head):]: v for k, v in self._arrays.items() if k.startswith(head)}

    def save(self, path: str | Path) -> Path:
        """Write every array, the units and the settings to ``path`` (``.npz``); the path written.
        A :class:`~gaussqp.StorageError` naming the path if it cannot be written."""
        path = Path(path)
        info = json.dumps({"units": self.units, "meta": self.meta}, default=_jsonable)
        try:
            np.savez_compressed(path, __info__=np.array(info), **self._arrays)  # type: ignore[arg-type]
        except OSError as exc:
            raise StorageError(f"cannot write the log to {path}: {exc.strerror or exc}") from None
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    def plot(self, path: str | Path, title: str | None = None) -> Path:
        """The first pictures of the run written to ``path`` (PNG, SVG or PDF by its suffix), as
        ``gaussqp plot`` draws them: task errors, torques against their bounds, each contact's
        normal force, active rows and compute time per tick (:func:`gaussqp.apps.plots.log_overview`);
        the path written."""
        from .apps.plots import log_overview

        return log_overview(self, path, title)

    def to_pandas(self):
        """One row per tick, one column per component (``q[3]``, ``wrench/left[2]``), indexed by
        ``t`` — a :class:`~gaussqp.DefinitionError` if pandas is not installed."""
        try:
            import pandas as pd
        except ImportError:
            raise DefinitionError("Log.to_pandas needs pandas (pip install pandas)") from None
        n = len(self["t"])
        columns: dict[str, np.ndarray] = {}
        for name, x in self._arrays.items():
            if name == "t" or x.ndim == 0 or x.shape[0] != n:
                continue
            flat = x.reshape(n, -1)
            if flat.shape[1] == 1 and x.ndim == 1:
                columns[name] = flat[:, 0]
            else:
                columns.update({f"{name}[{i}]": flat[:, i] for i in range(flat.shape[1])})
        return pd.DataFrame(columns, index=pd.Index(self["t"], name="t"))


def load_log(path: str | Path) -> Log:
    """The :class:`Log` written by :meth:`Log.save` (or ``SimulationResult.save``, ``gaussqp run
    --save``); a :class:`~gaussqp.StorageError` naming the file if it is not one."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            if "__info__" not in z.files:
                raise StorageError(f"log {path}: not a gaussqp log (no __info__ entry)")
            info = json.loads(str(z["__info__"]))
            arrays = {k: z[k] for k in z.files if k != "__info__"}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:  # (JSONDecodeError is a ValueError)
        raise StorageError(f"cannot read the log {path}: {exc}") from None
    for key in ("t", "q", "v", "u"):
        if key not in arrays:
            raise StorageError(f"log {path}: has no {key!r} array")
    return Log(arrays, info.get("units", {}), info.get("meta", {}))


class Recorder:
    """Collects a :class:`~gaussqp.Command`'s fields tick by tick (for :func:`gaussqp.simulate`)."""

    def __init__(self, n_ticks: int, tasks: list, nv: int) -> None:
        self.n = n_ticks
        self.arrays: dict[str, np.ndarray] = {
            "qdd": np.zeros((n_ticks, nv)), "active_count": np.zeros(n_ticks, dtype=np.int32),
            "iterations": np.full(n_ticks, -1, dtype=np.int64), "relaxed": np.zeros(n_ticks, dtype=bool),
            "qp": np.zeros(n_ticks, dtype=bool), "tick_time_s": np.zeros(n_ticks),
            "path_index": np.zeros(n_ticks, dtype=np.int32)}
        self.arrays.update({f"residual/{t.name}": np.zeros(n_ticks) for t in tasks})
        self.paths: list[str] = []
        self.active: dict[str, int] = {}  # how many ticks each row was active on

    def record(self, k: int, cmd) -> None:
        """Tick ``k``'s command."""
        a = self.arrays
        active = cmd.active  # (worked out on reading: once)
        a["qdd"][k] = cmd.qdd
        a["active_count"][k] = len(active)
        a["iterations"][k] = -1 if cmd.iterations is None else cmd.iterations
        a["relaxed"][k] = cmd.relaxed
        a["qp"][k] = cmd.path != "closed-form"
        a["tick_time_s"][k] = cmd.time_s
        if cmd.path not in self.paths:
            self.paths.append(cmd.path)
        a["path_index"][k] = self.paths.index(cmd.path)
        for name, r in cmd.residuals.items():  # (a task added during the run: zeros before it)
            a.setdefault(f"residual/{name}", np.zeros(self.n))[k] = r
        for i, level in enumerate(cmd.levels):
            a.setdefault(f"level_residual/{i}", np.zeros(self.n))[k] = level.residual
        for name, w in cmd.wrenches.items():  # a contact not made at a tick exerts nothing: zeros
            a.setdefault(f"wrench/{name}", np.zeros((self.n, 6)))[k] = w
        for label in active:
            self.active[label] = self.active.get(label, 0) + 1


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return str(x)

"""Matplotlib figures of the paper's evaluation (Figs. 2–4), written as PNG files."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

from .evaluation import Run  # noqa: E402

_STYLE = {"M^-2": dict(color="tab:blue"), "M^-1": dict(color="tab:orange"), "I": dict(color="tab:green")}


def save(fig, path: str | Path) -> Path:
    """Lay out ``fig``, write it to ``path`` (PNG, 120 dpi; folders made as needed) and close it."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def hand_paths(runs: list[Run], cycle_s: float, model: str, path: Path) -> Path:
    """Figs. 2 / 3: the hand's x–z and y–z paths for the three laws against the desired path."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    chosen = [r for r in runs if r.cycle_s == cycle_s and r.model == model]
    for run in chosen:
        x = run.result.task_position["hand"]
        for ax, (i, j) in zip(axes, ((0, 2), (1, 2))):
            ax.plot(x[:, i], x[:, j], label=f"N = {run.metric}", lw=1.2, **_STYLE[run.metric])
    if chosen:
        xd = chosen[0].result.task_target["hand"]
        for ax, (i, j), lab in zip(axes, ((0, 2), (1, 2)), ("x", "y")):
            ax.plot(xd[:, i], xd[:, j], "k-", lw=0.6, label="desired")
            ax.set_xlabel(f"{lab} [m]")
            ax.set_ylabel("z [m]")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
    axes[0].set_title("x–z plane")
    axes[1].set_title("y–z plane")
    axes[1].legend(loc="best", fontsize=8)
    fig.suptitle(f"Figure-eight at {cycle_s:g} s per cycle ({model} model)")
    return save(fig, path)


def major_joints(runs: list[Run], cycle_s: float, model: str, path: Path) -> Path:
    """Fig. 4: the four major joints (panda joints 1–4) over time for the three laws."""
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for run in (r for r in runs if r.cycle_s == cycle_s and r.model == model):
        for j, ax in enumerate(axes):
            ax.plot(run.result.t, run.result.q[:, j], label=f"N = {run.metric}", lw=1.2, **_STYLE[run.metric])
    for j, ax in enumerate(axes):
        ax.set_ylabel(f"q{j + 1} [rad]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Major joints, {cycle_s:g} s per cycle ({model} model)")
    return save(fig, path)


def write_figures(runs: list[Run], folder: Path) -> list[Path]:
    """All figures of the reproduction into ``folder``: Figs. 2/3 per model, Fig. 4 (fast) per model."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for model in dict.fromkeys(r.model for r in runs):
        out.append(hand_paths(runs, 8.0, model, folder / f"fig2_slow_{model}.png"))
        out.append(hand_paths(runs, 4.0, model, folder / f"fig3_fast_{model}.png"))
        out.append(major_joints(runs, 4.0, model, folder / f"fig4_joints_fast_{model}.png"))
    return out


def solver_bars(rows: list[dict], path: Path) -> Path:
    """``gaussqp bench solvers``: median µs per tick for each solver, one group per problem."""
    import numpy as np

    problems = list(dict.fromkeys(r["problem"] for r in rows))
    names = list(dict.fromkeys(r["solver"] for r in rows))
    fig, ax = plt.subplots(figsize=(11, 4.5))
    width = 0.8 / len(names)
    for i, name in enumerate(names):
        vals = [next((r["us_median"] or np.nan) for r in rows if r["problem"] == p and r["solver"] == name)
                for p in problems]
        ax.bar(np.arange(len(problems)) + i * width, vals, width, label=name)
    ax.set_xticks(np.arange(len(problems)) + 0.4 - width / 2)
    ax.set_xticklabels(problems, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("µs per control tick (median)")
    ax.legend(fontsize=8, ncol=len(names), loc="upper center", bbox_to_anchor=(0.5, -0.1))
    ax.grid(alpha=0.3, axis="y")
    return save(fig, path)


def log_overview(log, path: str | Path, title: str | None = None) -> Path:
    """``gaussqp plot``: the first pictures of a run (:class:`gaussqp.log.Log`), four panels over
    time — each task's error ``‖x_d − x‖`` (log scale, in its units); every actuator's command
    as a fraction of its bound ``u / u_max`` (±1: the bound); each contact's normal force
    (``wrench/<name>``'s vertical force, world z) where there are contacts; and the number of
    active inequality rows with the tick's compute time (µs)."""
    import numpy as np

    t = log["t"]
    contacts = log.group("wrench")
    fig, axes = plt.subplots(4 if contacts else 3, 1, figsize=(9.0, 10.0 if contacts else 7.8), sharex=True)
    err = axes[0]
    units = log.meta.get("task_units", {})
    for name, pos in log.group("task_position").items():
        e = np.linalg.norm(log[f"task_target/{name}"] - pos, axis=1)
        err.semilogy(t, np.maximum(e, 1e-16), label=f"{name} [{units.get(name, '')}]")
    err.set_ylabel("task error ‖x_d − x‖")
    err.legend(fontsize=8, loc="upper right")
    nu = log["u"].shape[1]
    u_max = np.array([np.inf if b is None else b for b in log.meta.get("u_max", [None] * nu)], dtype=float)
    u_min = np.array([-np.inf if b is None else b for b in log.meta.get("u_min", [None] * nu)], dtype=float)
    ratio = np.where(log["u"] >= 0, log["u"] / np.where(np.isfinite(u_max) & (u_max > 0), u_max, np.inf),
                     -log["u"] / np.where(np.isfinite(u_min) & (u_min < 0), u_min, -np.inf))
    axes[1].plot(t, ratio, lw=0.6)
    axes[1].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[1].axhline(-1.0, color="k", lw=0.8, ls="--")
    axes[1].set_ylabel(f"u / bound ({log.meta.get('actuator_unit', '')} over its limit)")
    row = 2
    if contacts:
        for name, w in contacts.items():
            axes[row].plot(t, w[:, 2], label=name)
        axes[row].set_ylabel("normal force [N] (world z)")
        axes[row].legend(fontsize=8, loc="upper right")
        row += 1
    ax = axes[row]
    if "active_count" in log:
        ax.step(t, log["active_count"], where="post", color="tab:red", label="active rows")
    ax.set_ylabel("active inequality rows")
    if "tick_time_s" in log:
        ax2 = ax.twinx()
        ax2.plot(t, 1e6 * log["tick_time_s"], color="tab:gray", lw=0.5)
        ax2.set_ylabel("tick compute [µs]", color="tab:gray")
    ax.set_xlabel("t [s]")
    axes[0].set_title(title or f"{log.meta.get('robot', '')}, metric {log.meta.get('metric', '')}")
    return save(fig, path)

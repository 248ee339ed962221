"""The largest forward push Talos survives standing (``talos_push``: 0.1 s on ``torso_2_link`` at
t = 0.5 s), with the old stack (CoM hard, posture 1e-3) and the new one (CoM hard, torso upright,
angular momentum damped, posture 1, joint limits) — docs/benchmarks.md, "Pushes survived standing".

The forces are swept with ``gaussqp sweep`` (the commands in ``COMMANDS``, run first); this script
reads each run's status and ``fell`` from the two stores (the sweep's printed and ``--json``
summary has neither: ``fell`` is in the store's ``runs.metrics``), then runs a few of the forces
again to measure what the sweep does not: the torso's and the pelvis's largest tilt from upright,
the head's lowest height, the posture RMS, how far joints went past their limits, the angular
momentum, and the soles' contact report. It also runs the four scenarios whose stacks changed
(``talos_push`` at its 150 N and the three reaches), old file against new, for the same numbers.
Writes ``push_sweep.json`` and ``push_sweep.txt`` here.

    python docs/results/push_sweep.py /tmp/up/push_old.sqlite /tmp/up/push_new.sqlite
"""

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaussqp.apps.scenario import read_scenario, scenario_from_data
from gaussqp.apps.sweep import configure
from gaussqp.errors import GaussQPError
from gaussqp.sim import contact_report

HERE = Path(__file__).parent
OLD_REVISION = "b2eacad"  #: the last revision with the old stacks (tasks/talos_push.toml and the reaches)
COMMANDS = [
    f"git show {OLD_REVISION}:tasks/talos_push.toml > /tmp/old_push.toml",
    "gaussqp sweep /tmp/old_push.toml --set 'pushes.0.force=[150.0,0.0,0.0],[175.0,0.0,0.0],[180.0,0.0,0.0],"
    "[185.0,0.0,0.0],[190.0,0.0,0.0],[195.0,0.0,0.0],[200.0,0.0,0.0],[250.0,0.0,0.0]' --workers 2 "
    "--store /tmp/up/push_old.sqlite --json /tmp/up/push_old_summary.json --no-progress",
    "gaussqp sweep talos_push --set 'pushes.0.force=[150.0,0.0,0.0],[200.0,0.0,0.0],[250.0,0.0,0.0],[300.0,0.0,0.0],"
    "[350.0,0.0,0.0],[375.0,0.0,0.0],[400.0,0.0,0.0],[450.0,0.0,0.0]' --workers 2 "
    "--store /tmp/up/push_new.sqlite --json /tmp/up/push_new_summary.json --no-progress",
    "gaussqp sweep talos_push --set 'pushes.0.force=[325.0,0.0,0.0],[340.0,0.0,0.0],[355.0,0.0,0.0],[360.0,0.0,0.0],"
    "[365.0,0.0,0.0],[370.0,0.0,0.0]' --workers 2 "
    "--store /tmp/up/push_new.sqlite --json /tmp/up/push_new_fine_summary.json --no-progress",
    "python docs/results/push_sweep.py /tmp/up/push_old.sqlite /tmp/up/push_new.sqlite",
]
#: the forces [N] run again for the body's shape (the stores say only whether they stood)
DETAIL_N = {"old": (100.0, 150.0, 190.0), "new": (150.0, 190.0, 250.0, 300.0, 360.0)}


def tilt_deg(R: np.ndarray) -> float:
    """The angle [deg] between a frame's z axis and the world's vertical."""
    return float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))


def stored(store: str) -> dict[float, dict]:
    """Per force [N]: the run's status, whether it fell, and the error's first line."""
    out = {}
    for config, status, error, metrics in sqlite3.connect(store).execute(
            "SELECT config, status, error, metrics FROM runs"):
        force = json.loads(config)["pushes.0.force"][0]
        out[force] = {"status": status, "fell": json.loads(metrics).get("fell"),
                      "error": None if error is None else error.splitlines()[0]}
    return dict(sorted(out.items()))


def detail(path: Path, force: float | None = None) -> dict:
    """One run of the file (its push's force set to ``force`` [N] if given): the body's shape,
    momentum and contacts."""
    overrides = [] if force is None else [("pushes.0.force", [force, 0.0, 0.0])]
    scenario = scenario_from_data(path, configure(path.read_text(encoding="utf-8"), overrides))
    try:
        result = scenario.run()
    except GaussQPError as exc:
        return {"force_n": force, "error": str(exc).splitlines()[0]}
    robot = scenario.plant
    model, data = robot.model, robot.model.createData()
    frames = {name: model.getFrameId(name) for name in ("torso_2_link", "base_link", "head_2_link")}
    tilt = {"torso_2_link": [], "base_link": []}
    head, h_ang = [], []
    names = list(model.names)[2:]
    rest = [i for i, n in enumerate(names) if not n.startswith(("arm_right", "gripper_right"))]
    for q, v in zip(result.q, result.v):
        pin.framesForwardKinematics(model, data, q)
        for name in tilt:
            tilt[name].append(tilt_deg(data.oMf[frames[name]].rotation))
        head.append(data.oMf[frames["head_2_link"]].translation[2])
        h_ang.append(np.linalg.norm(pin.computeCentroidalMomentum(model, data, q, v).angular))
    q_act = result.q[:, 7:]
    dq_rest = (q_act - robot.q_rest[7:])[:, rest]
    past = np.maximum(model.lowerPositionLimit[7:] - q_act, q_act - model.upperPositionLimit[7:]).max()
    report = contact_report(result, robot)
    soles = report["soles"].values()
    return {"force_n": force, "fell": report["fell"],
            "torso_tilt_max_deg": max(tilt["torso_2_link"]), "torso_tilt_end_deg": tilt["torso_2_link"][-1],
            "pelvis_tilt_max_deg": max(tilt["base_link"]), "pelvis_tilt_end_deg": tilt["base_link"][-1],
            "head_start_m": head[0], "head_lowest_m": min(head), "posture_rms_rad": result.rms_errors["posture"],
            "posture_rms_without_right_arm_rad": float(np.sqrt(np.mean(np.sum(dq_rest**2, axis=1)))),
            "hand_rms_m": result.rms_errors.get("hand"),
            "com_rms_m": result.rms_errors["com"], "past_joint_limits_max_rad": max(float(past), 0.0),
            "angular_momentum_max": max(h_ang), "angular_momentum_end": h_ang[-1],
            "min_normal_force_n": min(s["min_normal_force_n"] for s in soles),
            "max_slip_m": max(s["max_slip_m"] for s in soles),
            "min_cop_margin_m": min(s["min_cop_margin_m"] for s in soles if s["min_cop_margin_m"] is not None)}


SCENARIOS = ("talos_push", "talos_reach_priorities", "talos_reach_torso_priorities", "talos_reach_weighted")


def old_file(name: str) -> Path:
    """The scenario file as it was at :data:`OLD_REVISION` (written to /tmp)."""
    text = subprocess.run(["git", "show", f"{OLD_REVISION}:tasks/{name}.toml"], capture_output=True, text=True, cwd=HERE,
                          check=True).stdout
    path = Path(f"/tmp/old_{name}.toml")
    path.write_text(text)
    return path


def row(label: str, d: dict) -> str:
    """One line of the body table."""
    if "error" in d:
        return f"  {label} | stopped: {d['error'][:100]}"
    hand = "" if d.get("hand_rms_m") is None else f" | hand RMS {d['hand_rms_m'] * 1e3:.1f} mm"
    return (f"  {label} | {d['torso_tilt_max_deg']:6.1f} / {d['torso_tilt_end_deg']:5.1f}"
            f"           | {d['pelvis_tilt_max_deg']:5.1f} / {d['pelvis_tilt_end_deg']:5.1f}"
            f"           | {d['head_lowest_m']:.3f} (of {d['head_start_m']:.3f}) | {d['posture_rms_rad']:.3f} "
            f"({d['posture_rms_without_right_arm_rad']:.3f})"
            f"  | {d['past_joint_limits_max_rad']:.3f}                 "
            f"| {d['angular_momentum_max']:5.1f} / {d['angular_momentum_end']:5.2f}       "
            f"| {d['min_normal_force_n']:6.1f}     | {d['max_slip_m'] * 1e3:6.2f}    "
            f"| {d['min_cop_margin_m'] * 1e3:5.1f}{'' if not d['fell'] else ' | FELL'}{hand}")


HEADER = ("  {:<32} | torso tilt max/end [deg] | pelvis tilt max/end [deg] | head lowest [m] | posture RMS (without the "
          "right arm) [rad] | past joint limits [rad] | |L| max/end [kg m²/s] | min Fz [N] | slip [mm] | CoP margin [mm]")


def main(old_store: str, new_store: str) -> None:
    revision = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=HERE).stdout.strip()
    old_path = old_file("talos_push")
    new_path, _ = read_scenario("talos_push")
    sweeps = {"old": stored(old_store), "new": stored(new_store)}
    limits = {k: max((f for f, r in runs.items() if r["status"] == "ok" and not r["fell"]), default=None)
              for k, runs in sweeps.items()}
    details = {"old": [detail(old_path, f) for f in DETAIL_N["old"]], "new": [detail(new_path, f) for f in DETAIL_N["new"]]}
    scenarios = {name: {"old": detail(old_file(name)), "new": detail(read_scenario(name)[0])} for name in SCENARIOS}
    out = {"revision": revision, "commands": COMMANDS, "largest_push_survived_n": limits, "sweeps": sweeps,
           "details": details, "scenarios": scenarios}
    (HERE / "push_sweep.json").write_text(json.dumps(out, indent=1) + "\n")
    lines = [f"# {c}" for c in COMMANDS] + [f"# (revision {revision}; old stack: {OLD_REVISION}:tasks/talos_push.toml)", ""]
    lines.append("The sweeps (status and fell from the stores):")
    for key, runs in sweeps.items():
        for force, r in runs.items():
            state = ("stood" if not r["fell"] else "FELL") if r["status"] == "ok" else f"stopped: {r['error'][:110]}"
            lines.append(f"  {key} {force:5.0f} N: {state}")
    lines.append(f"largest push survived standing: old {limits['old']:.0f} N, new {limits['new']:.0f} N")
    lines.append("")
    lines.append("The body over the run (2.5 s; tilt: a frame's z axis from the vertical):")
    lines.append(HEADER.format("stack, push"))
    for key, rows in details.items():
        for d in rows:
            lines.append(row(f"{key:3} {d['force_n']:5.0f} N{'':<22}", d))
    lines.append("")
    lines.append(f"The scenarios as shipped, old ({OLD_REVISION}) and new stack, the whole run:")
    lines.append(HEADER.format("scenario, stack"))
    for name, runs in scenarios.items():
        for key, d in runs.items():
            lines.append(row(f"{name:<28} {key:3}", d))
    (HERE / "push_sweep.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(*(sys.argv[1:3] if len(sys.argv) >= 3 else ("/tmp/up/push_old.sqlite", "/tmp/up/push_new.sqlite")))

"""The nonholonomic reach (``tasks/diff_drive_reach.toml``) on its differential-drive base, and
the same stack on a holonomic base (``panda_omni``: the rolling constraint dropped, the base
driven directly) — what the constraint costs. Per run: each task's RMS error and its error at the
end, the largest velocity across the wheels' plane, the base's path, the wheels' and arm's largest
torques, the largest one-tick torque change, the tick's median time and the real-time factor.
Writes diff_drive.json beside this file.

    python docs/results/diff_drive.py > docs/results/diff_drive.txt
"""

import json
from pathlib import Path

import numpy as np

from gaussqp.apps.scenario import read_scenario, scenario_from_data


def run(robot: str) -> dict:
    path, data = read_scenario("diff_drive_reach")
    data["robot"]["name"] = robot
    scenario = scenario_from_data(path, data)
    result = scenario.run()
    lateral = np.abs(-np.sin(result.q[:, 2]) * result.v[:, 0] + np.cos(result.q[:, 2]) * result.v[:, 1])
    x, y = result.q[:, 0], result.q[:, 1]
    end = {name: float(np.linalg.norm(result.task_target[name][-1] - result.task_position[name][-1]))
           for name in result.rms_errors}
    names = scenario.controller.robot.actuator_names
    base_u = [i for i, n in enumerate(names) if n.startswith(("wheel", "base"))]
    arm_u = [i for i, n in enumerate(names) if n.startswith("panda")]
    out = {"robot": robot, "rms_errors": result.rms_errors, "end_errors": end,
           "max_lateral_velocity_mps": float(lateral.max()),
           "base_distance_m": float(np.hypot(np.diff(x), np.diff(y)).sum()),
           "base_end": [float(x[-1]), float(y[-1]), float(result.q[-1, 2])],
           "max_base_actuator": float(np.abs(result.u[:, base_u]).max()),
           "max_arm_torque_nm": float(np.abs(result.u[:, arm_u]).max()),
           "max_torque_jump": float(np.abs(np.diff(result.u, axis=0)).max()),
           "tick_median_s": float(np.median(result.ticks["tick_time_s"])),
           "realtime_factor": result.realtime_factor}
    print(f"{robot}: RMS hand {out['rms_errors']['hand']:.3g} m, heading {out['rms_errors']['heading']:.3g} rad, "
          f"arm posture {out['rms_errors']['arm']:.3g} rad; at the end hand {end['hand']:.3g} m, arm posture "
          f"{end['arm']:.3g} rad")
    print(f"  largest velocity across the wheels {out['max_lateral_velocity_mps']:.3g} m/s; base drove "
          f"{out['base_distance_m']:.2f} m to ({x[-1]:.3f}, {y[-1]:.3f}) m, heading {result.q[-1, 2]:.3f} rad")
    unit = "N·m per wheel" if robot.endswith("drive") else "N or N·m"
    print(f"  largest base actuator {out['max_base_actuator']:.3g} ({unit}), "
          f"arm torque {out['max_arm_torque_nm']:.3g} N·m, one-tick change {out['max_torque_jump']:.3g}; tick "
          f"{out['tick_median_s'] * 1e6:.0f} µs (median), {out['realtime_factor']:.2f}× real time")
    return out


if __name__ == "__main__":
    rows = [run("panda_diff_drive"), run("panda_omni")]
    (Path(__file__).with_name("diff_drive.json")).write_text(json.dumps(rows, indent=1) + "\n")

"""Random contact ramps under strict priorities (issue 25): Talos, G1 and Go2 standing on all their
feet, 2 to 4 task levels (CoM; an upright torso or base; a second posture; posture), a random
foot's contact ramped out over 0.1 s from t = 0 and made again over 0.1 s from t = 0.15 s, a
tick every 5 ms — how many ticks raise, and the worst level stationarity of those answered.

    python docs/results/priorities_ramps.py [seed] [cases]
"""

import collections
import sys

import numpy as np

import gaussqp
from gaussqp.constraints import TorqueBounds

FEET = {"talos": (("left_sole_link", "right_sole_link"), "sole", "torso_2_link"),
        "g1": (("left_ankle_roll_link", "right_ankle_roll_link"), "sole", "torso_link"),
        "go2": (("FL_foot", "FR_foot", "RL_foot", "RR_foot"), "point", "base")}


def contact(kind, frame, i):
    return gaussqp.SoleContact(frame, name=f"c{i}") if kind == "sole" else gaussqp.PointContact(frame, name=f"c{i}")


def main(seed: int = 0, cases: int = 60) -> None:
    robots = {name: gaussqp.load_robot(name) for name in FEET}
    rng = np.random.default_rng(seed)
    stats: collections.Counter = collections.Counter()
    worst = 0.0
    for case in range(cases):
        name = list(FEET)[case % 3]
        robot, (frames, kind, upright) = robots[name], FEET[name]
        q = robot.q_rest.copy()
        q[7:] += rng.normal(0, 0.05, robot.nv - 6)
        q = robot.configuration(q)
        v = rng.normal(0, 0.1, robot.nv) * (case % 2)
        robot.update(q, v)
        levels = int(rng.integers(2, 5))
        tasks = [gaussqp.CoMTask(robot.com() + rng.normal(0, 0.01, 3), kp=50, kd=10, priority=0)]
        if levels >= 3:
            tasks.append(gaussqp.OrientationTask(upright, np.eye(3), kp=30, priority=1, name="upright"))
        if levels >= 4:
            tasks.append(gaussqp.PostureTask(kp=5, priority=2, name="posture 2"))
        tasks.append(gaussqp.PostureTask(kp=10, priority=levels - 1))
        ctrl = gaussqp.Controller(robot, tasks, metric="torque-limited", joint_law=gaussqp.GravityCompensation(),
                                  contacts=[contact(kind, f, i) for i, f in enumerate(frames)],
                                  constraints=[TorqueBounds()])
        foot = int(rng.integers(len(frames)))
        ctrl.remove_contact(f"c{foot}", 0.0, 0.1)
        raised = False
        for t in np.round(np.arange(0.0, 0.2501, 0.005), 6):
            if abs(t - 0.15) < 1e-9:
                ctrl.add_contact(contact(kind, frames[foot], foot), float(t), 0.1)
            try:
                cmd = ctrl.compute(q, v, float(t))
                stats["ticks answered"] += 1
                worst = max(worst, max(r.stationarity for r in cmd.levels))
                stats["levels at their iteration cap"] += sum(r.status != "optimal" for r in cmd.levels)
            except gaussqp.GaussQPError as exc:
                stats[f"ticks raising {type(exc).__name__}"] += 1
                raised = True
        stats["cases with a raise" if raised else "cases without a raise"] += 1
    for key, count in sorted(stats.items()):
        print(f"{count:6d}  {key}")
    print(f"worst level stationarity {worst:.1e}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))

"""``talos_shift_and_step`` (docs/design.md, "Strict priorities"; docs/performance.md, "The other
scenarios"): the largest one-tick torque change outside and inside the two contact ramps
(1.6–1.81 s and 3.7–3.91 s, as ``tests/test_whole_body.py::test_shift_and_step``), the number of
one-tick changes above 2 N·m, each sole's contact report and the task errors. For the old
hierarchy, run it with ``PYTHONPATH`` pointing at a checkout of revision ``fc26efb``:

    python docs/results/step_torque_jumps.py
"""

import numpy as np

from gaussqp.apps.scenario import load_scenario
from gaussqp.sim import contact_report


def main() -> None:
    scenario = load_scenario("talos_shift_and_step")
    result = scenario.run()
    jump = np.abs(np.diff(result.u, axis=0)).max(axis=1)
    t = result.t[1:]
    events = ((t >= 1.6) & (t <= 1.81)) | ((t >= 3.7) & (t <= 3.91))
    print(f"largest one-tick torque change outside the ramps: {jump[~events].max():.3g} N·m; "
          f"inside: {jump[events].max():.3g} N·m")
    print(f"one-tick changes above 2 N·m: {int(np.sum(jump > 2.0))}")
    report = contact_report(result, scenario.plant)
    for sole, r in report["soles"].items():
        print(sole, {k: (round(v, 6) if isinstance(v, float) else v) for k, v in r.items()})
    print("CoM RMS m", result.rms_errors.get("com"), "foot RMS m", result.rms_errors.get("right foot"),
          "fell", report["fell"])


if __name__ == "__main__":
    main()

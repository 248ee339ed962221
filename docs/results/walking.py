"""The walking scenarios of docs/walking.md, one closed-loop run each with the shipped files, and
``talos_walk_push`` with its push's force swept: per run the walk's report (steps landed where
planned, distance, speed, CoM and ZMP RMS against the pattern, the largest torque step away from
contact changes, the tick's median time), each sole's contact report (least normal force,
largest slip within a stance, least CoP margin), the posture and torso RMS, whether it fell, and
the real-time factor — or the error that stopped it. Writes walking.json beside this file.

    python docs/results/walking.py > docs/results/walking.txt
"""

import json
from pathlib import Path

from talos_scenarios import attempt  # (beside this file)

from gaussqp.sim import contact_report

SCENARIOS = ("talos_walk", "g1_walk", "talos_walk_push")
PUSHES_N = (100.0, 150.0, 175.0, 200.0)


def run(name: str, overrides=()) -> dict:
    label, scenario, result = attempt(name, overrides)
    if isinstance(result, str):
        return {"run": label, "error": result}
    walk = scenario.walk.report(result, scenario.plant)
    contacts = contact_report(result, scenario.plant)
    rms = result.rms_errors
    upright = {k: v for k, v in rms.items() if k in ("posture", "torso", "pelvis")}
    print(f"{label}: {walk['steps_completed']} of {walk['steps_planned']} steps, {walk['distance_m']:.2f} m at "
          f"{walk['mean_speed_mps']:.3f} m/s, fell: {contacts['fell']}; CoM {walk['com_rms_m'] * 1e3:.2f} mm, ZMP "
          f"{walk['zmp_rms_m'] * 1e3:.1f} mm RMS; torque step {walk['max_torque_jump']:.3g}; tick "
          f"{walk['tick_median_s'] * 1e6:.0f} µs; {result.realtime_factor:.2f}× real time; RMS "
          + ", ".join(f"{k} {v:.3g} rad" for k, v in upright.items()))
    for sole, r in contacts["soles"].items():
        print(f"  {sole}: {r['stances']} stances, min normal force {r['min_normal_force_n']:.3g} N, max slip "
              f"{r['max_slip_m'] * 1e3:.3g} mm, min CoP margin {r['min_cop_margin_m'] * 1e3:.2f} mm "
              f"({r['min_cop_margin_support_m'] * 1e3:.2f} mm while supporting)")
    return {"run": label, "walk": walk, "contacts": contacts, "rms_errors": rms,
            "realtime_factor": result.realtime_factor}


def main() -> None:
    runs = [run(name) for name in SCENARIOS]
    runs += [run("talos_walk_push", (("pushes.0.force", [0.0, force, 0.0]),)) for force in PUSHES_N]
    out = Path(__file__).with_name("walking.json")
    out.write_text(json.dumps(runs, indent=1, default=float), encoding="utf-8")


if __name__ == "__main__":
    main()

"""The humanoid scenarios of docs/performance.md ("The other scenarios"), one closed-loop run each
with the shipped files, and ``talos_push`` with the push's force swept: each run's task RMS errors,
each sole's contact report (least normal force, loaded share, largest slip, least CoP margin),
whether it fell, or the error that stopped it.

    python docs/results/talos_scenarios.py
"""

from gaussqp.apps.scenario import read_scenario, scenario_from_data
from gaussqp.apps.sweep import configure
from gaussqp.errors import GaussQPError
from gaussqp.sim import contact_report

SCENARIOS = ("talos_shift_and_step", "talos_reach_priorities", "talos_reach_weighted")
PUSHES_N = (50.0, 100.0, 150.0, 175.0, 200.0, 250.0, 300.0, 400.0)


def attempt(name: str, overrides=()):
    """``(label, scenario, result)`` of one run of shipped scenario ``name`` with ``overrides``
    (``(key, value)`` as ``gaussqp sweep --set``); ``result`` is the error's first line when a
    GaussQPError stopped it (printed)."""
    path, _ = read_scenario(name)
    scenario = scenario_from_data(path, configure(path.read_text(encoding="utf-8"), overrides))
    label = name + "".join(f" {k}={v}" for k, v in overrides)
    try:
        return label, scenario, scenario.run()
    except GaussQPError as exc:
        first = str(exc).splitlines()[0]
        print(f"{label}: {type(exc).__name__} at t = {exc.t}: {first[:160]}")
        return label, scenario, first


def run(name: str, overrides=()) -> None:
    label, scenario, result = attempt(name, overrides)
    if isinstance(result, str):
        return
    report = contact_report(result, scenario.plant)
    rms = ", ".join(f"{task} {value * 1e3:.3g} mm" for task, value in result.rms_errors.items()
                    if task != "posture")
    print(f"{label}: RMS {rms}; fell: {report['fell']}")
    for sole, r in report["soles"].items():
        print(f"  {sole}: min normal force {r['min_normal_force_n']:.4g} N, loaded {r['loaded_share']:.1%}, "
              f"max slip {r['max_slip_m'] * 1e3:.3g} mm, min CoP margin "
              f"{'—' if r['min_cop_margin_m'] is None else format(r['min_cop_margin_m'] * 1e3, '.3g')} mm")


def main() -> None:
    for name in SCENARIOS:
        run(name)
    for force in PUSHES_N:
        run("talos_push", (("pushes.0.force", [force, 0.0, 0.0]),))


if __name__ == "__main__":
    main()

"""The paper's evaluation in a few lines: the Panda's hand draws a figure-eight under each metric.

Run: python examples/figure_eight.py [--period 4] [--perturbed]
"""

import argparse

import gaussqp
from gaussqp.apps import evaluation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--period", type=float, default=4.0, help="seconds per cycle")
    parser.add_argument("--perturbed", action="store_true", help="controller holds a ±20 % inertia model")
    args = parser.parse_args()

    plant = gaussqp.load_robot("panda", armature=evaluation.ARMATURE)
    model = plant.perturbed(seed=0, **evaluation.PERTURBATION) if args.perturbed else plant
    for metric in ("M^-2", "M^-1", "I"):
        result = evaluation.run_figure_eight(plant, model, metric, args.period, cycles=1.0, progress=True)
        print(f"N = {metric:<4}  RMS hand error {result.rms_task_error * 1e3:7.3f} mm   "
              f"max |u| {abs(result.u).max():6.2f} N·m   {result.realtime_factor:5.1f}× real time")


if __name__ == "__main__":
    main()

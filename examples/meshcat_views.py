"""The Meshcat visual examples: the figure-eight on the Panda, the muscle arm (colour = activation),
the five-bar closed chain, the hand sliding on a wall while pressing (force arrow), and the
Talos scenes (each sole's force, the CoM's ground projection; the walk also its footstep plan, the
planned ZMP and CoM paths and the measured centre of pressure), the acrobot's swing-up, go2
trotting on four point feet (each foot's force, the planned footholds) and the Panda on a
differential-drive base reaching out of its arm's reach (the hand's path).

Run: python examples/meshcat_views.py [--out DIR]      # writes one standalone animated page each
     python examples/meshcat_views.py --live wall      # serves one scene in meshcat's own viewer
(the same as ``gaussqp view NAME [--html PATH]``)
"""

import argparse
import time
from pathlib import Path

from gaussqp.apps import demos
from gaussqp.apps.names import VIEWS, view_name


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="gaussqp-views", help="folder for the HTML pages")
    parser.add_argument("--live", type=view_name, metavar="VIEW", help=f"serve this scene live instead: {', '.join(VIEWS)}")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated seconds per scene")
    args = parser.parse_args()
    if args.live:
        scene, _ = demos.build(args.live, duration=args.duration)
        print(f"open {scene.url()} — Ctrl-C to stop")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            scene.close()
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in demos.DEMOS:
        scene, result = demos.build(name, duration=args.duration)
        try:
            page = out / f"{name}.html"
            page.write_text(scene.html())
            units = result.meta.get("task_units", {})
            rms = ", ".join(f"{k} {v:.3g} {units.get(k, '')}".rstrip() for k, v in result.rms_errors.items())
            print(f"{name:<13} RMS {rms:<36} → {page}")
        finally:
            scene.close()


if __name__ == "__main__":
    main()

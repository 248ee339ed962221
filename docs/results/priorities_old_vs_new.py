"""The old strict-priority solver (DAQP's hierarchical mode, every positive exit flag accepted)
against the solver of the day (issue 15's certified cascade when this was run; since issue 25
gaussqp's own active-set solver), on the 36 hostile Talos states of
tests/test_priorities_whole_body.py (docs/design.md, "Strict priorities"). Needs the old
``gaussqp/hierarchy.py``, e.g. from ``git worktree add /tmp/old fc26efb``:

    python docs/results/priorities_old_vs_new.py /tmp/old/gaussqp/hierarchy.py
"""

import collections
import importlib.util
import sys
from pathlib import Path

import numpy as np

import gaussqp
from gaussqp import hierarchy, solvers

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_priorities_whole_body import SEEDS, hostile_case  # noqa: E402


def main(old_path: str) -> None:
    spec = importlib.util.spec_from_file_location("gaussqp._old_hierarchy", old_path)
    old = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = old
    spec.loader.exec_module(old)  # its relative imports resolve inside today's package
    talos = gaussqp.load_robot("talos")
    daqp = solvers.backend("daqp-native")
    counts: collections.Counter = collections.Counter()
    worst: dict[str, float] = {}
    for seed in SEEDS:
        ctrl, q, v = hostile_case(talos, seed)
        pb = ctrl.problem(q, v, 0.0)
        new = hierarchy.solve(pb.P, pb.E, pb.e, pb.G, pb.lo, pb.hi, pb.levels, ctrl.rcond, pb.G_offset)
        was = old.solve(daqp, pb.P, pb.E, pb.e, pb.G, pb.lo, pb.hi, pb.levels)
        if not (new.found and was.found):
            counts["old failed" if not was.found else "new failed"] += 1
            continue
        counts[f"old exit status: {was.status}"] += 1
        verdict = "same"
        for lv in pb.levels:  # lexicographic: the first level that differs decides
            a, b = np.linalg.norm(lv.C @ was.z - lv.e), np.linalg.norm(lv.C @ new.z - lv.e)
            if abs(a - b) > 1e-6 * (1 + b):
                verdict = "old worse" if a > b else "old better"
                if a > b:
                    worst[lv.tasks[0]] = max(worst.get(lv.tasks[0], 0.0), a / max(b, 1e-300))
                break
        counts[verdict] += 1
    for key, n in sorted(counts.items()):
        print(f"{n:4d}  {key}")
    print("largest old/new residual ratio at the first worse level:", {k: f"{r:.2g}" for k, r in worst.items()})


if __name__ == "__main__":
    main(sys.argv[1])

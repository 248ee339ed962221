"""``gaussqp bench sim``: a smoke test (no timing asserts)."""

import json

from gaussqp.apps.cli import main


def test_bench_sim_small(tmp_path, capsys):
    out = tmp_path / "sim.json"
    assert main(["bench", "sim", "--repeats", "1", "--seconds", "0.05", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert {"seconds", "repeats", "rows", "mujoco_over_own", "mujoco_skipped", "target"} <= set(report)
    plants = ["own"] if report["mujoco_skipped"] else ["own", "mujoco"]
    assert [(r["scenario"], r["plant"]) for r in report["rows"]] == [
        (s, p) for s in ("figure_eight", "talos_com_sway", "talos_walk") for p in plants]
    for row in report["rows"]:
        assert row["realtime_factor_median"] > 0 and 0 < row["controller_share"] <= 1
        assert {"wall_s_median", "controller_s_median", "rest_s_median", "controller_ceiling_rt"} <= set(row)
    assert "real-time factor" in capsys.readouterr().out

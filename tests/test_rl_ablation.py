"""The ablation summary against a hand-computed case."""

import json

import numpy as np
import pytest

from workbench.studies.rl_ablation import AblationConfig, curves_png, run


def _run(folder, rows, **config):
    folder.mkdir(parents=True)
    header = "steps,wall_time_s,test_return,test_episode_length,test_success_rate\n"
    (folder / "log.csv").write_text(header + "".join(",".join(map(str, r)) + "\n" for r in rows))
    (folder / "config.json").write_text(json.dumps({"agent": "td4", **config}))


def test_table_by_hand(tmp_path):
    _run(tmp_path / "tracking" / "td4_seed0", [(100, 10, 1.0, 10, 0), (200, 20, 2.0, 30, 0),
                                               (300, 40, 9.0, 900, 0)])
    _run(tmp_path / "tracking" / "legs_seed0", [(100, 5, 1.0, 50, 0), (200, 10, 3.0, 70, 0)],
         network="simba")
    _run(tmp_path / "neck" / "sac_seed1", [(100, 10, -5, 400, 0.0), (200, 25, -4, 300, 0.5)],
         agent="sac")
    (tmp_path / "neck" / "just_started_seed0").mkdir()
    (tmp_path / "neck" / "just_started_seed0" / "log.csv").write_text("\n")  # no test yet
    table = run(AblationConfig(tmp_path, budget=200, last_tests=2))
    assert "just_started" not in set(table.variant)
    legs, td4 = table[table.task == "tracking"].to_dict("records")
    # the budget cuts td4's 300-step row; metric = mean tracked fraction of the last two tests
    assert legs["variant"] == "legs" and legs["metric"] == pytest.approx((50 + 70) / 2 / 1000)
    assert td4["metric"] == pytest.approx((10 + 30) / 2 / 1000) and td4["steps"] == 200
    assert td4["best_metric"] == pytest.approx(0.03) and td4["steps_per_s"] == pytest.approx(10)
    assert legs["network"] == "simba" and legs["complete"]
    sac = table[table.task == "neck"].iloc[0]
    assert sac["seed"] == 1 and sac["metric"] == pytest.approx(0.25) and sac["agent"] == "sac"
    assert sac["wall_h"] == pytest.approx(25 / 3600)
    assert curves_png(tmp_path, "tracking", 200)[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="holds no"):
        run(AblationConfig(tmp_path / "none"))
    assert np.isfinite(table["metric"]).all()

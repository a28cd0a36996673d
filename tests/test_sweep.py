"""ostrich-sweep: tasks x seeds x grids, on a local two-CPU Ray instance, resumable."""

import pandas as pd
import pytest

from workbench.control.cli import sweep_main
from workbench.control.sweep import SweepConfig, plan, settings

TINY = ["--grid", "initial_random_steps=50", "--grid", "learning_starts=100",
        "--grid", "epoch_steps=100", "--grid", "checkpoint_every=100", "--grid", "test_episodes=1",
        "--grid", "replay_size=5000", "--grid", "hidden_sizes=16", "--grid", "workers=0",
        "--grid", "time_limit=1"]


def test_grid_is_every_combination_with_typed_values():
    combos = settings(["actor-learning-rate=1e-4,3e-4", "twin_critics=true,false", "agent=td3"])
    assert len(combos) == 4
    assert {c["actor_learning_rate"] for c in combos} == {1e-4, 3e-4}
    assert {c["twin_critics"] for c in combos} == {True, False}
    with pytest.raises(ValueError, match="no option --flying"):
        settings(["flying=1"])
    with pytest.raises(ValueError, match="is not a int"):
        settings(["batch_size=many"])


def test_sweep_on_local_ray_runs_each_seed_in_its_own_directory_and_resumes(tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = ["--tasks", "ostrich/neck_reach", "--seeds", "0", "--seeds", "1", "--steps", "200",
            "--out", str(out), "--ray", "local", "--cpus-per-run", "1", *TINY,
            "--grid", "discount=0.9,0.99"]
    assert sweep_main(argv) == 0
    table = pd.read_csv(out / "sweep.csv")
    assert len(table) == 4 and set(table["seed"]) == {0, 1} and set(table["discount"]) == {0.9, 0.99}
    assert (table["steps"] == 200).all() and table["resumed_from"].isna().all()
    for directory in table["out"]:
        log = pd.read_csv(f"{directory}/log.csv")
        assert list(log["steps"]) == [100, 200]
    # The same sweep with a larger budget resumes every run from its checkpoint.
    runs = plan(SweepConfig(tasks=["ostrich/neck_reach"], seeds=["0"], steps=300, out=out,
                            grid=TINY[1::2] + ["discount=0.9,0.99"]))
    assert len(runs) == 2 and all(run.resume for run in runs)
    assert {run.out.parent.name for run in runs} == {"discount=0.9", "discount=0.99"}
    argv[argv.index("--steps") + 1] = "300"
    assert sweep_main(argv) == 0
    table = pd.read_csv(out / "sweep.csv")
    assert (table["resumed_from"] == 200).all() and (table["steps"] == 300).all()

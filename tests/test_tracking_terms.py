"""ostrich-study tracking-terms: the reward recomputed from a record's joint states equals the
reward the task gave during the rollout, and the groups share out its exponent."""

import numpy as np
import pandas as pd
import pytest

from workbench.control.suite import load
from workbench.studies.cli import main as study_main
from workbench.studies.tracking_terms import GROUPS, group_of


def _record(path, variant):
    """A record as ostrich-rollout writes it, of the zero policy (every muscle at half
    excitation) from frame 0 of cyclic until it falls (within a second); the task's rewards."""
    env = load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": variant})
    timestep, record = env.reset(), {"time_s": [], "qpos": [], "rewards": []}
    while not timestep.last():
        timestep = env.step(np.zeros(env.action_spec().shape))
        record["time_s"].append(env.physics.data.time)
        record["qpos"].append(env.physics.data.qpos.copy())
        record["rewards"].append(timestep.reward)
    names = [env.physics.model.id2name(j, "joint") for j in range(env.physics.model.njnt)]
    np.savez(path, **{k: np.array(v) for k, v in record.items()}, joint_names=np.array(names))
    return np.array(record["rewards"])


@pytest.mark.parametrize("variant", ["full", "legs"])
def test_terms_of_a_rollout_give_back_its_rewards(tmp_path, capsys, variant):
    rewards = _record(tmp_path / "record.npz", variant)
    assert study_main(["tracking-terms", "--record", str(tmp_path / "record.npz"), "--variant",
                       variant, "--out", str(tmp_path / "out")]) == 0
    table = pd.read_csv(tmp_path / "out" / "terms.csv")
    assert 1 < len(table) == len(rewards) < 60
    # MuJoCo's kinematics of the recorded states against the task's own rewards (the CSV keeps
    # 4 significant digits)
    assert np.allclose(table["tracking_reward"], rewards, rtol=1e-3, atol=1e-5)
    exponents = table[[c for c in table if c.endswith("_exponent")]].sum(axis=1)
    assert np.allclose(np.exp(-exponents), table["tracking_reward"], rtol=2e-3)
    assert table["neck_exponent"].iloc[-1] > 0 and (tmp_path / "out" / "terms.png").stat().st_size > 10_000
    assert "ends an episode" in capsys.readouterr().out


def test_a_record_of_another_model_is_refused_and_groups_by_name(tmp_path, capsys):
    np.savez(tmp_path / "r.npz", time_s=np.zeros(2), qpos=np.zeros((2, 3)), rewards=np.zeros(2),
             joint_names=np.array(["a", "b", "c"]))
    assert study_main(["tracking-terms", "--record", str(tmp_path / "r.npz"), "--out",
                       str(tmp_path / "out")]) == 2
    assert "give the --variant it was simulated with" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    assert [group_of(b) for b in ("r_pes", "l_femur", "vertebra3", "head", "radiusl", "x")] == \
        ["feet", "legs", "neck", "neck", "wings", "other"]
    assert set(GROUPS) == {"feet", "legs", "neck", "wings"}

"""The tracking goals against hand-made records and the clip replayed in play mode."""

import numpy as np
import pandas as pd
import pytest

from workbench.control.rollout import RolloutConfig
from workbench.control.rollout import run as rollout
from workbench.control.tracking_goals import check_tracking, complete_strides


def test_strides_by_hand():
    time = np.arange(0, 10, 0.025)
    stance = (time % 0.8) < 0.3  # a 0.8 s stride, 0.3 s of stance: strikes at 0.8 k
    # strikes at 0.8, 1.6, ..., 9.6 (the first contact at t = 0 is no strike): 12 strikes, 11 strides
    assert complete_strides(time, stance) == 11
    assert complete_strides(time, np.zeros_like(stance)) == 0


def test_goals_of_a_hand_made_record():
    time = np.arange(1000) * 0.025
    stance = np.stack([(time % 0.8) < 0.3, ((time + 0.4) % 0.8) < 0.3], axis=1)
    record = {"time_s": time, "rewards": np.full(1000, 0.6), "stance": stance,
              "pelvis_height_m": np.full(1000, 0.9)}
    goals = check_tracking(record, 1000)
    assert goals.reached_end and goals.strides[0] >= 10 and goals.met
    record["pelvis_height_m"] = np.r_[np.full(999, 0.9), 0.55]
    assert not check_tracking(record, 1000).met
    assert not check_tracking({**record, "rewards": np.full(500, 0.9)}, 1000).reached_end


def test_the_clip_replayed_tracks_itself_but_the_goals_need_a_whole_clip():
    # play mode: the clip's own states (actions ignored), 200 steps of cyclic
    record = rollout(RolloutConfig(task="ostrich/mocap_tracking", clip="cyclic", mode="play",
                                   policy="zero", steps=200)).record
    goals = check_tracking(record, 1000)
    assert goals.mean_reward > 0.99 and goals.min_pelvis_height_m > 0.6
    assert not goals.reached_end and not goals.met


def test_evaluating_the_replayed_clip_meets_every_goal_with_its_own_stride_count():
    from workbench.clips import load_clip
    from workbench.control.evaluation import run_episodes
    from workbench.control.suite import load

    env = load("ostrich", "mocap_tracking", {"random": 0, "clip": "cyclic", "mode": "play"})
    row = run_episodes(env, lambda observations: np.zeros((1, 120)), 1).iloc[0]
    assert row["steps"] == 1000 and row["tracking_goals_met"] == 1
    assert row["mean_tracking_reward"] == pytest.approx(row["return"] / 1000)  # no costs
    assert row["min_pelvis_height_m"] > 0.6
    # The clip's stride period, from the autocorrelation of its right knee angle (no gait
    # events): complete strides (strike to strike) are the whole periods, less the cut ones.
    clip = load_clip("cyclic")
    knee = clip.qpos[:, clip.joint_names.index("r_knee_y")]
    knee = knee - knee.mean()
    correlation = np.correlate(knee, knee, "full")[len(knee) - 1:]
    period = 5 + int(np.argmax(correlation[5:200]))
    assert int(1000 / period) - 2 <= row["complete_strides"] <= int(1000 / period)


def test_a_falling_policy_misses_the_goals_and_the_command_says_which(tmp_path, capsys):
    from workbench.control.cli import evaluate_main

    out = tmp_path / "evaluation.csv"
    assert evaluate_main(["--policy", "policies/mocap_tracking_cyclic", "--episodes", "1",
                          "--out-file", str(out)]) == 0
    table = pd.read_csv(out)
    assert table.loc[0, "tracking_goals_met"] == 0 and table.loc[0, "steps"] < 1000
    assert table.loc[0, "complete_strides"] < 10
    assert "tracking goals met in 0 of 1 episodes" in capsys.readouterr().out


def test_other_tasks_have_no_tracking_columns():
    from workbench.control.evaluation import TRACKING_COLUMNS, run_episodes
    from workbench.control.suite import load

    env = load("ostrich", "neck_reach", {"random": 0})
    size = env.action_spec().shape[0]
    ticks = []
    table = run_episodes(env, lambda observations: np.zeros((1, size)), 2, ticks.append)
    assert not set(TRACKING_COLUMNS) & set(table.columns)
    assert ticks == [1, 1]  # one progress step per episode
    train = load("ostrich", "mocap_tracking", {"random": 0, "clip": "cyclic", "mode": "train"})
    table = run_episodes(train, lambda observations: np.zeros((1, 120)), 1)
    assert not set(TRACKING_COLUMNS) & set(table.columns)  # random start frames: no goals

"""The tracking goals against hand-made records and the clip replayed in play mode."""

import numpy as np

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

"""Episodes of a policy on a task: return, length, success, forward speed.

``run_episodes(env, policy, episodes)`` runs whole episodes of a dm_control environment with
``policy`` (flat float32 observations (N, size) -> actions (N, actions) in [-1, 1]) and gives
one row per episode: ``episode``, ``return``, ``steps``, ``success`` (the task's own success
test at the end: 1/0, NaN where the task defines none) and ``mean_forward_velocity_m_s``
(centre-of-mass velocity along x averaged over the episode's steps, m/s; NaN for tasks that
are not locomotion, e.g. neck reaching). A tracking task in test or play mode (both start at
frame 0 without noise; play replays the clip) adds its goals
(``workbench.control.tracking_goals``): ``mean_tracking_reward`` (per step, before any residual
or effort cost), ``min_pelvis_height_m``, ``complete_strides`` (of the foot with fewest, by the
EMG report's gait events) and ``tracking_goals_met`` (1/0: the clip's last frame reached, the
pelvis never below the run task's fall height, mean tracking reward >= 0.5, >= 10 strides of
each foot).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.control.tracking_goals import TrackingLog
from workbench.control.workers import episode_success, flat_observation

COLUMNS = ["episode", "return", "steps", "success", "mean_forward_velocity_m_s"]
TRACKING_COLUMNS = ["mean_tracking_reward", "min_pelvis_height_m", "complete_strides",
                    "tracking_goals_met"]


def tracks_from_frame_zero(env) -> bool:
    """Whether ``env`` is a tracking task from frame 0 (test or play mode): its goals apply."""
    return hasattr(env.task, "tracking") and getattr(env.task, "mode", None) in ("test", "play")


def run_episode(env, policy) -> dict:
    timestep = env.reset()
    total, steps, speeds = 0.0, 0, []
    has_root = getattr(env.task, "locomotion", False)
    tracking = TrackingLog() if tracks_from_frame_zero(env) else None
    while not timestep.last():
        action = policy(flat_observation(timestep.observation)[None])[0]
        timestep = env.step(np.asarray(action, dtype=np.float64))
        total += float(timestep.reward or 0.0)
        steps += 1
        if has_root:
            speeds.append(env.physics.forward_velocity())
        if tracking:
            tracking.step(env.physics, env.task)
    row = {"return": total, "steps": steps, "success": episode_success(env),
           "mean_forward_velocity_m_s": float(np.mean(speeds)) if speeds else np.nan}
    if tracking:
        goals = tracking.goals(env.task.clip.frames - 1)
        row.update(mean_tracking_reward=goals.mean_reward,
                   min_pelvis_height_m=goals.min_pelvis_height_m,
                   complete_strides=min(goals.strides, default=0),
                   tracking_goals_met=int(goals.met))
    return row


def run_episodes(env, policy, episodes: int, progress=None) -> pd.DataFrame:
    """``episodes`` whole episodes (see module docstring); ``progress(1)`` after each."""
    rows = []
    for index in range(episodes):
        rows.append({"episode": index, **run_episode(env, policy)})
        if progress:
            progress(1)
    columns = COLUMNS + (TRACKING_COLUMNS if tracks_from_frame_zero(env) else [])
    return pd.DataFrame(rows, columns=columns)

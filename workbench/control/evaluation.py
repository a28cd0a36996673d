"""Episodes of a policy on a task: return, length, success, forward speed.

``run_episodes(env, policy, episodes)`` runs whole episodes of a dm_control
environment with ``policy`` (flat float32 observations (N, size) -> actions
(N, actions) in [-1, 1]) and gives one row per episode: ``episode``,
``return``, ``steps``, ``success`` (the task's own success test at the end:
1/0, NaN where the task defines none) and ``mean_forward_velocity_m_s``
(centre-of-mass velocity along x averaged over the episode's steps, m/s;
NaN for tasks that are not locomotion, e.g. neck reaching).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.control.workers import episode_success, flat_observation


def run_episode(env, policy) -> dict:
    timestep = env.reset()
    total, steps, speeds = 0.0, 0, []
    has_root = getattr(env.task, "locomotion", False)
    while not timestep.last():
        action = policy(flat_observation(timestep.observation)[None])[0]
        timestep = env.step(np.asarray(action, dtype=np.float64))
        total += float(timestep.reward or 0.0)
        steps += 1
        if has_root:
            speeds.append(env.physics.forward_velocity())
    return {"return": total, "steps": steps, "success": episode_success(env),
            "mean_forward_velocity_m_s": float(np.mean(speeds)) if speeds else np.nan}


def run_episodes(env, policy, episodes: int) -> pd.DataFrame:
    """``episodes`` whole episodes (see module docstring)."""
    rows = [{"episode": index, **run_episode(env, policy)} for index in range(episodes)]
    return pd.DataFrame(rows, columns=["episode", "return", "steps", "success",
                                       "mean_forward_velocity_m_s"])

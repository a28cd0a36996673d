"""Whether a tracking rollout met the shipped tracking policy's goals (issue: whole-clip
tracking).

``check_tracking(record, clip_steps)`` reads a rollout record (``ostrich-rollout --record``
of ``ostrich/mocap_tracking`` in test mode from frame 0) and tells: whether the episode
reached the clip's last frame (``clip_steps`` control steps), the pelvis's lowest height (m)
against the run task's fall height (0.6 m), the mean tracking reward per step against 0.5,
and the complete strides of each foot (strike, toe-off, next strike; the stance the record
holds, foot force above 20 N) by the gait events the EMG report uses, against 10.
:class:`TrackingLog` gathers the same quantities step by step during an episode
(``ostrich-evaluate`` on a tracking task in test mode), with the tracking reward before any
residual or effort cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.gait import NoStrideError, contact_events, segment_strides

FALL_HEIGHT_M = 0.6
"""The run task's pelvis fall height (``workbench.control.tasks.Run.min_pelvis_height``)."""
MIN_MEAN_REWARD, MIN_STRIDES = 0.5, 10
STANCE_FORCE_N = 20.0
"""A foot whose normal contact force exceeds this (N) is in stance, as the EMG report expects."""


@dataclass
class TrackingGoals:
    steps: int
    reached_end: bool
    min_pelvis_height_m: float
    mean_reward: float
    strides: tuple[int, ...]
    """Complete strides per foot, in the record's foot order."""

    @property
    def met(self) -> bool:
        return bool(self.reached_end and self.min_pelvis_height_m >= FALL_HEIGHT_M
                    and self.mean_reward >= MIN_MEAN_REWARD
                    and min(self.strides, default=0) >= MIN_STRIDES)


def complete_strides(time_s: np.ndarray, stance: np.ndarray) -> int:
    """Strides of one foot's stance series (bool per step) that the EMG module accepts."""
    strikes, toe_offs = contact_events(time_s, stance)
    try:
        return len(segment_strides(strikes, toe_offs).strikes)
    except NoStrideError:
        return 0


def check_tracking(record: dict, clip_steps: int) -> TrackingGoals:
    """The goals of a test-mode tracking record (module docstring)."""
    time_s, rewards = np.asarray(record["time_s"]), np.asarray(record["rewards"])
    stance = np.asarray(record["stance"], dtype=bool)
    strides = tuple(complete_strides(time_s, stance[:, foot]) for foot in range(stance.shape[1]))
    return TrackingGoals(steps=len(rewards), reached_end=len(rewards) >= clip_steps,
                         min_pelvis_height_m=float(np.min(record["pelvis_height_m"])),
                         mean_reward=float(np.mean(rewards)), strides=strides)


class TrackingLog:
    """The quantities of :func:`check_tracking`, gathered after each step of a tracking
    episode: time (s), the tracking reward before costs, pelvis height (m) and each foot's
    stance (normal force above :data:`STANCE_FORCE_N`)."""

    def __init__(self):
        self.record: dict[str, list] = {"time_s": [], "rewards": [], "pelvis_height_m": [],
                                        "stance": []}

    def step(self, physics, task) -> None:
        self.record["time_s"].append(float(physics.data.time))
        self.record["rewards"].append(task.tracking(physics))
        self.record["pelvis_height_m"].append(physics.pelvis_height())
        self.record["stance"].append(physics.feet_contact_forces() > STANCE_FORCE_N)

    def goals(self, clip_steps: int) -> TrackingGoals:
        return check_tracking(self.record, clip_steps)

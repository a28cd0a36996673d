"""Hindsight relabelling for goal-reaching tasks (HER, Andrychowicz et al. 2017, "future").

A share of each batch (``fraction``; HER's k = 4 future goals per real one is 0.8) is
replayed as if the goal had been a position the episode reached later: for a transition drawn
from slot t, a slot t' in (t, T + 1] of the same episode (T its last step so far) is drawn
uniformly, and the goal becomes the achieved position observed there. The observation's goal
columns (and the goal-minus-achieved columns, where the task observes them) are rewritten in
the observation and in the one bootstrapped from, and every reward of the n-step return is the
task's own for that goal: -|goal - achieved after the step| (m), terminal within the task's
success distance. The other samples keep their stored rewards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.control.agents.replay import Replay


@dataclass(frozen=True)
class GoalColumns:
    """Where a goal task's observation holds the achieved position (m, world frame), the goal
    and, optionally, goal minus achieved; and the distance (m) within which the task ends."""

    achieved: slice
    desired: slice
    difference: slice | None
    success_distance: float


class Hindsight:
    """Batches with a ``fraction`` of them relabelled (module docstring)."""

    def __init__(self, columns: GoalColumns, fraction: float, rng: np.random.Generator):
        self.columns, self.fraction, self.rng = columns, fraction, rng

    def future_slots(self, replay: Replay, stream: np.ndarray, start: np.ndarray):
        """Per sample: a later slot of the same episode and whether it was found (an episode
        partly overwritten in the ring, or one from before its episodes were recorded, not)."""
        steps_after = (replay.last_step(stream, start) - start) % replay.per_stream
        offset = 1 + (self.rng.random(len(start)) * (steps_after + 1)).astype(np.int64)
        slot = (start + offset) % replay.per_stream
        same = replay.episode_number[stream, slot] == replay.episode_number[stream, start]
        return slot, same

    def sample(self, replay: Replay, batch_size: int, steps: int, gamma: float) -> dict:
        """A batch as ``Replay.sample``'s, a share of it relabelled."""
        columns = self.columns
        stream, start = replay.draw_starts(batch_size)
        goal_slot, found = self.future_slots(replay, stream, start)
        relabel = found & (self.rng.random(batch_size) < self.fraction)
        goals = np.where(relabel[:, None], replay.observations[stream, goal_slot, columns.achieved],
                         replay.observations[stream, start, columns.desired])

        def rewards(stream_, slot):
            achieved = replay.observations[stream_, (slot + 1) % replay.per_stream,
                                           columns.achieved]
            distance = np.linalg.norm(goals - achieved, axis=1)
            return (np.where(relabel, -distance, replay.rewards[stream_, slot]),
                    np.where(relabel, distance < columns.success_distance,
                             replay.terminal[stream_, slot]))

        batch = replay.transitions(stream, start, steps, gamma, rewards)
        for key in ("observations", "next_observations"):
            observations = batch[key]  # fancy indexing made copies: safe to rewrite
            observations[relabel, columns.desired] = goals[relabel]
            if columns.difference is not None:
                observations[relabel, columns.difference] = \
                    goals[relabel] - observations[relabel, columns.achieved]
        return batch

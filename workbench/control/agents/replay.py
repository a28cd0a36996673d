"""Replay buffer: float32 rings, one per environment stream, with n-step returns.

Each observation is stored once: the observation after a step sits in the
slot that follows the step's own, and becomes the next step's observation;
when an episode ends its final observation keeps a slot of its own (without
an action) and the next episode starts in the slot after. A slot holds
(observation, action, reward, terminal, ended) where ``terminal`` means the
episode ended in a terminal state (no bootstrapping) and ``ended`` means it
ended for any reason (a time-limit truncation ends it without being
terminal, so its return still bootstraps).

Sampling draws start slots uniformly among those holding an action, and
returns R = sum_k gamma^k r_{t+k} over up to ``n`` steps (fewer where the
episode ended or the newest data stops), the observation to bootstrap from
and the bootstrap discount gamma^k (0 after a terminal step).

Each slot also knows its episode (a running number per stream) and, once the
episode has ended, the slot of its last step, so that hindsight relabelling
(``agents.hindsight``) can draw a later observation of the same episode.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.errors import WorkbenchError

FIELDS = ("observations", "actions", "rewards", "terminal", "ended", "has_action")
EPISODE_FIELDS = ("episode_number", "episode_end")
"""Saved too; absent from checkpoints before 2026-12-21 (then unknown: hindsight relabels less)."""


class Replay:
    """A replay buffer of ``capacity`` slots over ``streams`` environments (see module docstring)."""

    def __init__(self, capacity: int, observation_size: int, action_size: int, streams: int,
                 rng: np.random.Generator):
        if capacity < 4 * streams:
            raise WorkbenchError(f"replay capacity {capacity} is too small for {streams} environments")
        self.per_stream, self.streams, self.rng = capacity // streams, streams, rng
        shape = (streams, self.per_stream)
        self.observations = np.zeros(shape + (observation_size,), np.float32)
        self.actions = np.zeros(shape + (action_size,), np.float32)
        self.rewards = np.zeros(shape, np.float32)
        self.terminal = np.zeros(shape, bool)
        self.ended = np.zeros(shape, bool)
        self.has_action = np.zeros(shape, bool)
        self.episode_number = np.zeros(shape, np.int32)
        self.episode_end = np.full(shape, -1, np.int32)  # the slot of its last step; -1: not yet
        self.head = np.zeros(streams, np.int64)
        self.filled = np.zeros(streams, np.int64)
        self.episodes = np.zeros(streams, np.int64)  # each stream's current episode number
        self.episode_start = np.zeros(streams, np.int64)  # the slot of its first step

    def __len__(self) -> int:
        """Transitions held (slots with an action)."""
        return int(self.has_action.sum())

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, name).nbytes for name in FIELDS + EPISODE_FIELDS)

    def add(self, observations, actions, rewards, next_observations, terminal, ended) -> None:
        """One step of every stream: arrays with a leading axis of ``streams``."""
        s, h = np.arange(self.streams), self.head
        after = (h + 1) % self.per_stream
        self.observations[s, h] = observations
        self.actions[s, h] = actions
        self.rewards[s, h] = rewards
        self.terminal[s, h] = terminal
        self.ended[s, h] = ended
        self.has_action[s, h] = True
        self.observations[s, after] = next_observations
        self.has_action[s, after] = False
        self.episode_number[s, h] = self.episode_number[s, after] = self.episodes
        self.episode_end[s, h] = self.episode_end[s, after] = -1
        ended = np.asarray(ended, bool)
        restart = (h + 2) % self.per_stream
        self.has_action[s[ended], restart[ended]] = False
        for stream in s[ended]:  # the episode's slots learn where it ended
            length = (h[stream] - self.episode_start[stream]) % self.per_stream + 1
            slots = (self.episode_start[stream] + np.arange(length + 1)) % self.per_stream
            self.episode_end[stream, slots] = h[stream]
        self.episodes += ended
        self.episode_start = np.where(ended, restart, self.episode_start)
        self.head = np.where(ended, restart, after)
        self.filled = np.minimum(self.per_stream, self.filled + 1 + ended)

    def draw_starts(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``count`` (stream, slot) pairs drawn uniformly among the slots holding an action."""
        streams, slots = [], []
        while sum(map(len, streams)) < count:
            stream = self.rng.integers(0, self.streams, 2 * count)
            slot = (self.rng.random(2 * count) * np.maximum(self.filled[stream], 1)).astype(np.int64)
            keep = self.has_action[stream, slot]
            streams.append(stream[keep])
            slots.append(slot[keep])
        return np.concatenate(streams)[:count], np.concatenate(slots)[:count]

    def sample(self, batch_size: int, steps: int = 1, gamma: float = 0.99) -> dict[str, np.ndarray]:
        """A batch of ``steps``-step transitions from uniformly drawn start slots."""
        if len(self) == 0:
            raise WorkbenchError("the replay buffer is empty")
        stream, start = self.draw_starts(batch_size)
        return self.transitions(stream, start, steps, gamma)

    def last_step(self, stream: np.ndarray, slot: np.ndarray) -> np.ndarray:
        """The slot of the last step of each slot's episode so far (the newest step where the
        episode has not ended yet)."""
        newest = (self.head[stream] - 1) % self.per_stream
        return np.where(self.episode_end[stream, slot] >= 0, self.episode_end[stream, slot], newest)

    def transitions(self, stream: np.ndarray, start: np.ndarray, steps: int, gamma: float,
                    rewards=None) -> dict[str, np.ndarray]:
        """The ``steps``-step transitions starting at ``start`` slots of ``stream`` (see module
        docstring): observations, actions, returns, next_observations, discounts. ``rewards``:
        a function (stream, slot) -> (rewards, terminal) replacing the stored ones (hindsight)."""
        returns = np.zeros(len(start))
        discounts = np.ones(len(start))
        bootstrap = start.copy()
        active = np.ones(len(start), bool)
        for k in range(steps):
            slot = (start + k) % self.per_stream
            valid = active & self.has_action[stream, slot]
            reward, terminal = (self.rewards[stream, slot], self.terminal[stream, slot]) \
                if rewards is None else rewards(stream, slot)
            returns += np.where(valid, discounts * reward, 0.0)
            discounts = np.where(valid, discounts * gamma, discounts)
            bootstrap = np.where(valid, (slot + 1) % self.per_stream, bootstrap)
            discounts = np.where(valid & terminal, 0.0, discounts)
            active = valid & ~self.ended[stream, slot]
        return {"observations": self.observations[stream, start],
                "actions": self.actions[stream, start],
                "returns": returns.astype(np.float32),
                "next_observations": self.observations[stream, bootstrap],
                "discounts": discounts.astype(np.float32)}

    def save(self, folder: Path) -> None:
        """Write the buffer as .npy files into ``folder`` (filled slots only)."""
        used = int(self.filled.max())
        for name in FIELDS + EPISODE_FIELDS:
            np.save(folder / f"replay_{name}.npy", getattr(self, name)[:, :used])
        for name in ("head", "filled", "episodes", "episode_start"):
            np.save(folder / f"replay_{name}.npy", getattr(self, name))

    def load(self, folder: Path) -> None:
        """Read a buffer written by :meth:`save` (same capacity and sizes)."""
        for name in FIELDS + EPISODE_FIELDS:
            if name in EPISODE_FIELDS and not (folder / f"replay_{name}.npy").exists():
                continue  # an older checkpoint: episodes unknown
            values = np.load(folder / f"replay_{name}.npy")
            target = getattr(self, name)
            if values.shape[0] != target.shape[0] or values.shape[2:] != target.shape[2:] \
                    or values.shape[1] > target.shape[1]:
                raise WorkbenchError(f"replay {name} in {folder} has shape {values.shape}, "
                                     f"expected {target.shape}")
            target[:, :values.shape[1]] = values
        for name in ("head", "filled", "episodes", "episode_start"):
            if (folder / f"replay_{name}.npy").exists():
                setattr(self, name, np.load(folder / f"replay_{name}.npy"))

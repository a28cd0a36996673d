"""The networks: observation normaliser, actor and critics (MLPs with ReLU units).

Observations enter every network through one shared :class:`Normalizer`
(running mean and standard deviation, clipped to ±``clip`` standard
deviations). The actor ends in tanh, so actions lie in [-1, 1], the tasks'
action range. A critic maps (observation, action) to a value (deterministic)
or to logits over the atoms of a categorical return distribution.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


class Normalizer(nn.Module):
    """Running mean/std of observations (float64 moments), applied as (x - mean) / std."""

    def __init__(self, size: int, clip: float = 5.0, min_std: float = 1e-4):
        super().__init__()
        self.clip, self.min_std = clip, min_std
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("std", torch.ones(size))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("sum", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("sum_squares", torch.zeros(size, dtype=torch.float64))

    def record(self, observations: np.ndarray) -> None:
        """Add a batch (N, size) of observations to the statistics (not yet applied)."""
        values = torch.as_tensor(np.asarray(observations, dtype=np.float64))
        self.count += values.shape[0]
        self.sum += values.sum(dim=0)
        self.sum_squares += (values ** 2).sum(dim=0)

    def apply_statistics(self) -> None:
        """Use the statistics recorded so far from now on."""
        if self.count < 1:
            return
        mean = self.sum / self.count
        variance = (self.sum_squares / self.count - mean ** 2).clamp(min=0.0)
        self.mean.copy_(mean.float())
        self.std.copy_(variance.sqrt().clamp(min=self.min_std).float())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return ((observations - self.mean) / self.std).clamp(-self.clip, self.clip)


def mlp(inputs: int, hidden: tuple[int, ...], outputs: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for size in hidden:
        layers += [nn.Linear(inputs, size), nn.ReLU()]
        inputs = size
    layers.append(nn.Linear(inputs, outputs))
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic policy: normalised observation -> tanh action in [-1, 1]."""

    def __init__(self, normalizer: Normalizer, observation_size: int, action_size: int,
                 hidden: tuple[int, ...] = (256, 256)):
        super().__init__()
        self.normalizer = normalizer
        self.body = mlp(observation_size, hidden, action_size)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.body(self.normalizer(observations)))


class Critic(nn.Module):
    """Q(observation, action): a value (``atoms`` None) or logits over ``atoms`` return atoms."""

    def __init__(self, normalizer: Normalizer, observation_size: int, action_size: int,
                 hidden: tuple[int, ...] = (256, 256), atoms: int | None = None):
        super().__init__()
        self.normalizer, self.distributional = normalizer, atoms is not None
        self.body = mlp(observation_size + action_size, hidden, atoms or 1)

    def forward(self, observations: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        out = self.body(torch.cat([self.normalizer(observations), actions], dim=-1))
        return out if self.distributional else out.squeeze(-1)

"""The networks: observation normaliser, actors and critics.

Observations enter every network through one shared :class:`Normalizer`
(running mean and standard deviation, clipped to ±``clip`` standard
deviations). A network's body is either an MLP with ReLU units
(``Body("mlp", (256, 256))``, the paper's) or a SimBa body (``Body("simba",
(width, blocks))``, Lee et al. 2024: a linear embedding, ``blocks`` residual
blocks x + W2 relu(W1 LayerNorm(x)) with an inner width of 4 x ``width``, and
a final LayerNorm before the output layer). The actor ends in tanh, so
actions lie in [-1, 1], the tasks' action range; the Gaussian actor (SAC)
gives tanh(mean) when called and samples tanh(N(mean, std)) with
:meth:`GaussianActor.sample`. A critic maps (observation, action) to a value
(deterministic) or to logits over the atoms of a categorical return
distribution.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
from torch import nn
from torch.nn import functional

from workbench.errors import WorkbenchError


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


class ResidualBlock(nn.Module):
    """x + W2 relu(W1 LayerNorm(x)), inner width ``expansion`` x ``width`` (SimBa's block)."""

    def __init__(self, width: int, expansion: int = 4):
        super().__init__()
        self.norm = nn.LayerNorm(width)
        self.inner = nn.Sequential(nn.Linear(width, expansion * width), nn.ReLU(),
                                   nn.Linear(expansion * width, width))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.inner(self.norm(x))


def simba(inputs: int, width: int, blocks: int, outputs: int) -> nn.Sequential:
    """SimBa's body: embedding, ``blocks`` residual blocks, LayerNorm, output layer."""
    return nn.Sequential(nn.Linear(inputs, width), *[ResidualBlock(width) for _ in range(blocks)],
                         nn.LayerNorm(width), nn.Linear(width, outputs))


class Body(NamedTuple):
    """A network body: ``kind`` "mlp" with ``sizes`` its hidden layers, or "simba" with
    ``sizes`` (width, residual blocks)."""

    kind: str = "mlp"
    sizes: tuple[int, ...] = (256, 256)

    def build(self, inputs: int, outputs: int) -> nn.Sequential:
        if self.kind == "mlp":
            return mlp(inputs, tuple(self.sizes), outputs)
        if self.kind == "simba":
            width, blocks = self.sizes
            return simba(inputs, width, blocks, outputs)
        if self.kind == "renormalised":  # CrossQ's critics
            from workbench.control.agents.crossq import renormalised_mlp

            return renormalised_mlp(inputs, tuple(self.sizes), outputs)
        raise WorkbenchError(f"unknown network {self.kind!r}; use mlp or simba")


def _body(hidden: tuple[int, ...] | Body) -> Body:
    return hidden if isinstance(hidden, Body) else Body("mlp", tuple(hidden))


class Actor(nn.Module):
    """Deterministic policy: normalised observation -> tanh action in [-1, 1]."""

    def __init__(self, normalizer: Normalizer, observation_size: int, action_size: int,
                 hidden: tuple[int, ...] | Body = (256, 256)):
        super().__init__()
        self.normalizer = normalizer
        self.body = _body(hidden).build(observation_size, action_size)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.body(self.normalizer(observations)))


class Critic(nn.Module):
    """Q(observation, action): a value (``atoms`` None) or logits over ``atoms`` return atoms."""

    def __init__(self, normalizer: Normalizer, observation_size: int, action_size: int,
                 hidden: tuple[int, ...] | Body = (256, 256), atoms: int | None = None):
        super().__init__()
        self.normalizer, self.distributional = normalizer, atoms is not None
        self.body = _body(hidden).build(observation_size + action_size, atoms or 1)

    def forward(self, observations: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        out = self.body(torch.cat([self.normalizer(observations), actions], dim=-1))
        return out if self.distributional else out.squeeze(-1)


class GaussianActor(nn.Module):
    """Stochastic policy (SAC): tanh of a Gaussian whose mean and log standard deviation the
    body outputs; log std is squashed into [``log_std_min``, ``log_std_max``]. Called, it gives
    the deterministic action tanh(mean), as :class:`Actor` does."""

    log_std_min, log_std_max = -5.0, 2.0

    def __init__(self, normalizer: Normalizer, observation_size: int, action_size: int,
                 hidden: tuple[int, ...] | Body = (256, 256)):
        super().__init__()
        self.normalizer, self.action_size = normalizer, action_size
        self.body = _body(hidden).build(observation_size, 2 * action_size)

    def distribution(self, observations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and standard deviation of the Gaussian before the tanh, (B, A) each."""
        mean, raw = self.body(self.normalizer(observations)).chunk(2, dim=-1)
        span = self.log_std_max - self.log_std_min
        log_std = self.log_std_min + 0.5 * span * (torch.tanh(raw) + 1.0)
        return mean, log_std.exp()

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.distribution(observations)[0])

    def sample(self, observations: torch.Tensor, generator: torch.Generator | None = None
               ) -> tuple[torch.Tensor, torch.Tensor]:
        """Actions tanh(u), u ~ N(mean, std), and their log densities (B,) in action space
        (the Gaussian's log density less sum log(1 - tanh(u)^2))."""
        mean, std = self.distribution(observations)
        noise = torch.randn(mean.shape, generator=generator)
        u = mean + std * noise
        gaussian = (-0.5 * noise ** 2 - std.log() - 0.5 * np.log(2 * np.pi)).sum(dim=-1)
        # log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), stable for large |u|
        squash = (2.0 * (np.log(2.0) - u - functional.softplus(-2.0 * u))).sum(dim=-1)
        return torch.tanh(u), gaussian - squash

"""CrossQ (Bhatt et al. 2024): batch-renormalised critics without target networks.

The critics' hidden layers are Linear -> BatchRenorm -> ReLU (and their input
is batch-renormalised too). Each critic update runs (s, a) and (s', a')
through the critics in one training-mode pass, so the normalisation's batch
statistics mix the two distributions, and regresses Q(s, a) onto SAC's soft
target from the same pass (gradient stopped): no target networks, no Polyak
averaging. The actor (SAC's, with its temperature) is updated against the
critics in evaluation mode, on their running statistics.

Batch renormalisation (Ioffe 2017) corrects a batch's mean and variance
towards the running ones by r = clip(sigma_B / sigma, 1/r_max, r_max) and
d = clip((mu_B - mu) / sigma, -d_max, d_max); it is plain batch normalisation
(r_max 1, d_max 0) for its first ``warmup`` updates, as in CrossQ.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional


class BatchRenorm(nn.Module):
    """Batch renormalisation of the last axis (module docstring)."""

    def __init__(self, size: int, momentum: float = 0.01, eps: float = 1e-3,
                 r_max: float = 3.0, d_max: float = 5.0, warmup: int = 100_000):
        super().__init__()
        self.momentum, self.eps, self.r_max, self.d_max, self.warmup = \
            momentum, eps, r_max, d_max, warmup
        self.weight, self.bias = nn.Parameter(torch.ones(size)), nn.Parameter(torch.zeros(size))
        self.register_buffer("running_mean", torch.zeros(size))
        self.register_buffer("running_var", torch.ones(size))
        self.register_buffer("steps", torch.zeros((), dtype=torch.long))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training:
            normalised = (x - self.running_mean) / (self.running_var + self.eps).sqrt()
            return normalised * self.weight + self.bias
        mean, var = x.mean(dim=0), x.var(dim=0, unbiased=False)
        std, running_std = (var + self.eps).sqrt(), (self.running_var + self.eps).sqrt()
        renorm = self.steps >= self.warmup
        r_max, d_max = (self.r_max, self.d_max) if renorm else (1.0, 0.0)
        r = (std / running_std).clamp(1.0 / r_max, r_max).detach()
        d = ((mean - self.running_mean) / running_std).clamp(-d_max, d_max).detach()
        with torch.no_grad():
            self.running_mean.lerp_(mean, self.momentum)
            self.running_var.lerp_(var, self.momentum)
            self.steps += 1
        return ((x - mean) / std * r + d) * self.weight + self.bias


def renormalised_mlp(inputs: int, hidden: tuple[int, ...], outputs: int) -> nn.Sequential:
    """CrossQ's critic body: BatchRenorm(input), then Linear -> BatchRenorm -> ReLU layers."""
    layers: list[nn.Module] = [BatchRenorm(inputs)]
    for size in hidden:
        layers += [nn.Linear(inputs, size), BatchRenorm(size), nn.ReLU()]
        inputs = size
    layers.append(nn.Linear(inputs, outputs))
    return nn.Sequential(*layers)


class CrossQCriticUpdater:
    """One step on the critics: (s, a) and (s', a') in one pass, the soft target from it."""

    def __init__(self, critics: list[nn.Module], actor, optimizer: torch.optim.Optimizer,
                 temperature, generator: torch.Generator | None = None):
        self.critics, self.actor, self.optimizer = critics, actor, optimizer
        self.temperature, self.generator = temperature, generator

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        observations, next_observations = batch["observations"], batch["next_observations"]
        with torch.no_grad():
            next_actions, log_pi = self.actor.sample(next_observations, self.generator)
        both_observations = torch.cat([observations, next_observations])
        both_actions = torch.cat([batch["actions"], next_actions])
        count = len(observations)
        values = torch.stack([critic(both_observations, both_actions) for critic in self.critics])
        current, following = values[:, :count], values[:, count:].detach()
        soft = following.min(dim=0).values - self.temperature.alpha() * log_pi
        target = batch["returns"] + batch["discounts"] * soft
        loss = sum(functional.mse_loss(value, target) for value in current)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())


class EvaluatedCritics:
    """Calls an updater with the critics in evaluation mode (their running statistics)."""

    def __init__(self, updater, critics: list[nn.Module]):
        self.updater, self.critics = updater, critics

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        for critic in self.critics:
            critic.eval()
        try:
            return self.updater(batch)
        finally:
            for critic in self.critics:
                critic.train()

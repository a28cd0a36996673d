"""SAC's updates (Haarnoja et al. 2018): entropy-regularised critics, actor and temperature.

With temperature alpha = exp(log_alpha) and a' ~ pi(.|s') from the current
(Gaussian, tanh-squashed) actor, each twin critic regresses onto

    y = r + d * (min_i Q'_i(s', a') - alpha * log pi(a'|s'))

(``d`` the n-step discount, 0 at a terminal state; Q'_i the target critics),
the actor minimises E[alpha * log pi(a|s) - min_i Q_i(s, a)] with a
reparametrised sample, and the temperature minimises
E[-log_alpha * (log pi(a|s) + target_entropy)], so the policy's entropy is
driven towards ``target_entropy`` (default -action_size, SAC's choice).
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional

from workbench.errors import WorkbenchError


class Temperature(nn.Module):
    """The entropy temperature alpha, learnt in log space."""

    def __init__(self, initial: float, target_entropy: float):
        super().__init__()
        if not initial > 0:
            raise WorkbenchError(f"--sac-initial-temperature must be positive, got {initial}")
        self.log_alpha = nn.Parameter(torch.tensor(math.log(initial)))
        self.target_entropy = float(target_entropy)

    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp().detach()


class SacCriticUpdater:
    """One gradient step on every critic towards the soft Bellman target."""

    def __init__(self, critics: list[nn.Module], target_critics: list[nn.Module], actor,
                 optimizer: torch.optim.Optimizer, temperature: Temperature,
                 generator: torch.Generator | None = None):
        self.critics, self.target_critics, self.actor = critics, target_critics, actor
        self.optimizer, self.temperature, self.generator = optimizer, temperature, generator

    def target(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        with torch.no_grad():
            next_obs = batch["next_observations"]
            actions, log_pi = self.actor.sample(next_obs, self.generator)
            values = torch.stack([critic(next_obs, actions) for critic in self.target_critics])
            soft = values.min(dim=0).values - self.temperature.alpha() * log_pi
            return batch["returns"] + batch["discounts"] * soft

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        target = self.target(batch)
        loss = sum(functional.mse_loss(critic(batch["observations"], batch["actions"]), target)
                   for critic in self.critics)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())


class SacActorUpdater:
    """One gradient step on the actor and one on the temperature (see module docstring)."""

    def __init__(self, actor, critics: list[nn.Module], optimizer: torch.optim.Optimizer,
                 temperature: Temperature, temperature_optimizer: torch.optim.Optimizer,
                 generator: torch.Generator | None = None):
        self.actor, self.critics, self.optimizer = actor, critics, optimizer
        self.temperature, self.temperature_optimizer = temperature, temperature_optimizer
        self.generator = generator
        self.parameters = [p for group in optimizer.param_groups for p in group["params"]]

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        observations = batch["observations"]
        actions, log_pi = self.actor.sample(observations, self.generator)
        values = torch.stack([critic(observations, actions) for critic in self.critics])
        loss = (self.temperature.alpha() * log_pi - values.min(dim=0).values).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward(inputs=self.parameters)  # the actor's gradients only
        self.optimizer.step()
        entropy_gap = (log_pi.detach() + self.temperature.target_entropy).mean()
        temperature_loss = -self.temperature.log_alpha * entropy_gap
        self.temperature_optimizer.zero_grad(set_to_none=True)
        temperature_loss.backward()
        self.temperature_optimizer.step()
        return float(loss.detach())

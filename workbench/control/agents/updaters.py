"""Updates: the critics' (twin, distributional or not), the actor's, and the target networks'.

Each updater is built around the networks and optimiser it changes and is
called with a batch from :class:`~workbench.control.agents.replay.Replay`
(as torch tensors). Targets use the target actor with clipped Gaussian
target-action noise (TD3's smoothing), and with twin critics the target of
each sample comes from the critic whose target estimate is lower (its
expected value, for distributions).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional

from workbench.control.agents.distributional import expectation, project


def polyak(target: nn.Module, source: nn.Module, rate: float) -> None:
    """target <- (1 - rate) * target + rate * source, over parameters."""
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(source.parameters()), rate)


def smoothed_actions(actor: nn.Module, observations: torch.Tensor, scale: float, clip: float,
                     generator: torch.Generator | None = None) -> torch.Tensor:
    """``actor``'s actions plus N(0, scale^2) clipped to ±``clip``, kept within [-1, 1]."""
    actions = actor(observations)
    if scale > 0:
        noise = torch.randn(actions.shape, generator=generator) * scale
        actions = (actions + noise.clamp(-clip, clip)).clamp(-1.0, 1.0)
    return actions


def twin_minimum(values: torch.Tensor) -> torch.Tensor:
    """Index of the lowest of the critics' estimates per sample: ``values`` (C, B) -> (B,)."""
    return values.argmin(dim=0)


class CriticUpdater:
    """One gradient step on every critic towards the (projected) Bellman target."""

    def __init__(self, critics: list[nn.Module], target_critics: list[nn.Module],
                 target_actor: nn.Module, optimizer: torch.optim.Optimizer,
                 support: torch.Tensor | None, target_noise: float, target_noise_clip: float,
                 generator: torch.Generator | None = None):
        self.critics, self.target_critics, self.target_actor = critics, target_critics, target_actor
        self.optimizer, self.support = optimizer, support
        self.target_noise, self.target_noise_clip, self.generator = \
            target_noise, target_noise_clip, generator

    def target(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The regression target: values (B,), or probabilities (B, atoms)."""
        with torch.no_grad():
            next_obs = batch["next_observations"]
            actions = smoothed_actions(self.target_actor, next_obs, self.target_noise,
                                       self.target_noise_clip, self.generator)
            outputs = torch.stack([critic(next_obs, actions) for critic in self.target_critics])
            rows = torch.arange(outputs.shape[1])
            if self.support is None:
                best = outputs[twin_minimum(outputs), rows]
                return batch["returns"] + batch["discounts"] * best
            probabilities = torch.softmax(outputs, dim=-1)
            values = expectation(probabilities, self.support)
            chosen = probabilities[twin_minimum(values), rows]
            return project(chosen, batch["returns"], batch["discounts"], self.support)

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        target = self.target(batch)
        losses = []
        for critic in self.critics:
            output = critic(batch["observations"], batch["actions"])
            if self.support is None:
                losses.append(functional.mse_loss(output, target))
            else:
                log_probabilities = functional.log_softmax(output, dim=-1)
                losses.append(-(target * log_probabilities).sum(dim=-1).mean())
        loss = torch.stack(losses).sum()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())


class ActorUpdater:
    """One gradient step on the actor, maximising the first critic's (expected) value."""

    def __init__(self, actor: nn.Module, critic: nn.Module, optimizer: torch.optim.Optimizer,
                 support: torch.Tensor | None):
        self.actor, self.critic, self.optimizer, self.support = actor, critic, optimizer, support
        self.parameters = [p for group in optimizer.param_groups for p in group["params"]]

    def __call__(self, batch: dict[str, torch.Tensor]) -> float:
        observations = batch["observations"]
        output = self.critic(observations, self.actor(observations))
        values = output if self.support is None else expectation(
            torch.softmax(output, dim=-1), self.support)
        loss = -values.mean()
        self.optimizer.zero_grad(set_to_none=True)
        # Gradients for the actor's parameters only: the critic's would be discarded.
        loss.backward(inputs=self.parameters)
        self.optimizer.step()
        return float(loss.detach())

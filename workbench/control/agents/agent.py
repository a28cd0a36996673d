"""The agent: actor, critics, target networks, exploration and updates wired together.

``make_agent(config, observation_size, action_size, environments)`` builds
TD4 (twin distributional critics, delayed actor updates, target-action
noise), TD3 (twin deterministic critics), D4PG (one distributional critic,
n-step returns, no delay or target noise), SAC (tanh-Gaussian actor, twin
critics, learnt entropy temperature; it explores by sampling its own policy,
so the exploration noise options do not apply) or CrossQ (SAC with
batch-renormalised critics and no target networks, ``agents.crossq``) from
one :class:`AgentConfig`;
fields left ``None`` take the agent's own defaults from ``AGENTS``. Every
network body is an MLP or a SimBa body (``--network``).
"""

from __future__ import annotations

import numpy as np
import torch

from workbench.control.agents.config import AgentConfig
from workbench.control.agents.crossq import CrossQCriticUpdater, EvaluatedCritics
from workbench.control.agents.distributional import atoms as make_atoms
from workbench.control.agents.networks import Actor, Body, Critic, GaussianActor, Normalizer
from workbench.control.agents.noise import make_noise
from workbench.control.agents.replay import Replay
from workbench.control.agents.sac import SacActorUpdater, SacCriticUpdater, Temperature
from workbench.control.agents.updaters import ActorUpdater, CriticUpdater, polyak
from workbench.errors import WorkbenchError

STOCHASTIC = ("sac", "crossq")
"""Agents with SAC's Gaussian actor and temperature."""


def make_actor(config: AgentConfig, normalizer: Normalizer, observation_size: int,
               action_size: int) -> Actor | GaussianActor:
    """The actor network of ``config`` (Gaussian for SAC, deterministic otherwise)."""
    kind, sizes = config.bodies()[0]
    actor_class = GaussianActor if config.agent in STOCHASTIC else Actor
    return actor_class(normalizer, observation_size, action_size, Body(kind, sizes))


class Agent:
    """An off-policy actor-critic agent (see module docstring)."""

    def __init__(self, config: AgentConfig, observation_size: int, action_size: int,
                 environments: int, seed: int):
        self.config = config = config.agent_fields().resolved()
        self.observation_size, self.action_size = observation_size, action_size
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)
        torch.manual_seed(seed)
        self._networks(config, observation_size, action_size)
        self._optimizers(config)
        self.temperature = None
        if config.agent in STOCHASTIC:
            self._sac_updaters(config, action_size)
        else:
            self.update_critics = CriticUpdater(
                self.critics, self.target_critics, self.target_actor, self.critic_optimizer,
                self.support, config.target_action_noise, config.target_action_noise_clip,
                self.generator)
            self.update_actor = ActorUpdater(self.actor, self.critics[0], self.actor_optimizer,
                                             self.support)
        noise_kind = "gaussian" if config.exploration == "dep" else config.exploration
        self.noise = make_noise(noise_kind, config.exploration_scale, action_size,
                                environments, self.rng, config.ou_theta, config.ou_dt)
        self.dep = None
        """A DEP controller (``workbench.control.agents.dep``), set by the trainer, which
        knows where the muscle lengths lie in the observations."""
        self.replay = Replay(config.replay_size, observation_size, action_size, environments,
                             self.rng)
        self.hindsight = None
        """Hindsight relabelling (``workbench.control.agents.hindsight``), set by the trainer,
        which knows where a goal task's observation holds its goal."""
        self.updates = 0

    def _networks(self, config: AgentConfig, observation_size: int, action_size: int) -> None:
        """The normaliser, actor, critics, their target copies and the return atoms."""
        critic_body = Body(*config.bodies()[1])
        self.normalizer = Normalizer(observation_size)
        self.actor = make_actor(config, self.normalizer, observation_size, action_size)
        self.target_actor = make_actor(config, self.normalizer, observation_size, action_size)
        atoms = config.critic_atoms or None
        if config.agent in STOCHASTIC and atoms:
            raise WorkbenchError(f"{config.agent} has deterministic critics: leave --critic-atoms at 0")
        count = 2 if config.twin_critics else 1
        def critics() -> list[Critic]:
            return [Critic(self.normalizer, observation_size, action_size, critic_body, atoms)
                    for _ in range(count)]

        self.critics, self.target_critics = critics(), critics()  # in this order: same seeds
        for target, source in zip([self.target_actor] + self.target_critics,
                                  [self.actor] + self.critics):
            target.load_state_dict(source.state_dict())
        self.support = make_atoms(config.value_min, config.value_max, atoms) if atoms else None

    def _optimizers(self, config: AgentConfig) -> None:
        """Adam for the actor's body and for all critics' bodies (CrossQ's beta1 = 0.5)."""
        self.actor_optimizer = torch.optim.Adam(self.actor.body.parameters(),
                                                lr=config.actor_learning_rate, fused=True)
        critic_parameters = [p for critic in self.critics for p in critic.body.parameters()]
        betas = (0.5, 0.999) if config.agent == "crossq" else (0.9, 0.999)  # CrossQ's Adam
        self.critic_optimizer = torch.optim.Adam(critic_parameters, lr=config.critic_learning_rate,
                                                 betas=betas, fused=True)

    def _sac_updaters(self, config: AgentConfig, action_size: int) -> None:
        entropy = (config.sac_target_entropy if config.sac_target_entropy is not None
                   else -float(action_size))
        self.temperature = Temperature(config.sac_initial_temperature, entropy)
        self.temperature_optimizer = torch.optim.Adam(self.temperature.parameters(),
                                                      lr=config.temperature_learning_rate)
        self.update_actor = SacActorUpdater(self.actor, self.critics, self.actor_optimizer,
                                            self.temperature, self.temperature_optimizer,
                                            self.generator)
        if config.agent == "crossq":  # no target networks; the actor on running statistics
            self.update_critics = CrossQCriticUpdater(self.critics, self.actor,
                                                      self.critic_optimizer, self.temperature,
                                                      self.generator)
            self.update_actor = EvaluatedCritics(self.update_actor, self.critics)
        else:
            self.update_critics = SacCriticUpdater(self.critics, self.target_critics, self.actor,
                                                   self.critic_optimizer, self.temperature,
                                                   self.generator)

    # Acting ------------------------------------------------------------
    def test_actions(self, observations: np.ndarray) -> np.ndarray:
        """The deterministic policy's actions, (N, action_size) in [-1, 1]."""
        with torch.no_grad():
            return self.actor(torch.as_tensor(observations, dtype=torch.float32)).numpy()

    def explore(self, observations: np.ndarray) -> np.ndarray:
        """Policy actions plus exploration noise (SAC: a sample of its policy), in [-1, 1]."""
        if self.temperature is not None:
            with torch.no_grad():
                inputs = torch.as_tensor(observations, dtype=torch.float32)
                return self.actor.sample(inputs, self.generator)[0].numpy().astype(np.float64)
        return np.clip(self.test_actions(observations) + self.noise(), -1.0, 1.0)

    def random_actions(self, count: int) -> np.ndarray:
        """Uniform actions in [-1, 1] (the initial random steps)."""
        return self.rng.uniform(-1.0, 1.0, (count, self.action_size))

    def episodes_started(self, mask: np.ndarray) -> None:
        self.noise.reset(mask)

    # Learning ----------------------------------------------------------
    def update(self) -> dict[str, float]:
        """One critic update, and an actor + target update every ``actor_delay`` of them."""
        config = self.config
        if self.hindsight is not None:
            sample = self.hindsight.sample(self.replay, config.batch_size, config.return_steps,
                                           config.discount)
        else:
            sample = self.replay.sample(config.batch_size, config.return_steps, config.discount)
        batch = {k: torch.as_tensor(v) for k, v in sample.items()}
        losses = {"critic_loss": self.update_critics(batch)}
        self.updates += 1
        if self.updates % config.actor_delay == 0:
            losses["actor_loss"] = self.update_actor(batch)
            for target, source in self._averaged_pairs():
                polyak(target, source, config.target_update_rate)
        return losses

    def _averaged_pairs(self) -> list:
        """(target, source) networks of the Polyak update: SAC's targets sample the current
        actor, so its target actor is never used; CrossQ has no target networks at all."""
        if self.config.agent == "crossq":
            return []
        sources = self.critics if self.temperature is not None else [self.actor] + self.critics
        targets = self.target_critics if self.temperature is not None else \
            [self.target_actor] + self.target_critics
        return list(zip(targets, sources))

    # State -------------------------------------------------------------
    def networks(self) -> dict[str, torch.nn.Module]:
        named = {"actor": self.actor, "target_actor": self.target_actor}
        for index, (critic, target) in enumerate(zip(self.critics, self.target_critics)):
            named[f"critic{index}"], named[f"target_critic{index}"] = critic, target
        return named

    def state_dict(self) -> dict:
        """Networks, optimisers, normaliser, noise, RNG states and the update count."""
        return {"networks": {k: v.state_dict() for k, v in self.networks().items()},
                "actor_optimizer": self.actor_optimizer.state_dict(),
                "critic_optimizer": self.critic_optimizer.state_dict(),
                "noise": self.noise.state_dict(), "updates": self.updates,
                "numpy_rng": self.rng.bit_generator.state,
                "torch_generator": self.generator.get_state(),
                "torch_rng": torch.get_rng_state(),
                **({"dep": self.dep.state_dict()} if self.dep is not None else {}),
                **({"temperature": self.temperature.state_dict(),
                    "temperature_optimizer": self.temperature_optimizer.state_dict()}
                   if self.temperature is not None else {})}

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict`'s state; a lean one without target networks
        (``checkpoints.lean_state``) sets each target to its online network."""
        saved = state["networks"]
        for name, module in self.networks().items():
            module.load_state_dict(saved.get(name, saved.get(name.removeprefix("target_"))))
        for optimizer, name in ((self.actor_optimizer, "actor_optimizer"),
                                (self.critic_optimizer, "critic_optimizer")):
            optimizer.load_state_dict(state[name])
            for group in optimizer.param_groups:  # checkpoints before 2026-12-14 used foreach
                group.update(fused=True, foreach=None)
        if self.temperature is not None:
            self.temperature.load_state_dict(state["temperature"])
            self.temperature_optimizer.load_state_dict(state["temperature_optimizer"])
        self.noise.load_state_dict(state["noise"])
        if self.dep is not None and "dep" in state:
            self.dep.load_state_dict(state["dep"])
        self.updates = int(state["updates"])
        self.rng.bit_generator.state = state["numpy_rng"]
        self.generator.set_state(state["torch_generator"])
        torch.set_rng_state(state["torch_rng"])


def make_agent(config: AgentConfig, observation_size: int, action_size: int, environments: int,
               seed: int) -> Agent:
    """An :class:`Agent` for ``config`` (TD4, TD3, D4PG or SAC)."""
    return Agent(config, observation_size, action_size, environments, seed)

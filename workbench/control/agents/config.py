"""Agent hyperparameters (torch-free, so configs parse without importing torch)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

from workbench.config import option
from workbench.errors import WorkbenchError

AGENTS: dict[str, dict] = {
    "td4": {"critic_atoms": 51, "twin_critics": True, "actor_delay": 2,
            "target_action_noise": 0.25, "return_steps": 1},
    "td3": {"critic_atoms": 0, "twin_critics": True, "actor_delay": 2,
            "target_action_noise": 0.2, "return_steps": 1},
    "d4pg": {"critic_atoms": 51, "twin_critics": False, "actor_delay": 1,
             "target_action_noise": 0.0, "return_steps": 5},
    "sac": {"critic_atoms": 0, "twin_critics": True, "actor_delay": 1,
            "target_action_noise": 0.0, "return_steps": 1},
    "crossq": {"critic_atoms": 0, "twin_critics": True, "actor_delay": 3,
               "target_action_noise": 0.0, "return_steps": 1},
}
"""Each agent's defaults for the fields that tell the agents apart."""


@dataclass
class AgentConfig:
    """Hyperparameters of an agent (defaults: the OstrichRL paper's TD4)."""

    agent: Literal["td4", "td3", "d4pg", "sac", "crossq"] = option(
        "the agent: td4, td3, d4pg, sac (tanh-Gaussian actor, learnt entropy temperature) or "
        "crossq (SAC with batch-renormalised critics and no target networks)", "td4")
    network: Literal["mlp", "simba"] = option(
        "network bodies: mlp (ReLU layers of --hidden-sizes) or simba (residual LayerNorm "
        "blocks, Lee et al. 2024; sizes from --simba-*)", "mlp")
    hidden_sizes: str = option("hidden layer sizes of actor and critics, comma-separated",
                               "256,256")
    simba_actor_width: int = option("simba: the actor's width", 128)
    simba_actor_blocks: int = option("simba: the actor's residual blocks", 1)
    simba_critic_width: int = option("simba: each critic's width (128: about the parameters of "
                                     "the 256,256 MLP critic on the full bird)", 128)
    simba_critic_blocks: int = option("simba: each critic's residual blocks", 2)
    sac_initial_temperature: float = option("sac: initial entropy temperature alpha", 0.01)
    sac_target_entropy: float | None = option("sac: target entropy in nats (default: minus "
                                              "the number of actions)", None)
    temperature_learning_rate: float = option("sac: Adam learning rate of log alpha", 3e-4)
    critic_atoms: int | None = option("atoms of a distributional critic, 0: deterministic "
                                      "(default: the agent's)", None)
    twin_critics: bool | None = option("two critics, the lower target (default: the agent's)",
                                       None)
    actor_delay: int | None = option("critic updates per actor and target update "
                                     "(default: the agent's)", None)
    target_action_noise: float | None = option("std of the target-action noise "
                                               "(default: the agent's)", None)
    target_action_noise_clip: float = option("clip of the target-action noise", 0.5)
    return_steps: int | None = option("n of the n-step returns (default: the agent's)", None)
    value_min: float = option("lowest atom of a distributional critic (return units)", -150.0)
    value_max: float = option("highest atom of a distributional critic (return units)", 150.0)
    discount: float = option("discount factor per control step", 0.99)
    actor_learning_rate: float = option("Adam learning rate of the actor", 1e-4)
    critic_learning_rate: float = option("Adam learning rate of the critics", 1e-4)
    target_update_rate: float = option("Polyak rate of the target networks", 0.005)
    batch_size: int = option("transitions per update", 50)
    exploration: Literal["ou", "gaussian", "dep"] = option(
        "exploration: ou or gaussian noise, or dep (DEP on the muscle lengths until updates "
        "start and in rare short interventions after, Gaussian noise otherwise)", "ou")
    exploration_scale: float = option("scale of the exploration noise", 0.25)
    ou_theta: float = option("mean-reversion rate of the OU noise", 0.15)
    ou_dt: float = option("time step of the OU noise", 0.01)
    replay_size: int = option("replay buffer capacity (transitions)", 1_000_000)
    hindsight_fraction: float = option(
        "share of each batch replayed with a goal the episode reached later (hindsight "
        "relabelling, HER's future strategy: 0.8 is its 4 future goals per real one); goal "
        "tasks only (neck_reach); 0: off", 0.0)

    def hidden(self) -> tuple[int, ...]:
        try:
            sizes = tuple(int(part) for part in str(self.hidden_sizes).split(","))
        except ValueError:
            sizes = ()
        if not sizes or min(sizes) < 1:
            raise WorkbenchError(f"--hidden-sizes must be positive integers like 256,256, "
                                 f"got {self.hidden_sizes!r}")
        return sizes

    def bodies(self) -> tuple[tuple[str, tuple[int, ...]], tuple[str, tuple[int, ...]]]:
        """(kind, sizes) of the actor's and of each critic's body; ValueError for bad sizes."""
        if self.network == "mlp":
            critic = "renormalised" if self.agent == "crossq" else "mlp"
            return ("mlp", self.hidden()), (critic, self.hidden())
        if self.network != "simba":
            raise WorkbenchError(f"unknown --network {self.network!r}; use mlp or simba")
        if self.agent == "crossq":
            raise WorkbenchError("crossq's critics are batch-renormalised MLPs: use --network mlp")
        for name in ("simba_actor_width", "simba_actor_blocks", "simba_critic_width",
                     "simba_critic_blocks"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be a positive integer, got "
                                     f"{getattr(self, name)!r}")
        return (("simba", (self.simba_actor_width, self.simba_actor_blocks)),
                ("simba", (self.simba_critic_width, self.simba_critic_blocks)))

    def agent_fields(self) -> AgentConfig:
        """The agent's part of a larger config (e.g. a TrainConfig)."""
        return AgentConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(AgentConfig)})

    def resolved(self) -> AgentConfig:
        """A copy with the agent's defaults filled in; ValueError for an unknown agent."""
        if self.agent not in AGENTS:
            raise WorkbenchError(f"unknown agent {self.agent!r}; use one of {', '.join(AGENTS)}")
        filled = {k: v for k, v in AGENTS[self.agent].items() if getattr(self, k) is None}
        return dataclasses.replace(self, **filled)

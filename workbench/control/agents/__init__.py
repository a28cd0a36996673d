"""Reinforcement-learning agents (PyTorch): TD4, with TD3 and D4PG as configurations.

The pieces are small and injected through constructors, as in Tonic:
``networks`` (actor, critics, observation normaliser), ``distributional``
(the categorical projection), ``replay`` (a float32 ring buffer with n-step
returns), ``noise`` (Ornstein-Uhlenbeck and Gaussian exploration),
``updaters`` (critic, actor and target-network updates), ``config`` (the
hyperparameters, torch-free) and ``agent`` (the agent that wires them).
torch is imported only when an agent is made.
"""

from workbench.control.agents.config import AGENTS, AgentConfig


def make_agent(*args, **kwargs):
    """See :func:`workbench.control.agents.agent.make_agent` (imports torch)."""
    from workbench.control.agents.agent import make_agent as make

    return make(*args, **kwargs)


__all__ = ["AGENTS", "AgentConfig", "make_agent"]

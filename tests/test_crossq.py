"""CrossQ: batch renormalisation against torch's batch normalisation and by hand, and an agent
without target networks."""

import numpy as np
import torch
from conftest import filled_agent, flat_parameters

from workbench.control.agents.crossq import BatchRenorm


def test_batch_renorm_is_batch_norm_during_its_warmup():
    torch.manual_seed(0)
    x = torch.randn(32, 5) * 3 + 1
    ours, torchs = BatchRenorm(5, eps=1e-3, warmup=10), torch.nn.BatchNorm1d(5, eps=1e-3)
    assert torch.allclose(ours(x), torchs(x), atol=1e-5)
    # running mean: (1 - 0.01) * 0 + 0.01 * batch mean, as torch's with momentum 0.01
    assert torch.allclose(ours.running_mean, 0.01 * x.mean(dim=0), atol=1e-6)


def test_batch_renorm_corrects_towards_the_running_statistics_by_hand():
    layer = BatchRenorm(3, eps=0.0, r_max=2.0, d_max=0.5, warmup=0)
    layer.running_mean.copy_(torch.tensor([0.0, 1.0, -1.0]))
    layer.running_var.copy_(torch.tensor([1.0, 4.0, 0.25]))
    x = torch.tensor([[1.0, 2.0, 3.0], [3.0, 6.0, 1.0]])
    values = x.numpy().astype(float)
    mean, std = values.mean(axis=0), values.std(axis=0)
    running_std = np.sqrt([1.0, 4.0, 0.25])
    r = np.clip(std / running_std, 0.5, 2.0)
    d = np.clip((mean - [0.0, 1.0, -1.0]) / running_std, -0.5, 0.5)
    expected = (values - mean) / std * r + d
    assert np.allclose(layer(x).detach().numpy(), expected, atol=1e-6)
    layer.eval()
    frozen = (values - layer.running_mean.numpy()) / np.sqrt(layer.running_var.numpy())
    assert np.allclose(layer(x).detach().numpy(), frozen, atol=1e-6)


def test_crossq_learns_without_target_networks():
    agent = filled_agent(agent="crossq")
    assert agent.config.actor_delay == 3
    assert any(type(m).__name__ == "BatchRenorm" for m in agent.critics[0].body)
    targets, actor = flat_parameters(agent.target_critics[0]), flat_parameters(agent.actor)
    critic = flat_parameters(agent.critics[0])
    for _ in range(3):
        agent.update()
    assert torch.equal(flat_parameters(agent.target_critics[0]), targets)  # never used nor moved
    assert not torch.equal(flat_parameters(agent.critics[0]), critic)
    assert not torch.equal(flat_parameters(agent.actor), actor)
    assert all(critic.training for critic in agent.critics)  # back in training mode
    assert agent.critic_optimizer.param_groups[0]["betas"] == (0.5, 0.999)

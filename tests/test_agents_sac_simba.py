"""SAC and SimBa networks against hand-computed cases and independent computations."""

import io

import numpy as np
import pytest
import torch
from conftest import filled_agent, flat_parameters
from scipy import stats
from torch import nn

from workbench.control.agents.agent import make_agent
from workbench.control.agents.config import AgentConfig
from workbench.control.agents.networks import Body, GaussianActor, Normalizer, ResidualBlock
from workbench.control.agents.sac import SacActorUpdater, SacCriticUpdater, Temperature
from workbench.control.checkpoints import policy_bytes
from workbench.control.policy import load_policy


def test_residual_block_by_hand():
    torch.manual_seed(0)
    block = ResidualBlock(3, expansion=2)
    x = torch.tensor([[1.0, -2.0, 4.0]])
    values = x.numpy()[0]
    normalised = (values - values.mean()) / np.sqrt(values.var() + block.norm.eps)
    w1, b1 = block.inner[0].weight.detach().numpy(), block.inner[0].bias.detach().numpy()
    w2, b2 = block.inner[2].weight.detach().numpy(), block.inner[2].bias.detach().numpy()
    expected = values + w2 @ np.maximum(w1 @ normalised + b1, 0.0) + b2
    assert np.allclose(block(x).detach().numpy()[0], expected, atol=1e-6)


def test_simba_body_has_simbas_layers_and_parameter_count():
    body = Body("simba", (8, 2)).build(5, 3)
    blocks = [m for m in body if isinstance(m, ResidualBlock)]
    assert len(blocks) == 2 and isinstance(body[-2], nn.LayerNorm)
    # embedding 5x8+8, per block LayerNorm 2x8 + 8x32+32 + 32x8+8, final LayerNorm 16, output 8x3+3
    expected = (5 * 8 + 8) + 2 * (16 + 8 * 32 + 32 + 32 * 8 + 8) + 16 + (8 * 3 + 3)
    assert sum(p.numel() for p in body.parameters()) == expected
    with pytest.raises(ValueError, match="unknown network"):
        Body("transformer", (8,)).build(5, 3)


def test_gaussian_actor_log_density_is_the_change_of_variables():
    torch.manual_seed(1)
    actor = GaussianActor(Normalizer(4), 4, 3, (16,))
    observations = torch.randn(6, 4)
    generator = torch.Generator().manual_seed(3)
    actions, log_pi = actor.sample(observations, generator)
    mean, std = (t.detach().numpy() for t in actor.distribution(observations))
    u = np.arctanh(np.clip(actions.detach().numpy().astype(np.float64), -1 + 1e-7, 1 - 1e-7))
    # density of a = tanh(u): N(u; mean, std) / |da/du|, da/du = 1 - tanh(u)^2
    expected = (stats.norm.logpdf(u, mean, std) - np.log(1 - np.tanh(u) ** 2)).sum(axis=1)
    assert np.allclose(log_pi.detach().numpy(), expected, atol=2e-3)
    assert torch.equal(actor(observations), torch.tanh(actor.distribution(observations)[0]))
    assert (std >= np.exp(actor.log_std_min) - 1e-6).all()
    assert (std <= np.exp(actor.log_std_max) + 1e-6).all()


class Constant(nn.Module):
    def __init__(self, output):
        super().__init__()
        self.output, self.weight = output, nn.Parameter(torch.zeros(1))

    def forward(self, observations, actions):
        return self.output + 0 * self.weight


class FixedSampler:
    """An actor whose samples have fixed log densities."""

    def __init__(self, log_pi):
        self.log_pi = log_pi

    def sample(self, observations, generator=None):
        return torch.zeros(len(observations), 1), self.log_pi


def test_soft_target_by_hand():
    first, second = Constant(torch.tensor([4.0, -1.0])), Constant(torch.tensor([2.0, 3.0]))
    temperature = Temperature(0.5, -1.0)
    updater = SacCriticUpdater([first, second], [first, second],
                               FixedSampler(torch.tensor([-2.0, 1.0])), None, temperature)
    batch = {"observations": torch.zeros(2, 3), "actions": torch.zeros(2, 1),
             "returns": torch.tensor([1.0, 2.0]), "discounts": torch.tensor([0.5, 0.0]),
             "next_observations": torch.zeros(2, 3)}
    # sample 0: 1 + 0.5 * (min(4, 2) - 0.5 * -2) = 2.5; sample 1: terminal -> 2
    assert torch.allclose(updater.target(batch), torch.tensor([2.5, 2.0]))


@pytest.mark.parametrize("log_pi, rises", [(0.0, True), (-5.0, False)])
def test_temperature_rises_when_entropy_is_below_its_target(log_pi, rises):
    temperature = Temperature(0.1, 2.0)  # target entropy: 2 nats
    optimizer = torch.optim.Adam(temperature.parameters(), lr=0.01)
    actor = GaussianActor(Normalizer(2), 2, 1, (4,))
    actor_optimizer = torch.optim.Adam(actor.body.parameters(), lr=0.0)
    updater = SacActorUpdater(actor, [Constant(torch.zeros(3))], actor_optimizer, temperature,
                              optimizer)
    actor.sample = lambda observations, generator=None: (  # entropy estimate -log_pi
        torch.zeros(3, 1, requires_grad=True), torch.full((3,), log_pi))
    updater({"observations": torch.zeros(3, 2)})
    # entropy -log_pi: 0 < 2 (too little: alpha rises), 5 > 2 (enough: alpha falls)
    assert (temperature.alpha().item() > 0.1) == rises


_filled, _parameters = filled_agent, flat_parameters


def test_sac_updates_actor_critics_targets_and_temperature_every_step():
    agent = _filled(agent="sac", hidden_sizes="16,16")
    assert len(agent.critics) == 2 and not agent.critics[0].distributional
    before = [_parameters(m) for m in (agent.actor, agent.critics[0], agent.target_critics[0])]
    alpha = agent.temperature.alpha().item()
    losses = agent.update()
    assert set(losses) == {"critic_loss", "actor_loss"}
    after = [_parameters(m) for m in (agent.actor, agent.critics[0], agent.target_critics[0])]
    assert all(not torch.equal(a, b) for a, b in zip(before, after))
    assert agent.temperature.alpha().item() != alpha
    observations = np.zeros((3, 4), np.float32)
    explored = agent.explore(observations)
    assert explored.shape == (3, 2) and np.abs(explored).max() <= 1.0
    assert not np.allclose(explored, agent.test_actions(observations))


def test_sac_state_round_trip_continues_identically():
    agent, copy = _filled(agent="sac", hidden_sizes="16,16"), _filled(agent="sac", hidden_sizes="16,16")
    agent.update()
    buffer = io.BytesIO()  # through bytes, as checkpoints are: no tensor is shared
    torch.save(agent.state_dict(), buffer)
    buffer.seek(0)
    copy.load_state_dict(torch.load(buffer, weights_only=False))
    agent.update(), copy.update()
    assert torch.equal(_parameters(agent.actor), _parameters(copy.actor))
    assert agent.temperature.alpha() == copy.temperature.alpha()


@pytest.mark.parametrize("agent_name", ["sac", "td4"])
def test_simba_policies_load_and_act_as_the_agent(tmp_path, agent_name):
    config = AgentConfig(agent=agent_name, network="simba", simba_actor_width=8,
                         simba_critic_width=8, replay_size=100)
    agent = make_agent(config, 4, 2, 1, 0)
    assert any(isinstance(m, ResidualBlock) for m in agent.critics[0].body)
    (tmp_path / "policy.pt").write_bytes(policy_bytes(agent, {**vars(config), "task": "x/y"}))
    observations = np.random.default_rng(0).normal(size=(5, 4)).astype(np.float32)
    assert np.allclose(load_policy(tmp_path)(observations), agent.test_actions(observations))


def test_bad_network_options_are_named():
    with pytest.raises(ValueError, match="--simba-critic-blocks"):
        AgentConfig(network="simba", simba_critic_blocks=0).bodies()
    with pytest.raises(ValueError, match="critic-atoms"):
        make_agent(AgentConfig(agent="sac", critic_atoms=51), 4, 2, 1, 0)


def test_sac_simba_published_mapping_trains_resumes_and_evaluates_with_its_mapping(tmp_path):
    from workbench.control.policy import EvaluateConfig, evaluate
    from workbench.control.rollout import RolloutConfig
    from workbench.control.rollout import run as rollout
    from workbench.control.training import run
    from workbench.control.training_config import TrainConfig

    out = tmp_path / "run"
    values = dict(task="ostrich/neck_reach", out=out, initial_random_steps=50, learning_starts=100,
                  epoch_steps=100, checkpoint_every=100, test_episodes=1, replay_size=2000,
                  workers=0, time_limit=1.0, agent="sac", network="simba", simba_actor_width=16,
                  simba_critic_width=16, action_mapping="published")
    run(TrainConfig(steps=200, **values))
    result = run(TrainConfig(steps=300, resume=True, **values))
    assert result.resumed_from == 200 and list(result.log["steps"]) == [100, 200, 300]
    policy = load_policy(out)
    assert policy.task_kwargs["action_mapping"] == "published"
    table = evaluate(EvaluateConfig(policy=out, episodes=1, out_file=tmp_path / "e.csv"))
    assert len(table) == 1
    record = rollout(RolloutConfig(task="ostrich/neck_reach", policy=str(out), steps=5)).record
    # published: excitation = max(action, 0): the policy's negative actions are exactly 0
    # (under affine, (a + 1) / 2 is 0 only for a = -1, which tanh does not reach)
    excitations = np.asarray(record["excitations"])
    assert (excitations == 0.0).mean() > 0.2 and excitations.min() >= 0.0

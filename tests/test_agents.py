"""The agent's pieces against hand-computed cases."""

import numpy as np
import pytest
import torch
from conftest import filled_agent, flat_parameters
from torch import nn

from workbench.control.agents.config import AgentConfig
from workbench.control.agents.distributional import atoms, expectation, project
from workbench.control.agents.noise import OrnsteinUhlenbeck
from workbench.control.agents.replay import Replay
from workbench.control.agents.updaters import CriticUpdater, polyak


def test_projection_splits_mass_between_neighbours():
    support = torch.tensor([0.0, 1.0, 2.0])
    probabilities = torch.tensor([[0.0, 1.0, 0.0]] * 3)
    rewards = torch.tensor([0.5, -5.0, 1.25])
    discounts = torch.tensor([1.0, 1.0, 0.0])
    projected = project(probabilities, rewards, discounts, support)
    # 1 + 0.5 = 1.5 lies halfway between atoms 1 and 2; -4 clips to atom 0;
    # a terminal step (discount 0) puts all mass at the reward 1.25: 3/4 on atom 1, 1/4 on 2.
    expected = torch.tensor([[0.0, 0.5, 0.5], [1.0, 0.0, 0.0], [0.0, 0.75, 0.25]])
    assert torch.allclose(projected, expected)


def test_projection_keeps_mass_and_mean_inside_the_support():
    support = atoms(-10.0, 10.0, 51)
    probabilities = torch.softmax(torch.randn(64, 51, generator=torch.Generator().manual_seed(0)), 1)
    rewards, discounts = torch.full((64,), 0.3), torch.full((64,), 0.9)
    projected = project(probabilities, rewards, discounts, support)
    assert torch.allclose(projected.sum(1), torch.ones(64), atol=1e-6)
    # Away from the clipped ends the projection preserves the mean: E = r + gamma E[Z].
    assert torch.allclose(expectation(projected, support),
                          0.3 + 0.9 * expectation(probabilities, support), atol=1e-4)


class Constant(nn.Module):
    """A critic whose output is fixed per sample."""

    def __init__(self, output):
        super().__init__()
        self.output = output
        self.weight = nn.Parameter(torch.zeros(1))

    def forward(self, observations, actions):
        return self.output + 0 * self.weight


def _batch(size=2):
    return {"observations": torch.zeros(size, 3), "actions": torch.zeros(size, 1),
            "returns": torch.tensor([1.0, 2.0]), "discounts": torch.tensor([0.5, 0.0]),
            "next_observations": torch.zeros(size, 3)}


def test_twin_critics_take_the_lower_target_per_sample():
    first, second = Constant(torch.tensor([4.0, -1.0])), Constant(torch.tensor([2.0, 3.0]))
    actor = lambda observations: torch.zeros(len(observations), 1)  # noqa: E731
    updater = CriticUpdater([first, second], [first, second], actor, None, None, 0.0, 0.5)
    # sample 0: min(4, 2) = 2 -> 1 + 0.5 * 2 = 2; sample 1: terminal -> 2
    assert torch.allclose(updater.target(_batch()), torch.tensor([2.0, 2.0]))


def test_twin_distributional_critics_choose_the_lower_expected_value():
    support = torch.tensor([0.0, 1.0, 2.0])
    high = torch.log(torch.tensor([[0.0001, 0.0001, 0.9998], [0.9998, 0.0001, 0.0001]]))
    low = torch.log(torch.tensor([[0.9998, 0.0001, 0.0001], [0.0001, 0.0001, 0.9998]]))
    actor = lambda observations: torch.zeros(len(observations), 1)  # noqa: E731
    updater = CriticUpdater([Constant(high), Constant(low)], [Constant(high), Constant(low)],
                            actor, None, support, 0.0, 0.5)
    batch = _batch()
    batch["returns"], batch["discounts"] = torch.zeros(2), torch.ones(2)
    target = updater.target(batch)
    # sample 0: the second critic is lower (mass at 0); sample 1: the first one (mass at 0).
    assert target[0, 0] > 0.99 and target[1, 0] > 0.99


def test_polyak_update_by_hand():
    target, source = nn.Linear(1, 1, bias=False), nn.Linear(1, 1, bias=False)
    with torch.no_grad():
        target.weight.fill_(0.0)
        source.weight.fill_(1.0)
    polyak(target, source, 0.1)
    assert target.weight.item() == pytest.approx(0.1)
    polyak(target, source, 0.1)
    assert target.weight.item() == pytest.approx(0.19)


def _filled_agent(**overrides):
    return filled_agent(**overrides)


def _parameters(module):
    return flat_parameters(module)


def test_actor_and_targets_update_every_second_critic_update():
    agent = _filled_agent()
    actor, target, critic = (_parameters(agent.actor), _parameters(agent.target_critics[0]),
                             _parameters(agent.critics[0]))
    agent.update()
    assert not torch.equal(_parameters(agent.critics[0]), critic)
    assert torch.equal(_parameters(agent.actor), actor)
    assert torch.equal(_parameters(agent.target_critics[0]), target)
    agent.update()
    assert not torch.equal(_parameters(agent.actor), actor)
    assert not torch.equal(_parameters(agent.target_critics[0]), target)


def test_agents_differ_as_configured():
    td3, d4pg = _filled_agent(agent="td3"), _filled_agent(agent="d4pg")
    assert len(td3.critics) == 2 and not td3.critics[0].distributional
    assert len(d4pg.critics) == 1 and d4pg.critics[0].distributional
    assert d4pg.config.return_steps == 5 and d4pg.config.actor_delay == 1
    with pytest.raises(ValueError, match="unknown agent"):
        AgentConfig(agent="ppo").resolved()


def test_ornstein_uhlenbeck_statistics():
    noise = OrnsteinUhlenbeck(0.25, 1, 4000, np.random.default_rng(1), theta=1.0, dt=0.1)
    for _ in range(200):  # burn-in: 200 steps of decay 0.9 forget the zero start
        noise()
    samples = np.array([noise()[:, 0] for _ in range(300)])
    variance = 0.25 ** 2 * 0.1 / (1 - 0.9 ** 2)
    assert abs(samples.mean()) < 0.01
    assert samples.var() == pytest.approx(variance, rel=0.03)
    lag1 = np.mean(samples[1:] * samples[:-1]) / samples.var()
    assert lag1 == pytest.approx(0.9, abs=0.01)
    noise.reset(np.arange(4000) < 10)
    assert np.all(noise.state[:10] == 0) and np.all(noise.state[10:] != 0)


def _replay_with(episodes):
    """One stream; ``episodes``: list of (rewards, terminal)."""
    replay = Replay(100, 1, 1, 1, np.random.default_rng(0))
    value = 0.0
    for rewards, terminal in episodes:
        for index, reward in enumerate(rewards):
            last = index == len(rewards) - 1
            replay.add([[value]], [[0.0]], [reward], [[value + 1]], [terminal and last], [last])
            value += 1
        value += 100  # the next episode starts elsewhere
    return replay


def test_n_step_returns_stop_at_a_terminal_state():
    replay = _replay_with([([1.0, 2.0, 3.0], True), ([10.0, 20.0], False)])
    batch = replay.transitions(np.zeros(3, int), np.array([0, 1, 2]), 2, 0.5)
    assert np.allclose(batch["returns"], [1 + 0.5 * 2, 2 + 0.5 * 3, 3])
    assert np.allclose(batch["discounts"], [0.25, 0.0, 0.0])
    assert np.allclose(batch["next_observations"][:, 0], [2.0, 3.0, 3.0])


def test_n_step_returns_bootstrap_after_a_time_limit():
    replay = _replay_with([([1.0, 2.0, 3.0], False), ([10.0, 20.0], False)])
    batch = replay.transitions(np.zeros(2, int), np.array([1, 2]), 3, 0.5)
    # slot 2 is the episode's last step: bootstrap from its final observation (value 3)
    assert np.allclose(batch["returns"], [2 + 0.5 * 3, 3])
    assert np.allclose(batch["discounts"], [0.25, 0.5])
    assert np.allclose(batch["next_observations"][:, 0], [3.0, 3.0])
    # the final observation has a slot of its own; the next episode starts after it
    assert replay.observations[0, 4, 0] == 103.0 and not replay.has_action[0, 3]


def test_sampling_never_starts_at_an_observation_without_action():
    replay = _replay_with([([1.0] * 7, False)] * 5)
    batch = replay.sample(500, 1, 0.9)
    assert np.all(batch["actions"] == 0.0) and np.all(batch["returns"] == 1.0)
    assert len(replay) == 35


def test_replay_of_the_full_bird_fits_in_three_gigabytes():
    replay = Replay(1_000_000, 596, 120, 2, np.random.default_rng(0))  # allocated lazily
    assert replay.nbytes < 3e9


def test_learning_curves_average_runs_on_common_steps(tmp_path):
    import pandas as pd

    from workbench.control.cli import curves_main
    from workbench.control.curves import mean_and_sd

    first = pd.DataFrame({"steps": [100, 200, 300], "test_return": [1.0, 2.0, 3.0]})
    second = pd.DataFrame({"steps": [100, 200], "test_return": [3.0, 6.0]})
    steps, mean, sd = mean_and_sd([first, second], "test_return")
    assert list(steps) == [100, 200] and list(mean) == [2.0, 4.0] and list(sd) == [1.0, 2.0]
    for name, log in (("a", first), ("b", second)):
        (tmp_path / name).mkdir()
        log.assign(train_return=log.test_return, test_success_rate=np.nan).to_csv(
            tmp_path / name / "log.csv", index=False)
    out = tmp_path / "curves.png"
    assert curves_main(["--runs", str(tmp_path / "a"), "--runs", str(tmp_path / "b"),
                        "--out-file", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert curves_main(["--runs", str(tmp_path / "none"), "--out-file", str(out)]) == 2
    from workbench.control.policy import load_logs

    cut = load_logs([str(tmp_path / "a"), str(tmp_path / "b")], max_steps=150)
    assert [list(log.steps) for log in cut] == [[100], [100]]
    assert curves_main(["--runs", str(tmp_path / "a"), "--max-steps", "200", "--out-file",
                        str(tmp_path / "cut.png")]) == 0


def test_a_resumes_method_change_is_marked_on_the_curve(tmp_path):
    """changes.csv rows become dashed lines at their steps, labelled with the new value, on
    both panels; ``--max-steps`` before the change drops it."""
    import pandas as pd

    from workbench.control.curves import curve_figure
    from workbench.control.policy import load_changes

    log = pd.DataFrame({"steps": [100, 200, 300], "test_return": [-3.0, -2.0, -1.0],
                        "train_return": [-3.0, -2.0, -1.0], "test_success_rate": [0, 0.5, 1]})
    (tmp_path / "run").mkdir()
    pd.DataFrame({"steps": [150], "option": ["--hindsight-fraction"], "before": [0.0],
                  "after": [0.8]}).to_csv(tmp_path / "run" / "changes.csv", index=False)
    changes = load_changes([str(tmp_path / "run")])
    figure = curve_figure([log], "neck", changes=changes)
    for axis in figure.axes:
        marks = [line for line in axis.lines if list(line.get_xdata()) == [150, 150]]
        assert len(marks) == 1 and marks[0].get_linestyle() == "--"
    assert [text.get_text() for text in figure.axes[0].texts] == ["--hindsight-fraction 0.8"]
    assert not figure.axes[1].texts
    assert load_changes([str(tmp_path / "run")], max_steps=120).empty
    assert load_changes([str(tmp_path)]) is None  # a run without changes

"""DEP exploration: the controller matrix by hand, its normalisation, the correlated
exploration it gives on a body whose sensors follow its actions, and a training run with it."""

import numpy as np
import pytest

from workbench.control.agents.dep import DEP


def test_controller_matrix_by_hand():
    dep = DEP(2, 1, np.random.default_rng(0), tau=6, delay=2)
    xs = [np.array([[np.sin(0.7 * t), 0.3 * t]]) for t in range(12)]
    for x in xs:
        dep.history.append(x)
    x = [v[0] for v in xs[-len(dep.history):]]
    # C = sum over s = 2 .. min(len - delay, tau) - 1 of (M dx_s) dx_{s-delay}^T, M = -I
    expected = np.zeros((2, 2))
    for s in range(2, min(len(x) - 2, 6)):
        change, earlier = x[-s] - x[-s - 1], x[-s - 2] - x[-s - 3]
        for j in range(2):
            for k in range(2):
                expected[j, k] += -change[j] * earlier[k]
    assert np.allclose(dep.controller_matrix()[0], expected)


def test_rows_are_normalised_to_kappa():
    dep = DEP(3, 2, np.random.default_rng(0), kappa=7.0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        dep(rng.normal(size=(2, 3)))
    response = np.einsum("ejk,mk->ejm", dep.normalised, dep.model)
    assert np.allclose(np.linalg.norm(response, axis=-1), 7.0)


def test_dep_explores_with_correlated_actions_on_a_body_that_follows_them():
    """Sensors that shorten with their action and return elastically (x <- 0.9 x - 0.1 y C,
    DEP's inverse model, coupled): DEP's actions swing widely and persist from step to step,
    uniform noise's do not."""
    rng = np.random.default_rng(0)
    coupling = np.eye(4) + 0.3 * np.roll(np.eye(4), 1, axis=1)
    dep, x = DEP(4, 1, rng), rng.normal(0, 0.1, (1, 4))
    actions = []
    for _ in range(400):
        y = dep(x)
        actions.append(y[0])
        x = 0.9 * x - 0.1 * y @ coupling.T
    actions = np.array(actions[50:])
    lag = np.mean([np.corrcoef(actions[:-1, j], actions[1:, j])[0, 1] for j in range(4)])
    assert lag > 0.5 and actions.std(axis=0).min() > 0.5
    noise = rng.uniform(-1, 1, actions.shape)
    assert abs(np.mean([np.corrcoef(noise[:-1, j], noise[1:, j])[0, 1] for j in range(4)])) < 0.2


def test_interventions_last_their_steps():
    dep = DEP(2, 1, np.random.default_rng(0), intervention_steps=3, intervention_probability=1.0)
    assert [dep.intervening() for _ in range(3)] == [True] * 3
    never = DEP(2, 1, np.random.default_rng(0), intervention_probability=0.0)
    assert not any(never.intervening() for _ in range(100))


def test_training_explores_with_dep_and_resumes(tmp_path):
    from workbench.control.training import Trainer, run
    from workbench.control.training_config import TrainConfig

    values = dict(task="ostrich/neck_reach", out=tmp_path / "run", initial_random_steps=50,
                  learning_starts=100, epoch_steps=100, checkpoint_every=100, test_episodes=1,
                  replay_size=2000, hidden_sizes="16,16", workers=0, time_limit=1.0,
                  exploration="dep")
    trainer = Trainer(TrainConfig(steps=100, **values))
    assert trainer.agent.dep is not None
    trainer.run()
    # the first 100 steps (before updates) acted with DEP: its last action is in the replay
    replay = trainer.agent.replay
    stored = replay.actions[0][replay.has_action[0]]
    assert np.abs(stored - trainer.agent.dep.last_action[0]).max(axis=1).min() < 1e-6
    assert len(trainer.agent.dep.history) == trainer.agent.dep.history.maxlen
    result = run(TrainConfig(steps=200, resume=True, **values))
    assert list(result.log["steps"]) == [100, 200]
    with pytest.raises(ValueError, match="muscle lengths"):
        Trainer(TrainConfig(steps=100, **{**values, "task": "ostrich/run_torque",
                                          "out": tmp_path / "torque"}))

"""Feedforward tracking actions: excitations around a static-optimisation file, by hand and as
MuJoCo received them; action 0 plays the file open-loop; bad files and options refused; a
policy trained with them is evaluated and rolled out with its own file."""

import numpy as np
import pytest

from workbench.build import build_model
from workbench.control.suite import load
from workbench.control.training_config import TrainConfig


def _solution_file(path, frames=1001, seed=0, names=None):
    """A static-optimisation-like file: random excitations of the full bird's 120 muscles (or
    ``names``), in reversed order so that matching by name matters."""
    model = build_model("full")
    names = names or [model.actuator(i).name for i in range(model.nu)][::-1]
    excitations = np.random.default_rng(seed).uniform(0.0, 1.0, (frames, len(names)))
    np.savez(path, excitations=excitations, actuator_names=np.array(names))
    return dict(zip(names, excitations.T))


def _legs(path, **kwargs):
    return load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": "legs",
                                              "action_space": "feedforward",
                                              "feedforward": str(path), **kwargs})


def test_the_controls_are_the_files_next_frame_plus_span_times_the_action(tmp_path):
    columns = _solution_file(tmp_path / "so.npz")
    env = _legs(tmp_path / "so.npz", feedforward_span=0.3)
    env.reset()
    physics = env.physics
    names = [physics.model.id2name(i, "actuator") for i in range(physics.model.nu)]
    action = np.random.default_rng(3).uniform(-1, 1, physics.model.nu)
    for frame in range(3):  # the step from clip frame f ends at frame f + 1
        env.step(action)
        expected = np.clip([columns[name][frame + 1] for name in names] + 0.3 * action, 0, 1)
        assert np.allclose(physics.data.ctrl, expected, rtol=0, atol=1e-12)
    assert 0 < (physics.data.ctrl == 0).sum() and 0 < (physics.data.ctrl == 1).sum()  # clipped


def test_action_zero_plays_the_solution_open_loop_as_plain_excitations_do(tmp_path):
    columns = _solution_file(tmp_path / "so.npz", seed=1)
    forward, plain = _legs(tmp_path / "so.npz"), load(
        "ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": "legs"})
    forward.reset(), plain.reset()
    names = [plain.physics.model.id2name(i, "actuator") for i in range(plain.physics.model.nu)]
    for frame in range(8):
        excitations = np.array([columns[name][frame + 1] for name in names])
        ours = forward.step(np.zeros(len(names)))
        theirs = plain.step(2 * excitations - 1)  # affine: e = (a + 1) / 2
        assert ours.reward == pytest.approx(theirs.reward, abs=1e-12)
        if theirs.last():
            break
    assert np.allclose(forward.physics.data.qpos, plain.physics.data.qpos, atol=1e-12)


def test_bad_files_and_options_are_refused_naming_them(tmp_path):
    _solution_file(tmp_path / "short.npz", frames=200)
    with pytest.raises(ValueError, match="short.npz: excitations have shape .200, 120."):
        _legs(tmp_path / "short.npz")
    _solution_file(tmp_path / "few.npz", names=["r_gl", "l_gl"])
    with pytest.raises(ValueError, match="few.npz: no excitations of the model's muscles"):
        env = _legs(tmp_path / "few.npz")
        env.reset()
        env.step(np.zeros(env.action_spec().shape))
    with pytest.raises(ValueError, match="missing.npz: file not found"):
        _legs(tmp_path / "missing.npz")
    with pytest.raises(ValueError, match="needs a static-optimisation file"):
        load("ostrich", "mocap_tracking", {"random": 0, "action_space": "feedforward"})
    with pytest.raises(ValueError, match="tracking only"):
        neck = load("ostrich", "neck_reach", {"random": 0, "action_space": "feedforward"})
        neck.reset()
        neck.step(np.zeros(neck.action_spec().shape))
    with pytest.raises(ValueError, match="go together"):
        TrainConfig(out=tmp_path / "a", feedforward=tmp_path / "short.npz").validate()
    with pytest.raises(ValueError, match="--feedforward-span must be positive"):
        TrainConfig(out=tmp_path / "b", action_space="feedforward", feedforward_span=0.0,
                    feedforward=tmp_path / "short.npz").validate()


def test_a_feedforward_policy_is_evaluated_and_rolled_out_with_its_own_file(tmp_path):
    """The run keeps its own copy of the file's excitations, so its folder, moved elsewhere
    after the file is gone, is still evaluated and rolled out around them."""
    import shutil

    import pandas as pd

    from workbench.control.cli import train_main
    from workbench.control.feedforward import RUN_COPY
    from workbench.control.policy import EvaluateConfig, evaluate
    from workbench.control.rollout import RolloutConfig
    from workbench.control.rollout import run as rollout
    from workbench.control.training import run

    columns = _solution_file(tmp_path / "so.npz", seed=2)
    trained = tmp_path / "run"
    run(TrainConfig(task="ostrich/mocap_tracking", variant="legs", out=trained, steps=200,
                    initial_random_steps=50, learning_starts=100, epoch_steps=100,
                    checkpoint_every=100, test_episodes=1, replay_size=2000, workers=0,
                    hidden_sizes="16,16", action_space="feedforward",
                    feedforward=tmp_path / "so.npz", feedforward_span=0.2))
    copy = np.load(trained / RUN_COPY)
    assert np.array_equal(copy["excitations"], np.load(tmp_path / "so.npz")["excitations"])
    out = tmp_path / "shipped" / "run"
    out.parent.mkdir()
    shutil.move(trained, out)
    (tmp_path / "so.npz").unlink()
    table = evaluate(EvaluateConfig(policy=out, episodes=1))
    assert table.loc[0, "steps"] >= 1 and "tracking_goals_met" in table
    record = rollout(RolloutConfig(task="ostrich/mocap_tracking", policy=str(out), steps=3,
                                   mode="test", first_episode=True)).record
    names = list(record["actuator_names"])
    excitations = np.asarray(record["excitations"])
    # within the span around the file's excitations at each step's end frame
    for step, row in enumerate(excitations):
        base = np.array([columns[name][step + 1] for name in names])
        assert np.all(np.abs(row - base) <= 0.2 + 1e-12)
    assert train_main(["--out", str(out), "--resume", "--steps", "300"]) == 0  # from the copy
    assert pd.read_csv(out / "log.csv")["steps"].iloc[-1] == 300


def test_warm_start_refuses_action_spaces_other_than_excitations(tmp_path):
    from workbench.control.warm_start import clip_observations

    _solution_file(tmp_path / "so.npz")
    env = _legs(tmp_path / "so.npz")
    arrays = {"activations": np.zeros((3, 68)), "excitations": np.zeros((3, 68))}
    with pytest.raises(ValueError, match="excitation action space, not 'feedforward'"):
        clip_observations(env, arrays)


def test_a_rollout_plays_a_solution_open_loop_and_refuses_it_for_other_action_spaces(tmp_path):
    from workbench.control.rollout import RolloutConfig
    from workbench.control.rollout import run as rollout

    columns = _solution_file(tmp_path / "so.npz", seed=4)
    record = rollout(RolloutConfig(task="ostrich/mocap_tracking", policy="zero", mode="test",
                                   steps=4, feedforward=tmp_path / "so.npz")).record
    for step, row in enumerate(record["excitations"]):
        assert np.allclose(row, [columns[name][step + 1] for name in record["actuator_names"]],
                           rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="trained with the excitation action space"):
        rollout(RolloutConfig(task="ostrich/mocap_tracking", policy="policies/mocap_tracking_cyclic",
                              steps=2, feedforward=tmp_path / "so.npz"))


def test_the_gymnasium_id_takes_the_same_options(tmp_path):
    import gymnasium

    import workbench.control  # noqa: F401  (registers the ids)

    columns = _solution_file(tmp_path / "so.npz", seed=5)
    env = gymnasium.make("workbench/OstrichMocapTracking-v0", task_kwargs={
        "mode": "test", "variant": "legs", "action_space": "feedforward",
        "feedforward": str(tmp_path / "so.npz")})
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    physics = env.unwrapped._env.physics
    names = [physics.model.id2name(i, "actuator") for i in range(physics.model.nu)]
    assert np.allclose(physics.data.ctrl, [columns[name][1] for name in names], atol=1e-12)

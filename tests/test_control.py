"""Tasks: invariants over every registered task, rewards and terminations on known
states, unstable steps, action mapping, Gymnasium adapters."""

from __future__ import annotations

import dm_env
import gymnasium
import numpy as np
import pytest

import workbench.control  # noqa: F401  (registers the Gymnasium environments)
from workbench.control import is_unstable, load, registered, to_controls
from workbench.control.gym import ENVIRONMENTS

TASKS = registered()


def _rollout(env, steps: int, seed: int):
    rng = np.random.default_rng(seed)
    spec = env.action_spec()
    timestep = env.reset()
    yield timestep
    for _ in range(steps):
        timestep = env.step(rng.uniform(spec.minimum, spec.maximum, spec.shape))
        yield timestep


@pytest.mark.parametrize("domain,task", TASKS)
def test_every_task_keeps_its_invariants(domain, task):
    env = load(domain, task, {"random": 3})
    spec = env.observation_spec()
    low, high = env.task.reward_range
    for timestep in _rollout(env, 200, seed=1):
        assert set(timestep.observation) == set(spec)
        for name, value in timestep.observation.items():
            assert value.shape == spec[name].shape, name
            assert np.all(np.isfinite(value)), name
        if timestep.reward is not None:
            assert np.isfinite(timestep.reward) and low <= timestep.reward <= high
        if is_unstable(timestep):  # handled: the episode ends, observations stay finite
            assert env.task.may_diverge and timestep.last()


@pytest.mark.parametrize("domain,task", TASKS)
def test_same_seed_same_trajectory(domain, task):
    runs = []
    for _ in range(2):
        env = load(domain, task, {"random": 7})
        runs.append([np.concatenate([v.ravel() for v in t.observation.values()])
                     for t in _rollout(env, 15, seed=2)])
    assert all(np.array_equal(a, b) for a, b in zip(*runs))
    other = load(domain, task, {"random": 8})
    first = np.concatenate([v.ravel() for v in other.reset().observation.values()])
    assert not np.array_equal(first, runs[0][0])


def test_run_reward_is_the_centre_of_mass_velocity():
    env = load("ostrich", "run", {"random": 0})
    env.reset()
    physics = env.physics
    with physics.reset_context():
        physics.named.data.qvel["root_x"] = 1.25  # the whole bird translates at 1.25 m/s
    assert env.task.get_reward(physics) == pytest.approx(1.25, abs=1e-9)
    assert env.task.get_termination(physics) is None


@pytest.mark.parametrize("joint,value,quantity,expected", [
    ("root_z", -0.6, "pelvis_height", None),
    ("root_rot_y", 0.9, "torso_pitch", -0.9),
    ("root_rot_y", -0.85, "torso_pitch", 0.85),
])
def test_run_ends_when_the_bird_falls(joint, value, quantity, expected):
    env = load("ostrich", "run", {"random": 0})
    env.reset()
    physics = env.physics
    with physics.reset_context():
        physics.named.data.qpos[joint] = value
    if expected is not None:
        assert getattr(physics, quantity)() == pytest.approx(expected, abs=1e-9)
    else:  # pelvis height: the site's height above the floor, independently from the tables
        assert physics.pelvis_height() == pytest.approx(1.05 + 0.136 - 0.6, abs=1e-9)
    assert env.task.get_termination(physics) == 0.0


@pytest.mark.parametrize("offset,ends", [(0.03, True), (0.3, False)])
def test_neck_reach_reward_and_success(offset, ends):
    env = load("ostrich", "neck_reach", {"random": 0})
    env.reset()
    physics = env.physics
    physics.named.model.site_pos["target"] = physics.beak_position() + [0.0, 0.0, offset]
    physics.forward()
    assert env.task.get_reward(physics) == pytest.approx(-offset, abs=1e-9)
    assert (env.task.get_termination(physics) == 0.0) is ends


def test_neck_reach_targets_respect_the_spheres():
    env = load("ostrich", "neck_reach", {"random": 5})
    env.reset()
    named = env.physics.named.model
    for _ in range(200):
        point = env.task.sample_target(env.physics)
        assert np.linalg.norm(point - named.site_pos["allowed_sphere"]) <= 0.8
        assert np.linalg.norm(point - named.site_pos["forbidden_sphere"]) > 0.6


def test_neck_keeps_its_state_between_episodes_except_every_hundredth():
    env = load("ostrich", "neck_reach", {"random": 1, "time_limit": 0.1})
    *_, timestep = _rollout(env, 4, seed=0)
    assert timestep.last()
    final = env.physics.data.qpos.copy()
    assert not np.allclose(final, env.physics.model.qpos0)
    env.reset()
    assert np.array_equal(env.physics.data.qpos, final)
    env.task.episodes = 100
    env.reset()
    assert np.array_equal(env.physics.data.qpos, env.physics.model.qpos0)


def test_an_unstable_step_ends_the_episode_and_the_next_resets():
    env = load("ostrich", "run", {"random": 0})
    env.reset()
    env.physics.data.qvel[:] = 1e30  # MuJoCo flags the accelerations as unstable
    timestep = env.step(np.zeros(env.action_spec().shape))
    assert is_unstable(timestep) and timestep.last() and timestep.reward == 0.0
    assert env.unstable_steps == 1
    assert all(np.all(np.isfinite(v)) for v in timestep.observation.values())
    following = env.step(np.zeros(env.action_spec().shape))
    assert following.step_type == dm_env.StepType.FIRST
    assert np.all(np.isfinite(env.physics.data.qvel))


def test_action_mappings():
    muscles = np.array([True, True, True, False])
    assert list(to_controls([-1.0, 0.0, 1.0, -0.5], muscles)) == [0.0, 0.5, 1.0, -0.5]
    assert list(to_controls([-0.5, 0.7, 2.0, -0.5], muscles, "published")) == [0.0, 0.7, 1.0, -0.5]
    with pytest.raises(ValueError, match="unknown action mapping"):
        to_controls([0.0], np.array([True]), "linear")
    env = load("ostrich", "neck_reach", {"random": 0})
    env.reset()
    env.step(-np.ones(env.action_spec().shape))
    assert np.all(env.physics.data.ctrl == 0.0)


def test_unknown_task_lists_the_known_ones():
    with pytest.raises(ValueError, match="ostrich/run"):
        load("ostrich", "fly")


@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_gymnasium_environments(name):
    env = gymnasium.make(name)
    observation, _ = env.reset(seed=4)
    assert env.observation_space.contains(observation)
    again, _ = env.reset(seed=4)
    assert np.array_equal(observation, again)
    observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert observation.shape == env.observation_space.shape and np.isfinite(reward)
    assert info == {"unstable": False} and not truncated


def test_cassie_motors_get_their_whole_control_range():
    env = load("cassie", "run", {"random": 0})
    env.reset()
    env.step(np.ones(env.action_spec().shape))
    assert np.allclose(env.physics.data.ctrl, env.physics.model.actuator_ctrlrange[:, 1])
    assert list(env.physics.model.actuator_ctrlrange[:5, 1]) == [4.5, 4.5, 12.2, 12.2, 0.9]
    physics = env.physics
    assert physics.pelvis_height() == physics.named.data.xpos["cassie", "z"]
    published = load("cassie", "run", {"random": 0, "action_mapping": "published"})
    published.reset()
    published.step(np.full(published.action_spec().shape, 0.5))
    assert np.allclose(published.physics.data.ctrl, 0.5)


@pytest.mark.parametrize("domain", ["ostrich", "cassie"])
def test_motor_run_tasks_end_on_a_fall_and_reward_velocity(domain):
    env = load(domain, "run" if domain == "cassie" else "run_torque", {"random": 0})
    env.reset()
    physics = env.physics
    with physics.reset_context():
        physics.named.data.qvel["root_x"] = 0.8
    assert env.task.get_reward(physics) == pytest.approx(0.8, abs=1e-9)
    assert env.task.get_termination(physics) is None
    with physics.reset_context():
        physics.named.data.qpos["root_z"] = 0.6 - physics.pelvis_height() - 0.01
    assert physics.pelvis_height() < 0.6 and env.task.get_termination(physics) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    ({"time_limit": -1}, "time_limit must be a positive number"),
    ({"action_mapping": "bogus"}, "unknown action mapping 'bogus'"),
    ({"random": "abc"}, "random must be an integer seed"),
])
def test_bad_task_arguments_are_refused_when_the_task_is_made(kwargs, message):
    with pytest.raises(ValueError, match=message):
        load("ostrich", "neck_reach", kwargs)


def test_a_wrong_action_shape_names_both_shapes():
    env = load("ostrich", "neck_reach", {"random": 0})
    env.reset()
    with pytest.raises(ValueError, match=r"action has shape \(3,\), expected \(52,\)"):
        env.step(np.zeros(3))


def test_options_a_task_does_not_take_are_named():
    with pytest.raises(ValueError, match="task ostrich/neck_reach takes no 'clip'; it takes"):
        load("ostrich", "neck_reach", {"clip": "cyclic"})


def test_a_clip_name_cannot_reach_into_another_folder():
    from workbench.mocap import load_clip

    with pytest.raises(ValueError, match="must be a plain name"):
        load_clip("../cassie/0001")

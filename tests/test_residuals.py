"""Residual root forces: bounds by hand, their effect against MuJoCo's own mj_applyFT,
the annealing schedule, the cost, and policies that drop them."""

import dataclasses

import mujoco
import numpy as np
import pytest

from workbench.control.residuals import RootResidual
from workbench.control.suite import load
from workbench.control.training_config import TrainConfig


def _tracking(**residual):
    return load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "residual": residual})


def test_wrench_per_unit_action_is_body_weight_and_com_height_by_hand():
    env = _tracking(force_bw=0.5)
    model = env.physics.model.ptr
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mass = model.body_mass.sum()
    com = (model.body_mass[:, None] * data.xipos).sum(axis=0) / mass
    weight = mass * 9.81
    assert env.task.residual.scales(env.physics) == pytest.approx(
        np.r_[np.full(3, weight), np.full(3, weight * com[2])], rel=1e-3)
    assert env.action_spec().shape == (model.nu + 6,)


def test_residual_moves_the_bird_as_mj_applyFT_at_the_root_com():
    env = _tracking(force_bw=0.3)
    env.reset()
    physics, nu = env.physics, env.physics.model.nu
    model = physics.model.ptr
    twin = mujoco.MjData(model)  # the same state, stepped by hand
    twin.qpos[:], twin.qvel[:], twin.act[:] = physics.data.qpos, physics.data.qvel, physics.data.act
    twin.time = physics.data.time
    action = np.zeros(nu + 6)
    action[:nu] = 0.1
    action[nu:] = [0.5, -0.2, 1.0, 0.3, -1.0, 0.7]
    env.step(action)
    scales = env.task.residual.scales(physics)
    wrench = np.clip(action[nu:], -1, 1) * 0.3 * scales
    root = model.body("ostrich").id
    twin.ctrl[:] = (0.1 + 1.0) / 2.0  # the affine mapping by hand
    for _ in range(10):  # one control step of 0.025 s at 0.0025 s
        mujoco.mj_forward(model, twin)
        twin.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(model, twin, wrench[:3], wrench[3:], twin.xipos[root], root,
                          twin.qfrc_applied)
        mujoco.mj_step(model, twin)
    assert np.allclose(physics.data.qpos, twin.qpos, atol=1e-8)


def test_bound_falls_linearly_from_the_start_step():
    residual = RootResidual(force_bw=0.4, anneal_steps=100, start_step=25)
    assert residual.bound_bw() == pytest.approx(0.3)
    residual.steps = 50
    assert residual.bound_bw() == pytest.approx(0.2)
    residual.steps = 150
    assert residual.bound_bw() == 0.0
    assert RootResidual(force_bw=0.4).bound_bw() == 0.4
    with pytest.raises(ValueError, match="force_bw"):
        RootResidual(force_bw=float("nan"))


def test_cost_is_subtracted_from_the_reward_not_from_the_termination():
    with_cost, without = _tracking(force_bw=0.2, cost=0.3), _tracking(force_bw=0.2)
    action = np.zeros(with_cost.action_spec().shape)
    action[-6:] = [1, 0, 0, 0, 0, -0.5]
    for env in (with_cost, without):
        env.reset()
    first, second = with_cost.step(action), without.step(action)
    # mean square of (1, 0, 0, 0, 0, -0.5) = 1.25 / 6
    assert first.reward == pytest.approx(second.reward - 0.3 * 1.25 / 6)
    assert with_cost.task.tracking(with_cost.physics) == pytest.approx(second.reward)


def test_training_gives_each_environment_its_share_of_the_schedule(tmp_path):
    config = TrainConfig(task="ostrich/run_torque", residual_force_bw=0.2, residual_cost=0.1,
                         residual_anneal_steps=1000)
    assert config.task_kwargs(2, 400)["residual"] == {"force_bw": 0.2, "cost": 0.1,
                                                      "anneal_steps": 500, "start_step": 200}
    assert "residual" not in TrainConfig().task_kwargs()
    with pytest.raises(ValueError, match="--residual-cost"):
        dataclasses.replace(config, residual_cost=-1.0, out=tmp_path / "x").validate()


def test_a_policy_trained_with_residuals_acts_on_the_actuators_alone(tmp_path):
    from workbench.control.policy import EvaluateConfig, evaluate, load_policy
    from workbench.control.training import run

    out = tmp_path / "run"
    run(TrainConfig(task="ostrich/run_torque", out=out, steps=200, initial_random_steps=50,
                    learning_starts=100, epoch_steps=100, test_episodes=1, replay_size=1000,
                    hidden_sizes="16,16", workers=0, time_limit=0.5, residual_force_bw=0.2,
                    residual_anneal_steps=200))
    policy = load_policy(out)
    actuators = load("ostrich", "run_torque", {"random": 0}).action_spec().shape[0]
    assert policy.residual_size == 6 and policy.action_size == actuators
    observation = np.zeros((1, policy.observation_size), np.float32)
    assert policy(observation).shape == (1, actuators)
    table = evaluate(EvaluateConfig(policy=out, episodes=1))
    assert len(table) == 1


def test_effort_costs_the_summed_squared_excitations_by_hand():
    plain = load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": "legs"})
    costly = load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": "legs",
                                                 "effort": 0.01})
    action = np.linspace(-1, 1, plain.action_spec().shape[0])
    for env in (plain, costly):
        env.reset()
    first, second = plain.step(action), costly.step(action)
    excitation = (action + 1) / 2  # affine
    assert second.reward == pytest.approx(first.reward - 0.01 * np.sum(excitation ** 2))
    assert TrainConfig(effort_weight=0.02).task_kwargs()["effort"] == 0.02
    with pytest.raises(ValueError, match="effort"):
        load("ostrich", "run", {"random": 0, "effort": -1.0})

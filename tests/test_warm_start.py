"""Warm start: the actor reproduces static-optimisation excitations at the clip's states."""

import dataclasses

import numpy as np
import torch

from workbench.control.agents.agent import make_agent
from workbench.control.training_config import TrainConfig
from workbench.control.warm_start import pretrain_actor
from workbench.control.workers import flat_observation, load_task
from workbench.inverse.static_optimization import static_optimization, write_result
from workbench.mocap import load_clip


def test_pretrained_actor_gives_the_static_optimisation_excitations(models, tmp_path):
    clip = load_clip("cyclic")
    segment = dataclasses.replace(clip, qpos=clip.qpos[:30], qvel=clip.qvel[:30],
                                  xipos=clip.xipos[:30], ximat=clip.ximat[:30])
    solved = static_optimization(models["full"], segment)
    path = write_result(solved, tmp_path / "static_opt.npz")
    config = TrainConfig(task="ostrich/mocap_tracking", clip="cyclic", out=tmp_path / "run",
                         init_from_static_opt=path, replay_size=1000, hidden_sizes="64,64")
    agent = make_agent(config, 596, 120, 1, 0)
    report = pretrain_actor(agent, config, epochs=1500)
    assert report["mse_after"] < 0.1 * report["mse_before"]
    # Independently: put the task at frame 12 by hand and read its observation.
    env = load_task("ostrich/mocap_tracking", 0, {"clip": "cyclic", "mode": "test"})
    env.reset()
    env.task.start = 12
    physics = env.physics
    with physics.reset_context():
        physics.data.qpos[:], physics.data.qvel[:] = clip.qpos[12], clip.qvel[12]
        physics.data.act[:] = solved.activations[12]
    observation = flat_observation(env.task.get_observation(physics))
    with torch.no_grad():
        action = agent.actor(torch.as_tensor(observation[None]))[0].numpy()
    excitation = (action + 1) / 2  # the affine mapping of the tracking task
    assert np.sqrt(np.mean((excitation - solved.excitations[12]) ** 2)) < 0.05

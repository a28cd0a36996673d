"""Warm start: pretrain the actor on static-optimisation excitations of the same clip.

For each frame of the static-optimisation file (``ostrich-static-opt``
output: ``activations`` and ``excitations`` per frame of the clip), the
tracking task is put into that frame's state (joint positions and
velocities from the task's clip, muscle activations from the solution) and its
observation is read; the target action is the excitation mapped back
through the task's action mapping (affine: a = 2 e - 1). The actor (with
its normaliser fitted to these observations) is then regressed onto the
targets by mean squared error before TD4 training begins.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.control.workers import flat_observation, load_task
from workbench.errors import WorkbenchError
from workbench.npz_files import read_npz


def clip_observations(env, arrays: dict) -> tuple[np.ndarray, np.ndarray]:
    """Observations (frames, size) of the tracking ``env`` at every frame, and the actions
    (frames, nu) that give the file's excitations."""
    task, physics = env.task, env.physics
    if getattr(task, "action_mapping", "affine") != "affine":
        raise WorkbenchError("warm start needs the affine action mapping")
    if getattr(task, "action_space", "excitation") != "excitation":
        raise WorkbenchError(f"warm start needs the excitation action space, not "
                             f"{task.action_space!r} (feedforward already starts from the "
                             "solution)")
    act = arrays["activations"]
    frames = len(act)
    if frames > task.clip.frames or act.shape[1] != physics.model.na:
        raise WorkbenchError(f"static-optimisation file has {frames} frames x {act.shape[1]} "
                             f"activations; clip {task.clip.name!r} has {task.clip.frames} frames and "
                             f"the model {physics.model.na} activations")
    qpos, qvel = task.clip.qpos, task.clip.qvel
    env.reset()
    observations = []
    for frame in range(frames):
        task.start = frame
        with physics.reset_context():
            physics.data.qpos[:], physics.data.qvel[:] = qpos[frame], qvel[frame]
            physics.data.act[:] = act[frame]
        observations.append(flat_observation(task.get_observation(physics)))
    actions = np.clip(2.0 * np.asarray(arrays["excitations"]) - 1.0, -0.999, 0.999)
    return np.array(observations), actions


def pretrain_actor(agent, config, epochs: int | None = None, batch_size: int = 100,
                   learning_rate: float = 1e-3) -> dict[str, float]:
    """Regress ``agent``'s actor onto the static-optimisation file of ``config``; returns
    the mean squared action error before and after."""
    import torch

    path = Path(config.init_from_static_opt)
    if not path.is_file():
        raise FileNotFoundError(f"no static-optimisation file {path}")
    data = read_npz(path, ["activations", "excitations"], "a static-optimisation file")
    arrays = {k: data[k] for k in ("activations", "excitations")}
    env = load_task(config.task, config.seed, {**config.task_kwargs(), "mode": "test"})
    observations, actions = clip_observations(env, arrays)
    if actions.shape[1] != agent.action_size:
        raise WorkbenchError(f"static-optimisation file has {actions.shape[1]} excitations; the "
                             f"task has {agent.action_size} actions")
    agent.normalizer.record(observations)
    agent.normalizer.apply_statistics()
    inputs, targets = torch.as_tensor(observations), torch.as_tensor(actions, dtype=torch.float32)
    optimizer = torch.optim.Adam(agent.actor.body.parameters(), lr=learning_rate)
    error = lambda: float(((agent.actor(inputs) - targets) ** 2).mean())  # noqa: E731
    with torch.no_grad():
        before = error()
    generator = torch.Generator().manual_seed(config.seed)
    for _ in range(epochs if epochs is not None else config.pretrain_epochs):
        for rows in torch.randperm(len(inputs), generator=generator).split(batch_size):
            loss = ((agent.actor(inputs[rows]) - targets[rows]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    with torch.no_grad():
        after = error()
    agent.target_actor.load_state_dict(agent.actor.state_dict())
    return {"mse_before": before, "mse_after": after, "frames": float(len(inputs))}

"""Where the cyclic tracking reward goes when static optimisation's excitations are played
open-loop (no learning): episode length from frame 0, and the bodies that cost most.

Measured for reports/rl/ablation/README.md (round 6). Needs the two static-optimisation files
that `make demo` writes (out/cyclic_static_opt.npz, out/cyclic_static_opt_damped.npz):
    .venv/bin/python scripts/tracking_open_loop.py
"""

from __future__ import annotations

import numpy as np

from workbench.control.suite import load
from workbench.studies.tracking_terms import group_of

FILES = {"without damping": "out/cyclic_static_opt.npz",
         "with the model's damping": "out/cyclic_static_opt_damped.npz"}


def episode(path: str, initial_activations: bool, report_steps=()):
    """Steps until the tracking episode (test mode, frame 0) ends, and the mean reward: the
    solution at ``path`` played open-loop (the feedforward action space with zero actions)."""
    env = load("ostrich", "mocap_tracking", {"random": 0, "clip": "cyclic", "mode": "test",
                                             "action_space": "feedforward", "feedforward": path})
    env.reset()
    physics, task = env.physics, env.task
    if initial_activations:
        muscles = physics.muscle_ids()
        physics.data.act[physics.model.actuator_actadr[muscles]] = np.load(path)["activations"][0]
    rewards = []
    for step in range(1000):
        timestep = env.step(np.zeros(physics.model.nu))
        rewards.append(timestep.reward)
        if step in report_steps:
            print(f"  step {step}: reward {timestep.reward:.3f}; costliest bodies:",
                  worst_bodies(task, physics))
        if timestep.last():
            break
    return len(rewards), float(np.mean(rewards))


def worst_bodies(task, physics, count: int = 3) -> str:
    """The neck's share (vertebrae and head) of the reward's exponent (the sum over the clip's
    bodies of 0.2 d + 0.1 theta) and the bodies with the largest terms at this frame."""
    cost, names = task.tracking_terms(physics), task.clip.body_names
    neck = np.array([group_of(n) == "neck" for n in names])
    order = np.argsort(cost)[::-1][:count]
    return (f"neck ({neck.sum()} of {len(neck)} bodies) {cost[neck].sum() / cost.sum():.0%} of "
            f"{cost.sum():.2f}; " + ", ".join(f"{names[i]} {cost[i]:.2f}" for i in order))


def main() -> None:
    for label, path in FILES.items():
        for initial in (False, True):
            steps, reward = episode(path, initial, (0, 3, 7, 15))
            print(f"{label}, activations {'from the solution' if initial else 'zero'} at frame "
                  f"0: {steps} steps, mean reward {reward:.3f}")


if __name__ == "__main__":
    main()

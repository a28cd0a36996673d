"""Where the cyclic tracking reward goes when static optimisation's excitations are played
open-loop (no learning): episode length from frame 0, and the bodies that cost most.

Measured for reports/rl/ablation/README.md (round 6; the stretch reflexes around the solution,
round 8). Needs the two static-optimisation files that `make demo` writes
(out/cyclic_static_opt.npz, out/cyclic_static_opt_damped.npz):
    .venv/bin/python scripts/tracking_open_loop.py
"""

from __future__ import annotations

import itertools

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


def reflex_episode(path: str, stiffness: float, damping: float) -> tuple[int, float]:
    """Steps and mean reward from frame 0 with the solution at ``path`` plus a stretch reflex:
    excitation change = stiffness x (l - l_ref) / range + damping x (v - v_ref) / range per
    muscle (l, v its length and velocity, l_ref, v_ref the clip's at the next frame, range its
    calibrated length range; stiffness per unit range, damping in s per unit range)."""
    env = load("ostrich", "mocap_tracking", {"random": 0, "clip": "cyclic", "mode": "test",
                                             "action_space": "feedforward", "feedforward": path,
                                             "feedforward_span": 1.0})
    physics, task = env.physics, env.task
    muscles = physics.muscle_ids()
    low, high = physics.model.actuator_lengthrange[muscles].T
    lengths, velocities = task.reference_muscles(physics)
    timestep, rewards = env.reset(), []
    while not timestep.last():
        frame = min(task.frame(physics) + 1, len(lengths) - 1)
        change = (stiffness * (physics.data.actuator_length[muscles] - lengths[frame])
                  + damping * (physics.data.actuator_velocity[muscles] - velocities[frame]))
        timestep = env.step(np.clip(change / (high - low), -1.0, 1.0))
        rewards.append(timestep.reward)
    return len(rewards), float(np.mean(rewards))


def main() -> None:
    for label, path in FILES.items():
        for initial in (False, True):
            steps, reward = episode(path, initial, (0, 3, 7, 15))
            print(f"{label}, activations {'from the solution' if initial else 'zero'} at frame "
                  f"0: {steps} steps, mean reward {reward:.3f}")
    print("stretch reflexes around the solution with the model's damping:")
    for stiffness, damping in itertools.product([0, 1, 3, 10, 30], [0, 0.1, 0.3, 1]):
        steps, reward = reflex_episode(FILES["with the model's damping"], stiffness, damping)
        print(f"  stiffness {stiffness:2} per range, damping {damping:3} s per range: {steps} "
              f"steps, mean reward {reward:.3f}")


if __name__ == "__main__":
    main()

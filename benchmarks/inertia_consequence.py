"""Benchmark: the simulation consequence of computed segment inertia.

The run task (``ostrich/run``, 120 muscles) built with the published (tabulated) inertia and
with the inertia computed from the bone meshes (``--inertia computed``), driven by the same
uniformly random actions from the same initial state for 1 s of simulated time: control steps
per second of each (same run, same machine) and how far the trajectories diverge (trunk
position, joint angles).

Run: python benchmarks/inertia_consequence.py [--seconds 1.0] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _rollout(model, actions: np.ndarray, seed: int) -> tuple[np.ndarray, float]:
    from workbench.control.environment import SafeEnvironment
    from workbench.control.physics import OstrichPhysics
    from workbench.control.tasks import Run, make_environment

    env = make_environment(OstrichPhysics.from_built(model), Run(random=seed),
                           len(actions) * 0.025 + 1.0, SafeEnvironment)
    env.reset()
    data = env.physics.data

    def state():  # trunk position (world, m), then the joint values
        return np.concatenate([data.xpos[1], data.qpos])

    states = [state()]
    start = time.perf_counter()
    for action in actions:
        if env.step(action).last():  # the bird fell: the comparison ends here
            break
        states.append(state())
    return np.array(states), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    from workbench.build import build_model

    models = {"tabulated": build_model("full"), "computed": build_model("full", inertia="computed")}
    from workbench.control.tasks import CONTROL_TIMESTEP

    steps = int(round(args.seconds / CONTROL_TIMESTEP))
    actions = np.random.default_rng(args.seed).uniform(-1.0, 1.0, (steps, models["tabulated"].nu))
    paths, rates = {}, {name: [] for name in models}
    for _ in range(args.repeats):
        for name, model in models.items():
            paths[name], seconds = _rollout(model, actions, args.seed)
            rates[name].append(steps / seconds)
    print(f"ostrich/run, {steps} control steps ({args.seconds:g} s) of the same random actions, "
          f"best of {args.repeats}")
    for name, model in models.items():
        print(f"  {name:9s} inertia: {model.body_mass.sum():6.2f} kg, "
              f"{max(rates[name]):7.1f} control steps/s")
    print(f"  speed ratio computed / tabulated: {max(rates['computed']) / max(rates['tabulated']):.3f}")
    a, b = paths["tabulated"], paths["computed"]
    shared = min(len(a), len(b))
    if shared <= steps:
        print(f"  an episode ended early (fell): tabulated {len(a) - 1}, computed {len(b) - 1} steps")
    a, b = a[:shared], b[:shared]
    trunk = np.linalg.norm(a[:, :3] - b[:, :3], axis=1)
    hinges = [3 + i for i in range(models["tabulated"].njnt)
              if models["tabulated"].jnt_type[i] == 3]  # mjJNT_HINGE; qpos index = joint index here
    joints = np.degrees(np.abs(a[:, hinges] - b[:, hinges]))
    for t in (0.25, 0.5, 1.0):
        k = min(int(round(t / CONTROL_TIMESTEP)), shared - 1)
        print(f"  after {k * CONTROL_TIMESTEP:4.2f} s: trunk {1000 * trunk[k]:7.1f} mm apart, "
              f"joint angles differ "
              f"by {np.sqrt((joints[k] ** 2).mean()):5.2f} deg RMS ({joints[k].max():5.1f} max)")
    print(f"  trunk height at the end: tabulated {a[-1, 2]:.3f} m, computed {b[-1, 2]:.3f} m")


if __name__ == "__main__":
    main()

"""Benchmark: environment steps per second of every registered task, in one
process and with one worker process per core, against the same running task on
the published model (loaded from the shared data folder when it is there).

The published OstrichRL task code is not part of the shared data, so the
baseline runs this package's ``Run`` task on the published ``ostrich.xml``:
the ratio isolates what the built model and the task wrappers cost.
Run: python benchmarks/task_steps.py [--steps N]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np

PUBLISHED = (Path(__file__).resolve().parents[2] / "shared" / "reference" / "ostrichrl" / "models"
             / "ostrich" / "ostrich.xml")


def _published_run():
    import mujoco

    from workbench.control.environment import SafeEnvironment
    from workbench.control.physics import OstrichPhysics
    from workbench.control.tasks import Run, make_environment

    physics = OstrichPhysics.from_built(mujoco.MjModel.from_xml_path(str(PUBLISHED)))
    return make_environment(physics, Run(random=0), 25.0, SafeEnvironment)


def _make(name: str):
    import workbench.control as control

    if name == "published/run":
        return _published_run()
    domain, task = name.split("/")
    return control.load(domain, task, {"random": 0})


def steps_per_second(name: str, steps: int, seed: int = 0) -> float:
    env = _make(name)
    spec = env.action_spec()
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps,) + spec.shape)
    env.reset()
    start = time.perf_counter()
    for action in actions:
        if env.step(action).last():
            env.reset()
    return steps / (time.perf_counter() - start)


def _worker(job):
    return steps_per_second(*job)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=300, help="control steps (0.025 s) per run")
    args = parser.parse_args()
    import workbench.control as control

    names = [f"{d}/{t}" for d, t in control.registered()]
    if PUBLISHED.is_file():
        names.append("published/run")
    else:
        print(f"published model not found at {PUBLISHED}: no baseline")
    cores = os.cpu_count() or 1
    trials = {name: [] for name in names}
    for _ in range(3):  # interleaved, median: machine noise hits every task alike
        for name in names:
            trials[name].append(steps_per_second(name, args.steps))
    single = {name: float(np.median(rates)) for name, rates in trials.items()}
    with multiprocessing.get_context("spawn").Pool(cores) as pool:
        parallel = {}
        for name in names:
            rates = pool.map(_worker, [(name, args.steps, seed) for seed in range(cores)])
            parallel[name] = sum(rates)
    print(f"{'task':<24}{'1 process':>12}{f'{cores} processes':>14}   (control steps/s)")
    for name in names:
        print(f"{name:<24}{single[name]:>12,.0f}{parallel[name]:>14,.0f}")
    if "published/run" in single:
        print(f"ratio ostrich/run / published model, 1 process: "
              f"{single['ostrich/run'] / single['published/run']:.3f}; "
              f"{cores} processes: {parallel['ostrich/run'] / parallel['published/run']:.3f}")


if __name__ == "__main__":
    main()

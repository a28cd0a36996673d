"""Benchmark: simulation steps per second of the built ``full`` model against the
published model, in the same run, and build times.

The published model is read from the shared data folder when it is there (pass
--published otherwise). Trials alternate between the two models so machine
noise hits both alike; the median rate is reported. Target ratio >= 0.95.
Run: make benchmark  (or python benchmarks/build_and_step.py --help)
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from workbench.build import build_model, load_source

DEFAULT_PUBLISHED = (Path(__file__).resolve().parents[2] / "shared" / "reference" / "ostrichrl"
                     / "models" / "ostrich" / "ostrich.xml")


def steps_per_second(model: mujoco.MjModel, steps: int, seed: int) -> float:
    data = mujoco.MjData(model)
    controls = np.random.default_rng(seed).uniform(0, 1, (steps, model.nu))
    start = time.perf_counter()
    for control in controls:
        data.ctrl[:] = control
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def timed(function, *args):
    start = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--published", type=Path, default=DEFAULT_PUBLISHED)
    parser.add_argument("--steps", type=int, default=2000, help="steps per trial (0.0025 s each)")
    parser.add_argument("--trials", type=int, default=15)
    args = parser.parse_args()

    source, load_s = timed(load_source)
    print(f"load tables and specs: {load_s:.2f} s")
    for variant in source.variants:
        _, seconds = timed(build_model, variant, source)
        print(f"build {variant:<12} {seconds:.2f} s")
    built = build_model("full", source)
    if not args.published.is_file():
        print(f"published model not found at {args.published}: built model only")
        rate = statistics.median(steps_per_second(built, args.steps, t) for t in range(args.trials))
        print(f"built full: {rate:,.0f} steps/s")
        return
    published, load_published_s = timed(mujoco.MjModel.from_xml_path, str(args.published))
    print(f"load published ostrich.xml: {load_published_s:.2f} s")
    rates = {"built": [], "published": []}
    for trial in range(args.trials):
        order = [("built", built), ("published", published)]
        for name, model in order[::-1] if trial % 2 else order:  # alternate who goes first
            rates[name].append(steps_per_second(model, args.steps, trial))
    built_rate, published_rate = (statistics.median(rates[k]) for k in ("built", "published"))
    print(f"steps/s (median of {args.trials} x {args.steps} steps, random excitations): "
          f"built {built_rate:,.0f}, published {published_rate:,.0f}")
    print(f"ratio built/published: {built_rate / published_rate:.3f} (target >= 0.95)")


if __name__ == "__main__":
    main()

"""Benchmark: how fast each length-range method gets every muscle's extremes
within 0.1 % of its span of the best known value, in one run.

Methods: random sampling alone (the paper's method), sampling plus L-BFGS-B
refinement (``ostrich-calibrate``'s default), and MuJoCo's mj_setLengthRange.
The best known value of each extreme is the best any method found, including
a long refined run. Goal: every muscle within 0.1 % in under 10 s.
Run: python benchmarks/calibrate_convergence.py [--builtin-muscles N]
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from workbench.build import build_model
from workbench.calibrate import CalibrateConfig, LengthModel, muscle_joints, run
from workbench.calibrate.builtin import builtin_length_range
from workbench.calibrate.lengths import joint_box

TOLERANCE = 1e-3  # of each muscle's span


def refined(samples: int, starts: int, iterations: int) -> tuple[np.ndarray, float, int]:
    start = time.perf_counter()
    result = run(CalibrateConfig(samples=samples, starts=starts, max_iterations=iterations,
                                 figures=False, moment_arm_points=2))
    seconds = time.perf_counter() - start  # includes building and 2-point moment-arm curves
    return result.ranges[["min_length_m", "max_length_m"]].to_numpy(), seconds, result.evaluations


def sampling_alone(model, tendons, best, budget: int, batch: int = 500):
    """Samples and seconds until each extreme is within tolerance (inf if never)."""
    lengths, rng = LengthModel(model), np.random.default_rng(1)
    index, low, high = joint_box(model)
    span = best[:, 1] - best[:, 0]
    reached = np.full(best.shape, np.inf)
    reached_s = np.full(best.shape, np.inf)
    running = np.array([np.full(len(tendons), np.inf), np.full(len(tendons), -np.inf)]).T
    start, done = time.perf_counter(), 0
    pool = ThreadPoolExecutor(max_workers=os.cpu_count() or 1)  # as many threads as calibrate uses
    while done < budget and np.isinf(reached).any():
        poses = np.tile(model.qpos0, (batch, 1))
        poses[:, index] = rng.uniform(low, high, (batch, len(index)))
        parts = np.array_split(poses, os.cpu_count() or 1)
        values = np.concatenate(list(pool.map(lengths.lengths, parts)))[:, tendons]
        running[:, 0] = np.minimum(running[:, 0], values.min(axis=0))
        running[:, 1] = np.maximum(running[:, 1], values.max(axis=0))
        done += batch
        close = np.abs(running - best) <= TOLERANCE * span[:, None]
        newly = close & np.isinf(reached)
        reached[newly], reached_s[newly] = done, time.perf_counter() - start
    pool.shutdown()
    return reached, reached_s, done, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sampling-budget", type=int, default=100_000)
    parser.add_argument("--builtin-muscles", type=int, default=6,
                        help="muscles to try with mj_setLengthRange (all: 120, ~2 s each)")
    args = parser.parse_args()
    model = build_model("full")
    muscles = muscle_joints(model)
    tendons = np.array([m.tendon for m in muscles])

    print("long refined run (reference) ...", flush=True)
    long_run, long_s, _ = refined(30_000, 10, 200)
    default, default_s, default_evals = refined(4000, 3, 60)
    builtin = [builtin_length_range(model, m.actuator) for m in muscles[: args.builtin_muscles]]
    best = long_run.copy()
    best[:, 0] = np.minimum(best[:, 0], default[:, 0])
    best[:, 1] = np.maximum(best[:, 1], default[:, 1])
    span = best[:, 1] - best[:, 0]

    within = np.abs(default - best) <= TOLERANCE * span[:, None]
    print(f"\nreference: 30,000 samples + 10 refined starts, {long_s:.1f} s")
    print(f"sampling + refinement (defaults: 4,000 samples, 3 starts): {default_s:.1f} s, "
          f"{default_evals:,} evaluations; extremes within 0.1 %: {within.sum()}/{within.size}; "
          f"muscles with both: {within.all(axis=1).sum()}/{len(muscles)}")

    reached, reached_s, used, spent = sampling_alone(model, tendons, best, args.sampling_budget)
    hit = np.isfinite(reached)
    print(f"sampling alone, up to {used:,} samples: extremes within 0.1 %: {hit.sum()}/{hit.size}")
    if hit.all():
        print(f"  all reached after {reached.max():,.0f} samples, {reached_s.max():.1f} s")
        print(f"  ratios sampling alone / sampling + refinement: time {reached_s.max() / default_s:.1f}, "
              f"evaluations {reached.max() / default_evals:.1f}")
    else:
        worst = np.argsort(-(~hit).sum(axis=1))[:5]
        print(f"  never reached within the budget, e.g.: {', '.join(muscles[i].muscle for i in worst)}")
        print(f"  ratios sampling alone / sampling + refinement (lower bounds): time > "
              f"{spent / default_s:.1f}, evaluations > {used / default_evals:.1f}")

    failed = [b for b in builtin if b.error]
    good = [i for i, b in enumerate(builtin) if not b.error and
            abs(b.min_length_m - best[i, 0]) <= TOLERANCE * span[i] and
            abs(b.max_length_m - best[i, 1]) <= TOLERANCE * span[i]]
    per_muscle = np.mean([b.seconds for b in builtin]) if builtin else float("nan")
    print(f"mj_setLengthRange on {len(builtin)} muscles: {len(failed)} failed, {len(good)} within 0.1 %, "
          f"{per_muscle:.2f} s per muscle (~{per_muscle * len(muscles):.0f} s for all {len(muscles)})")
    print(f"  ratio time mj_setLengthRange (all muscles, extrapolated) / sampling + refinement: "
          f"{per_muscle * len(muscles) / default_s:.1f}")
    for b in failed:
        print(f"  {b.muscle}: {b.error[:100]}")


if __name__ == "__main__":
    main()

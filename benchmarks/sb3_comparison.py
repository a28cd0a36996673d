"""Comparison: Stable-Baselines3 SAC and TD3 on a task through the Gymnasium adapter, with the
same step budget, seeds, test episodes and log format as ``ostrich-train``, so their learning
curves can be drawn beside TD4's with ``ostrich-curves``.

Run: python benchmarks/sb3_comparison.py --steps N --seeds 0 1 --out runs/sb3
then: ostrich-curves --runs policies/neck_reach --label TD4 --runs runs/sb3/sac_seed0 --label SAC ...
Hyperparameters: SB3's defaults, except 256x256 networks (as TD4) and learning starts, which
follow TD4's defaults (updates from 50,000 steps, scaled down with --learning-starts).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from workbench.outputs import write_files_atomically


def train(algorithm: str, task: str, steps: int, seed: int, out: Path, epoch_steps: int,
          test_episodes: int, learning_starts: int) -> pd.DataFrame:
    import gymnasium
    import torch
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.callbacks import BaseCallback

    import workbench.control  # noqa: F401  (registers the environments)
    from workbench.control.evaluation import run_episodes
    from workbench.control.gym import ENVIRONMENTS
    from workbench.control.workers import load_task

    torch.set_num_threads(1)
    name = next(n for n, pair in ENVIRONMENTS.items() if "/".join(pair) == task)
    test_env, rows, start = load_task(task, seed + 10 ** 6), [], time.perf_counter()

    class Tester(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % epoch_steps == 0:
                policy = lambda obs: self.model.predict(obs, deterministic=True)[0]  # noqa: E731
                test = run_episodes(test_env, policy, test_episodes)
                rows.append({"epoch": len(rows) + 1, "steps": self.num_timesteps,
                             "wall_time_s": round(time.perf_counter() - start, 2),
                             "test_return": test["return"].mean(),
                             "test_episode_length": test["steps"].mean(),
                             "test_success_rate": test["success"].mean()})
                write_files_atomically({out / "log.csv": pd.DataFrame(rows).to_csv(index=False)})
            return True

    kind = {"sac": SAC, "td3": TD3}[algorithm]
    model = kind("MlpPolicy", gymnasium.make(name), seed=seed, device="cpu",
                 learning_starts=learning_starts, policy_kwargs={"net_arch": [256, 256]})
    model.learn(steps, callback=Tester())
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="ostrich/neck_reach")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--algorithms", nargs="+", default=["sac", "td3"])
    parser.add_argument("--epoch-steps", type=int, default=20_000)
    parser.add_argument("--test-episodes", type=int, default=5)
    parser.add_argument("--learning-starts", type=int, default=50_000)
    parser.add_argument("--out", type=Path, default=Path("runs/sb3"))
    args = parser.parse_args()
    for algorithm in args.algorithms:
        for seed in args.seeds:
            log = train(algorithm, args.task, args.steps, seed, args.out / f"{algorithm}_seed{seed}",
                        args.epoch_steps, args.test_episodes, args.learning_starts)
            last = log.iloc[-1]
            print(f"{algorithm} seed {seed}: {int(last.steps)} steps in {last.wall_time_s:.0f} s, "
                  f"test return {last.test_return:.2f}, success {last.test_success_rate:.2f}")


if __name__ == "__main__":
    main()

"""``ostrich-rollout``: run a policy on a task; video, frame strip, excitations."""

from __future__ import annotations


import numpy as np

from workbench.build.render import RenderError
from workbench.config import parse_config, run_cli
from workbench.control.rollout import RolloutConfig, run


def rollout_main(argv: list[str] | None = None) -> int:
    config = parse_config(RolloutConfig, argv, "ostrich-rollout",
                          "Run a policy on a task, render it offscreen and record excitations.")

    def main():
        result = run(config)
        print(f"{config.task}: {len(result.rewards)} steps, {result.episodes} episode(s), "
              f"mean reward {result.rewards.mean():.4f}, {result.unstable_steps} unstable step(s)")
        for path in (config.video, config.strip, config.excitations):
            if path:
                print(f"wrote {path}")

    return run_cli(main, (ValueError, RenderError, FileNotFoundError))


def static_opt_main(argv: list[str] | None = None) -> int:
    from workbench.control.static_optimization import StaticOptimizationConfig
    from workbench.control.static_optimization import run as solve

    config = parse_config(StaticOptimizationConfig, argv, "ostrich-static-opt",
                          "Muscle activations and excitations from a motion clip by static "
                          "optimisation (inverse dynamics + QP with foot contact forces).")

    def main():
        result = solve(config)
        force = np.linalg.norm(result.residuals[:, :3], axis=1)
        print(f"{config.clip}: {len(result.time_s)} frames in {result.seconds:.1f} s, "
              f"{int(result.infeasible.sum())} infeasible; root residual force median "
              f"{np.median(force):.1f} N, max {force.max():.1f} N; reserve torque median "
              f"{np.median(np.abs(result.reserves)):.3f} N m")
        if config.out:
            print(f"wrote {config.out}")

    return run_cli(main, (ValueError, FileNotFoundError))

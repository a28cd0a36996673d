"""``ostrich-rollout``: run a policy on a task; video, frame strip, excitations."""

from __future__ import annotations

import sys

from workbench.build.render import RenderError
from workbench.config import parse_config, run_cli
from workbench.control.rollout import RolloutConfig, run


def rollout_main(argv: list[str] | None = None) -> int:
    config = parse_config(RolloutConfig, argv, "ostrich-rollout",
                          "Run a policy on a task, render it offscreen and record excitations.")
    if argv is None and sys.stderr.isatty():
        config.progress = True

    def main():
        result = run(config)
        print(f"{config.task}: {len(result.rewards)} steps, {result.episodes} episode(s), "
              f"mean reward {result.rewards.mean():.4f}, {result.unstable_steps} unstable step(s)")
        for path in (config.video, config.strip, config.excitations):
            if path:
                print(f"wrote {path}")

    return run_cli(main, (ValueError, RenderError, FileNotFoundError))

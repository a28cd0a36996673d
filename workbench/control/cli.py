"""``ostrich-rollout``: run a policy on a task; video, frame strip, excitations."""

from __future__ import annotations

import dataclasses
import signal
import sys

from workbench.config import explicit_options, parse_config, run_cli
from workbench.control.policy import CurvesConfig, EvaluateConfig, evaluate, plot_curves
from workbench.control.rollout import RolloutConfig, run
from workbench.control.sweep import SweepConfig
from workbench.control.sweep import run as sweep
from workbench.control.training import run as train
from workbench.control.training_config import TrainConfig, saved_config
from workbench.control.viewer import ViewConfig
from workbench.control.viewer import run as view


def rollout_main(argv: list[str] | None = None) -> int:
    config = parse_config(RolloutConfig, argv, "ostrich-rollout",
                          "Run a policy on a task, render it offscreen and record excitations.")

    def main():
        result = run(config)
        print(f"{config.task}: {len(result.rewards)} steps, {result.episodes} episode(s), "
              f"mean reward {result.rewards.mean():.4f}, {result.unstable_steps} unstable step(s)")
        for path in (config.video, config.strip, config.record):
            if path:
                print(f"wrote {path}")

    return run_cli(main)


def _train_config(argv: list[str] | None):
    """The TrainConfig of ``argv``; with --resume, the run's saved config updated by the
    options given explicitly."""
    config = parse_config(TrainConfig, argv, "ostrich-train",
                          "Train a policy with TD4 (or TD3, D4PG) on a task; resumable.")
    if not config.resume or config.out is None:
        return config
    given = explicit_options(TrainConfig, argv)
    saved = saved_config(config.out)
    given |= {"resume", "progress"}
    return dataclasses.replace(saved, **{name: getattr(config, name) for name in given})


def train_main(argv: list[str] | None = None) -> int:

    def main():
        def stop(signum, frame):
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, stop)  # `kill` stops a run as Ctrl-C does: checkpointed
        config = _train_config(argv)
        result = train(config)
        last = result.log.iloc[-1] if len(result.log) else {}
        start = f" (resumed at {result.resumed_from})" if result.resumed_from is not None else ""
        print(f"{config.task}: {result.steps} steps{start}, test return "
              f"{last.get('test_return', float('nan')):.3f}, wrote {result.out}")

    return run_cli(main)


def evaluate_main(argv: list[str] | None = None) -> int:
    config = parse_config(EvaluateConfig, argv, "ostrich-evaluate",
                          "Run a trained policy for whole episodes; one CSV row per episode.")

    def main():
        table = evaluate(config)
        success = table["success"].mean()
        speed = table["mean_forward_velocity_m_s"].mean()
        wrote = f"; wrote {config.out_file}" if config.out_file else ""
        print(f"{table.attrs['task']}: {len(table)} episodes, mean return {table['return'].mean():.3f}, "
              f"success {success:.2f}, forward velocity {speed:.2f} m/s{wrote}")
        if "tracking_goals_met" in table:
            print(f"tracking goals met in {int(table['tracking_goals_met'].sum())} of "
                  f"{len(table)} episodes: mean tracking reward "
                  f"{table['mean_tracking_reward'].mean():.3f} (goal 0.5), lowest pelvis "
                  f"{table['min_pelvis_height_m'].min():.2f} m (0.6), fewest strides "
                  f"{int(table['complete_strides'].min())} (10)")

    return run_cli(main)


def curves_main(argv: list[str] | None = None) -> int:
    config = parse_config(CurvesConfig, argv, "ostrich-curves",
                          "Learning curves of one or several runs (mean ± sd over runs).")

    def main():
        plot_curves(config)
        print(f"wrote {config.out_file}")

    return run_cli(main)


def sweep_main(argv: list[str] | None = None) -> int:
    config = parse_config(SweepConfig, argv, "ostrich-sweep",
                          "Train tasks x seeds x hyperparameter grids, each run resumable, on Ray "
                          "(--ray local or a cluster address) or in turn.")

    def main():
        table = sweep(config)
        print(table.to_string(index=False))
        print(f"wrote {config.out}/sweep.csv")

    return run_cli(main)


def view_main(argv: list[str] | None = None) -> int:
    config = parse_config(ViewConfig, argv, "ostrich-view",
                          "Show a model, a clip or a rollout in MuJoCo's viewer (space: play/"
                          "pause, . and ,: step, + and -: speed), or render one frame to PNG.")

    def main():
        shown = view(config, on_open=lambda: print("viewer open", flush=True, file=sys.stderr))
        if config.out_file:
            print(f"wrote {config.out_file}")
        else:
            print(f"showed {shown} frame(s)")

    return run_cli(main)

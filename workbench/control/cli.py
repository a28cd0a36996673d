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
        for path in (config.video, config.strip, config.record):
            if path:
                print(f"wrote {path}")

    return run_cli(main, (ValueError, RenderError, FileNotFoundError))


def static_opt_main(argv: list[str] | None = None) -> int:
    from workbench.control.static_optimization import StaticOptimizationConfig, interior_frames
    from workbench.control.static_optimization import run as solve

    config = parse_config(StaticOptimizationConfig, argv, "ostrich-static-opt",
                          "Muscle activations and excitations from a motion clip by static "
                          "optimisation (inverse dynamics + QP with foot contact forces).")

    def main():
        result = solve(config)
        force = np.linalg.norm(result.residuals[:, :3], axis=1)
        inside = force[interior_frames(len(force))]
        print(f"{config.clip}: {len(result.time_s)} frames in {result.seconds:.1f} s, "
              f"{int(result.infeasible.sum())} infeasible; root residual force median "
              f"{np.median(force):.1f} N, max {force.max():.1f} N (frames whose smoothing "
              f"window is inside the clip: max {inside.max() if inside.size else np.nan:.1f} N); "
              f"reserve torque median {np.median(np.abs(result.reserves)):.3f} N m")
        print(_largest_reserve_share(config, result))
        passes = result.reduction_passes
        if passes is not None:
            print("residual reduction (body weights; moment in body weight x COM height):")
            print(passes.round(4).to_string(index=False))
            if passes.attrs.get("note"):
                print(f"residual reduction: {passes.attrs['note']}")
            shift = ", ".join(f"{1000 * v:+.1f}" for v in result.com_shift)
            print(f"trunk's centre of mass moved ({shift}) mm in its own frame (x, y, z)")
        if config.out_file:
            print(f"wrote {config.out_file}")

    return run_cli(main, (ValueError, FileNotFoundError))


def _largest_reserve_share(config, result) -> str:
    """A line naming the joint whose reserve carries the largest share of its net torque."""
    from workbench.build import build_model, load_source
    from workbench.control.joint_loads import reserve_shares
    from workbench.control.static_optimization import interior_frames

    frames = interior_frames(len(result.time_s))
    if not frames.any():
        return "reserves: too few frames for their share of the joint torques"
    model = build_model(config.variant, load_source(config.tables, config.specs))
    if result.com_shift is not None:  # solved with the trunk's centre of mass moved
        from workbench.control.com_adjustment import shifted_model

        model = shifted_model(model, result.com_shift)
    shares = reserve_shares(model, result, frames, config.model_damping).dropna()
    worst = shares.loc[shares.share.idxmax()]
    return (f"reserves: largest share of a joint's net torque (RMS, interior frames) "
            f"{worst.share:.2f} at {worst.joint}; {int((shares.share > 0.05).sum())} of "
            f"{len(shares)} joints above 0.05")


def _train_config(argv: list[str] | None):
    """The TrainConfig of ``argv``; with --resume, the run's saved config updated by the
    options given explicitly."""
    import dataclasses

    from workbench.config import explicit_options
    from workbench.control.training import TrainConfig, saved_config

    config = parse_config(TrainConfig, argv, "ostrich-train",
                          "Train a policy with TD4 (or TD3, D4PG) on a task; resumable.")
    if not config.resume or config.out is None:
        return config
    given = explicit_options(TrainConfig, argv)
    saved = saved_config(config.out)
    given |= {"resume", "progress"}
    return dataclasses.replace(saved, **{name: getattr(config, name) for name in given})


def train_main(argv: list[str] | None = None) -> int:
    from workbench.control.checkpoints import CheckpointError

    def main():
        import signal

        from workbench.control.training import run as train

        def stop(signum, frame):
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, stop)  # `kill` stops a run as Ctrl-C does: checkpointed
        config = _train_config(argv)
        result = train(config)
        last = result.log.iloc[-1] if len(result.log) else {}
        start = f" (resumed at {result.resumed_from})" if result.resumed_from is not None else ""
        print(f"{config.task}: {result.steps} steps{start}, test return "
              f"{last.get('test_return', float('nan')):.3f}, wrote {result.out}")

    return run_cli(main, (ValueError, FileNotFoundError, CheckpointError, NotADirectoryError))


def evaluate_main(argv: list[str] | None = None) -> int:
    from workbench.control.policy import EvaluateConfig, evaluate

    config = parse_config(EvaluateConfig, argv, "ostrich-evaluate",
                          "Run a trained policy for whole episodes; one CSV row per episode.")

    def main():
        table = evaluate(config)
        success = table["success"].mean()
        speed = table["mean_forward_velocity_m_s"].mean()
        print(f"{table.attrs['task']}: {len(table)} episodes, mean return {table['return'].mean():.3f}, "
              f"success {success:.2f}, forward velocity {speed:.2f} m/s; wrote {config.out_file}")

    return run_cli(main, (ValueError, FileNotFoundError))


def curves_main(argv: list[str] | None = None) -> int:
    from workbench.control.policy import CurvesConfig, plot_curves

    config = parse_config(CurvesConfig, argv, "ostrich-curves",
                          "Learning curves of one or several runs (mean ± sd over runs).")

    def main():
        plot_curves(config)
        print(f"wrote {config.out_file}")

    return run_cli(main, (ValueError, FileNotFoundError))


def sweep_main(argv: list[str] | None = None) -> int:
    from workbench.control.checkpoints import CheckpointError
    from workbench.control.sweep import SweepConfig
    from workbench.control.sweep import run as sweep

    config = parse_config(SweepConfig, argv, "ostrich-sweep",
                          "Train tasks x seeds x hyperparameter grids, each run resumable, on Ray "
                          "(--ray local or a cluster address) or in turn.")

    def main():
        table = sweep(config)
        print(table.to_string(index=False))
        print(f"wrote {config.out}/sweep.csv")

    return run_cli(main, (ValueError, FileNotFoundError, CheckpointError))


def view_main(argv: list[str] | None = None) -> int:
    from workbench.control.viewer import ViewConfig
    from workbench.control.viewer import run as view

    config = parse_config(ViewConfig, argv, "ostrich-view",
                          "Show a model, a clip or a rollout in MuJoCo's viewer (space: play/"
                          "pause, . and ,: step, + and -: speed), or render one frame to PNG.")

    def main():
        import sys

        shown = view(config, on_open=lambda: print("viewer open", flush=True, file=sys.stderr))
        if config.out_file:
            print(f"wrote {config.out_file}")
        else:
            print(f"showed {shown} frame(s)")

    return run_cli(main, (ValueError, FileNotFoundError, RenderError))

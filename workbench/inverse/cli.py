"""``ostrich-static-opt``: parse, call the inverse stage, report."""

from __future__ import annotations

import numpy as np

from workbench.build import build_model, load_source
from workbench.config import parse_config, run_cli
from workbench.inverse.com_adjustment import shifted_model
from workbench.inverse.joint_loads import reserve_shares
from workbench.inverse.smoothing import interior_frames
from workbench.inverse.stage import StaticOptimizationConfig, run


def static_opt_main(argv: list[str] | None = None) -> int:
    config = parse_config(StaticOptimizationConfig, argv, "ostrich-static-opt",
                          "Muscle activations and excitations from a motion clip by static "
                          "optimisation (inverse dynamics + QP with foot contact forces).")

    def main():
        result = run(config)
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

    return run_cli(main)


def _largest_reserve_share(config, result) -> str:
    """A line naming the joint whose reserve carries the largest share of its net torque."""
    frames = interior_frames(len(result.time_s))
    if not frames.any():
        return "reserves: too few frames for their share of the joint torques"
    model = build_model(config.variant, load_source(config.tables, config.specs))
    if result.com_shift is not None:  # solved with the trunk's centre of mass moved
        model = shifted_model(model, result.com_shift)
    shares = reserve_shares(model, result, frames, config.model_damping).dropna()
    worst = shares.loc[shares.share.idxmax()]
    return (f"reserves: largest share of a joint's net torque (RMS, interior frames) "
            f"{worst.share:.2f} at {worst.joint}; {int((shares.share > 0.05).sum())} of "
            f"{len(shares)} joints above 0.05")

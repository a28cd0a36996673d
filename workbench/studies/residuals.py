"""Root residuals on every published clip, before and after residual reduction.

For each clip: duty factor per foot, the root residual force (median and 95th percentile,
body weights) and moment (median, body weight x COM height), peak vertical ground force (body
weights), reserve torques relative to the joint's net torques (muscles' and reserve's, with the
ground's forces: ``workbench.inverse.joint_loads``; RMS over the interior frames; median over
all joints, the legs' and the neck's, and the legs' largest with its joint), before and after
``--passes`` passes of residual reduction whose root changes stay within ``--max-root-shift-m``
and ``--max-root-turn-deg``
(default 0.02 m and 2 degrees, what Hicks et al. 2015 accept for RRA) with the trunk's centre
of mass moved within ``--max-com-shift-m`` (default 0.03 m), the largest root shift and turn,
and the centre of mass's shift. The residual force's median and 95th percentile are given over
all frames and (``_interior``) over the frames whose smoothing window lies inside the clip (not
the 4 at each end, whose accelerations are extrapolated). Static optimisation as ``ostrich-static-opt``
runs it by default (contact at the foot geoms).

Run: ostrich-study residuals --passes 3 --out reports/residuals: residuals_by_clip.csv and .png,
reserves_by_joint.csv and .png (every joint's share per clip); with ``--shared-com``,
residuals_shared_com.csv only; ``--from-table CSV`` only redraws residuals_by_clip.png.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import list_clips, load_clip
from workbench.config import option, path_field
from workbench.figures import png_bytes
from workbench.inverse.com_adjustment import shared_com_shift
from workbench.inverse.joint_loads import reserve_shares
from workbench.inverse.qp import ROOT_DOFS
from workbench.inverse.residual_reduction import reduce_residuals
from workbench.inverse.root_problem import residual_scale
from workbench.inverse.smoothing import interior_frames
from workbench.inverse.static_optimization import static_optimization
from workbench.studies.output import Progress, StudyOutput, csv_text, quiet


@dataclass
class ResidualsConfig:
    passes: int = option("passes of residual reduction", 2)
    clips: list[str] = option("these clips only (default: every clip of the full model)", [])
    max_root_shift_m: float = option("bound on the root translations' change (m)", 0.02)
    max_root_turn_deg: float = option("bound on the root rotations' change (degrees; 0: none)",
                                      2.0)
    max_com_shift_m: float = option("bound on the trunk's centre-of-mass shift (m; 0: none)",
                                    0.03)
    shared_com: bool = option("one centre-of-mass shift for all the ostrich's clips, estimated "
                              "over them together (within --max-com-shift-m), not one per clip",
                              False)
    from_table: Path | None = path_field("only draw residuals_by_clip.png from this residuals "
                                         "table")


def _row(model, result, weight: float, height: float, label: str) -> dict:

    inside = interior_frames(len(result.residuals))
    force = np.linalg.norm(result.residuals[:, :3], axis=1) / weight
    moment = np.linalg.norm(result.residuals[:, 3:ROOT_DOFS], axis=1) / (weight * height)
    shares = reserve_shares(model, result, frames=inside)  # of each joint's net torque (RMS)
    share = shares.share.to_numpy()
    legs = shares.joint.str.startswith(("r_", "l_")).to_numpy()
    finite = np.isfinite(share)
    return {f"{label}_residual_force_median_bw": float(np.median(force)),
            f"{label}_residual_force_p95_bw": float(np.percentile(force, 95)),
            f"{label}_residual_force_median_bw_interior": float(np.median(force[inside])),
            f"{label}_residual_force_p95_bw_interior": float(np.percentile(force[inside], 95)),
            f"{label}_peak_vertical_force_bw": float(result.contact_forces[..., 2].sum(axis=1).max()
                                                     / weight),
            f"{label}_reserve_share_median": float(np.median(share[finite])),
            f"{label}_reserve_share_legs_median": float(np.median(share[finite & legs])),
            f"{label}_reserve_share_neck_median": float(np.median(share[finite & ~legs])),
            f"{label}_reserve_share_legs_max": float(share[finite & legs].max()),
            f"{label}_reserve_share_legs_max_joint":
                str(shares.joint[finite & legs].iloc[share[finite & legs].argmax()]),
            f"{label}_residual_moment_median_bw_h": float(np.median(moment)),
            f"{label}_residual_moment_median_bw_h_interior": float(np.median(moment[inside])),
            f"{label}_residual_moment_p95_bw_h_interior": float(np.percentile(moment[inside], 95))}


PANELS = (("residual_force_median_bw_interior", "force, median (BW)", 0.05),
          ("residual_force_p95_bw_interior", "force, 95th pct (BW)", 0.15),
          ("residual_moment_median_bw_h_interior", "moment, median (BW h)", 0.02))
"""Figure panels: column (after before_/after_), axis label, and issue 9's goal after Hicks
et al. 2015 (body weights; body weight x COM height)."""


def figure_png(table: pd.DataFrame) -> bytes:
    """Per clip, the residual force's median and 95th percentile and the residual moment's
    median (interior frames) before and after the reduction, against the goals; a log scale
    from 0.001, as the clips span 0.001-2 BW."""
    import matplotlib.pyplot as plt

    panels = [panel for panel in PANELS if f"after_{panel[0]}" in table]  # older tables
    figure, axes = plt.subplots(len(panels), 1, figsize=(13, 3.2 * len(panels)), sharex=True)
    where = np.arange(len(table))
    for axis, (column, statistic, goal) in zip(axes, panels):
        for offset, label in ((-0.2, "before"), (0.2, "after")):
            values = table[f"{label}_{column}"].to_numpy()
            bars = axis.bar(where + offset, values, 0.4, label=f"{label} reduction")
            low = values < 1e-3  # off the scale: a mark at its foot says so
            axis.scatter(where[low] + offset, np.full(low.sum(), 1.4e-3), marker="v", s=14,
                         color=bars.patches[0].get_facecolor(),
                         label="below 0.001" if label == "after" and low.any() else None)
        axis.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal}")
        axis.set_yscale("log")
        axis.set_ylim(1e-3, 40)  # standing clips reach 1e-8: the floor keeps the rest readable
        axis.set_ylabel(statistic)
        axis.legend(fontsize=8, loc="upper center", ncols=4)  # above the bars
    axes[0].set_title("Root residuals per clip, frames whose smoothing window is inside the clip")
    axes[-1].set_xticks(where, table["clip"].astype(str), rotation=90)
    figure.tight_layout()
    return png_bytes(figure, dpi=90)


def reserves_png(by_joint: pd.DataFrame) -> bytes:
    """Per joint, the reserve's share of its net torque after the reduction: the median over
    clips and the spread between their 25th and 75th percentiles, on a log scale, against the
    5 % goal; legs and neck in two panels."""
    import matplotlib.pyplot as plt

    after = by_joint[by_joint.reduction == "after"].dropna(subset=["share"])
    figure, axes = plt.subplots(2, 1, figsize=(13, 7))
    for axis, legs in zip(axes, (True, False)):
        part = after[after.joint.str.startswith(("r_", "l_")) == legs]
        order = list(dict.fromkeys(part.joint))
        quartiles = part.groupby("joint").share.quantile([0.25, 0.5, 0.75]).unstack().loc[order]
        where = np.arange(len(order))
        axis.bar(where, quartiles[0.5].clip(lower=1e-4), 0.6, label="median over clips")
        axis.vlines(where, quartiles[0.25].clip(lower=1e-4), quartiles[0.75].clip(lower=1e-4),
                    color="k", lw=1.2, label="25th-75th percentile")
        axis.axhline(0.05, color="k", ls="--", lw=0.8, label="goal 0.05")
        axis.set_yscale("log")
        axis.set_ylim(1e-4, 30)
        axis.set_xticks(where, order, rotation=90, fontsize=8)
        axis.set_ylabel("reserve / net torque (RMS)")
        axis.set_title("legs" if legs else "neck and head", fontsize=10)
        axis.legend(fontsize=8, loc="upper left", ncols=3)
    figure.suptitle("Reserves' share of each joint's net torque after residual reduction, "
                    "interior frames")
    figure.tight_layout()
    return png_bytes(figure, dpi=90)


def _clip_rows(model, name: str, reduced, weight: float, height: float):
    """The clip's row of the table and its joints' reserve shares, before and after."""

    first = reduced.first
    row = {"clip": name, "frames": first.time_s.size,
           "duty_right": first.stance[:, 0].mean(), "duty_left": first.stance[:, 1].mean()}
    shares = []
    for label, result, solved_on in (("before", first, model),
                                      ("after", reduced.result, reduced.model)):
        row.update(_row(solved_on, result, weight, height, label))
        frames = interior_frames(result.time_s.size)
        shares.append(reserve_shares(solved_on, result, frames).assign(clip=name,
                                                                       reduction=label))
    row["root_shift_max_m"] = float(np.abs(reduced.root_shift[:, :3]).max())
    row["root_turn_max_deg"] = float(np.rad2deg(np.abs(reduced.root_shift[:, 3:6]).max()))
    row["com_shift_forward_m"], row["com_shift_left_m"] = map(float, reduced.com_shift_m[:2])
    return row, shares


def shared_shift(model, names, bound_m: float) -> np.ndarray:
    """One trunk centre-of-mass shift (m) for all the ostrich's own clips in ``names`` (not the
    retargeted rankin2016_*), each with the stance of a first static optimisation."""

    clips = [load_clip(n) for n in names if not n.startswith("rankin")]
    stances = [static_optimization(model, clip).stance for clip in clips]
    return shared_com_shift(model, clips, stances, bound_m)


def run(config: ResidualsConfig, progress: Progress = quiet) -> StudyOutput:
    """The residuals table and figures over ``config.clips`` (module docstring)."""
    if config.from_table:
        table = pd.read_csv(config.from_table, dtype={"clip": str})
        return StudyOutput({"residuals_by_clip.png": figure_png(table)}, "redrew the figure")
    model = build_model("full")
    scale = residual_scale(model)  # body weight; body weight x standing COM height
    weight, height = 1 / scale[0], scale[0] / scale[3]
    names = config.clips or list_clips(model=model)
    given = None
    if config.shared_com:
        given = shared_shift(model, names, config.max_com_shift_m)
        progress(f"shared centre-of-mass shift: {np.round(1000 * given, 1)} mm")
    rows, joints = [], []
    for name in names:
        reduced = reduce_residuals(model, load_clip(name), config.passes,
                                   max_root_shift_m=config.max_root_shift_m,
                                   max_root_turn_rad=np.deg2rad(config.max_root_turn_deg),
                                   max_com_shift_m=config.max_com_shift_m, com_shift_m=given)
        row, shares = _clip_rows(model, name, reduced, weight, height)
        rows.append(row)
        joints += shares
        progress(f"{name}: {({k: round(v, 3) for k, v in row.items() if isinstance(v, float)})}")
    table = pd.DataFrame(rows)
    summary = table[["clip", "before_residual_force_median_bw_interior",
                     "after_residual_force_median_bw_interior",
                     "after_residual_moment_median_bw_h_interior"]].round(4).to_string(index=False)
    if config.shared_com:
        return StudyOutput({"residuals_shared_com.csv": csv_text(table)}, summary,
                           {"residuals_shared_com": table})
    by_joint = pd.concat(joints)[["clip", "reduction", "joint", "reserve_rms_nm", "torque_rms_nm",
                                  "share"]]
    return StudyOutput({"residuals_by_clip.csv": csv_text(table),
                        "reserves_by_joint.csv": csv_text(by_joint),
                        "reserves_by_joint.png": reserves_png(by_joint),
                        "residuals_by_clip.png": figure_png(table)}, summary,
                       {"residuals_by_clip": table, "reserves_by_joint": by_joint})

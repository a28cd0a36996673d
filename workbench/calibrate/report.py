"""Calibration outputs: CSV tables, figures and an HTML report, written atomically."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.calibrate.jumps import summary
from workbench.calibrate.stage import CalibrationResult
from workbench.figures import png_bytes
from workbench.outputs import replace_directory


def _png(figure) -> bytes:
    return png_bytes(figure, tight=True)


def length_range_figure(result: CalibrationResult) -> bytes:
    """Calibrated range bars against the table's (published) ``lengthrange``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ranges = result.ranges
    builtin = result.builtin.set_index("muscle") if result.builtin is not None else None
    groups = list(dict.fromkeys(ranges.group))
    tallest = max((ranges.group == g).sum() for g in groups)
    figure, axes = plt.subplots(1, len(groups), figsize=(6.5 * len(groups), 0.11 * tallest + 1.5),
                                squeeze=False)
    axes = axes.ravel()
    for axis, group in zip(axes, groups):
        part = ranges[ranges.group == group]
        axis.set_title(f"{group} muscles", fontsize=9)
        y = np.arange(len(part))[::-1]
        axis.barh(y, part.max_length_m - part.min_length_m, left=part.min_length_m, height=0.6,
                  color="tab:red", alpha=0.6, label="calibrated")
        axis.errorbar((part.table_min_m + part.table_max_m) / 2, y,
                      xerr=(part.table_max_m - part.table_min_m) / 2, fmt="none", ecolor="black",
                      capsize=2, lw=0.8, label="table (published) lengthrange")
        if builtin is not None:
            known = part[part.muscle.isin(builtin.index)]
            yk = y[part.muscle.isin(builtin.index).to_numpy()]
            axis.plot(builtin.loc[known.muscle, "min_length_m"], yk, "b|", ms=6, label="mj_setLengthRange")
            axis.plot(builtin.loc[known.muscle, "max_length_m"], yk, "b|", ms=6)
        axis.set_yticks(y, part.muscle, fontsize=5)
        axis.set_xlabel("muscle-tendon length (m)")
        axis.grid(axis="x", alpha=0.3)
    axes[0].legend(loc="lower right", fontsize=7)
    figure.suptitle("Muscle length ranges")
    return _png(figure)


def moment_arm_figure(curves: pd.DataFrame, joint: str) -> bytes:
    """Moment arms of every muscle crossing one joint, over the joint's range."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mine = curves[curves.joint == joint]
    muscles = list(dict.fromkeys(mine.muscle))
    figure, axis = plt.subplots(figsize=(7, 4))
    colours = plt.cm.tab20(np.linspace(0, 1, max(len(muscles), 2)))
    for colour, muscle in zip(colours, muscles):
        curve = mine[mine.muscle == muscle]
        axis.plot(curve.angle, curve.moment_arm_m * 100, color=colour, lw=1, label=muscle)
    axis.axhline(0, color="grey", lw=0.5)
    axis.set_xlabel(f"{joint} (rad or m)")
    axis.set_ylabel("moment arm (cm)")
    axis.set_title(f"Moment arms about {joint} (other joints at the reference pose)", fontsize=9)
    axis.legend(fontsize=5, ncol=1 + len(muscles) // 18, loc="center left", bbox_to_anchor=(1.01, 0.5))
    axis.grid(alpha=0.3)
    return _png(figure)


def comparison_table(result: CalibrationResult) -> pd.DataFrame:
    """Per muscle: calibrated, table (published) and mj_setLengthRange ranges, m."""
    builtin = result.builtin.rename(columns={"min_length_m": "builtin_min_m",
                                             "max_length_m": "builtin_max_m",
                                             "seconds": "builtin_seconds", "error": "builtin_error"})
    columns = ["muscle", "min_length_m", "max_length_m", "table_min_m", "table_max_m"]
    return result.ranges[columns].merge(builtin, on="muscle", how="inner")


def _html(result: CalibrationResult, figures: bool) -> str:
    ranges = result.ranges
    ok = ranges[ranges.status == "ok"]
    low_diff = (ok.min_length_m - ok.table_min_m).abs()
    high_diff = (ok.max_length_m - ok.table_max_m).abs()
    worst = ok.assign(diff=np.maximum(low_diff, high_diff)).nlargest(10, "diff")
    parts = ["<html><head><meta charset='utf-8'><title>Muscle calibration</title></head><body>",
             "<h1>Muscle length-range calibration</h1>",
             f"<p>{len(ranges)} muscles; {result.ranges.samples.iloc[0]} sampled poses; "
             f"{result.evaluations} model evaluations; "
             + ", ".join(f"{k} {v:.1f} s" for k, v in result.seconds.items()) + ".</p>"]
    if result.problems:
        parts.append("<h2>Problems</h2><ul>" + "".join(f"<li>{html.escape(p)}</li>"
                                                       for p in result.problems) + "</ul>")
    if result.jumps is not None:
        parts.append(f"<h2>Muscle-length jumps within the joint limits</h2><p>{len(result.jumps)} "
                     f"jumps in {result.jumps.muscle.nunique()} muscles (every one in "
                     "<code>path_jumps.csv</code>, with the poses on both sides). At a jump the "
                     "moment arm is meaningless and the muscle force steps.</p>")
        parts.append(summary(result.jumps).to_html(index=False, float_format="%.4f"))
    parts.append("<h2>Largest differences from the table (published) ranges</h2>")
    parts.append(worst[["muscle", "min_length_m", "table_min_m", "max_length_m", "table_max_m",
                        "diff", "joints"]].to_html(index=False, float_format="%.4f"))
    if result.builtin is not None:
        failed = result.builtin[result.builtin.error != ""]
        parts.append(f"<h2>Calibrated, published and MuJoCo's mj_setLengthRange</h2><p>"
                     f"mj_setLengthRange failed on {len(failed)} of {len(result.builtin)} muscles; "
                     f"{result.builtin.seconds.mean():.2f} s per muscle on average, against "
                     f"{sum(result.seconds[k] for k in ('sampling', 'refinement')):.1f} s for all "
                     "muscles here.</p>")
        parts.append(comparison_table(result).to_html(index=False, float_format="%.4f"))
    if figures:
        parts.append("<h2>Length ranges</h2><img src='figures/length_ranges.png' width='100%'>")
        parts.append("<h2>Moment arms</h2><p>Moment arm = -dL/dq: positive when the muscle "
                     "shortens as the joint position grows.</p>" + "".join(
                         f"<img src='figures/moment_arms/{html.escape(joint)}.png'>"
                         for joint in dict.fromkeys(result.moment_arms.joint)))
    parts.append("<h2>All muscles</h2>" + ranges.to_html(index=False, float_format="%.5f"))
    return "\n".join(parts) + "</body></html>\n"


def output_files(result: CalibrationResult, out: Path, figures: bool = True) -> dict[Path, bytes | str]:
    """Every file of a calibration run under ``out``, prepared in memory."""
    files: dict[Path, bytes | str] = {
        out / "length_ranges.csv": result.ranges.to_csv(index=False),
        out / "moment_arms.csv": result.moment_arms.to_csv(index=False, float_format="%.6g"),
        out / "report.html": _html(result, figures),
    }
    if result.jumps is not None:
        files[out / "path_jumps.csv"] = result.jumps.to_csv(index=False, float_format="%.10g")
    if result.builtin is not None:
        files[out / "builtin_comparison.csv"] = comparison_table(result).to_csv(index=False)
    if figures:
        files[out / "figures" / "length_ranges.png"] = length_range_figure(result)
        for joint in dict.fromkeys(result.moment_arms.joint):
            files[out / "figures" / "moment_arms" / f"{joint}.png"] = \
                moment_arm_figure(result.moment_arms, joint)
    return files


def write_outputs(result: CalibrationResult, out: Path | str, figures: bool = True,
                  force: bool = False) -> list[Path]:
    files = output_files(result, Path(out), figures)
    replace_directory(Path(out), files, marker="length_ranges.csv", force=force)
    return list(files)

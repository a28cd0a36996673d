"""Stance detection on every published clip: fixed thresholds vs each clip's own (Otsu) vs the
fixed thresholds with planted toes vs force.

For each clip: duty factor per foot, the root residual force (median and 95th percentile, over
all frames and over the interior frames whose smoothing window lies inside the clip) and the
peak vertical ground force of static optimisation with the fixed thresholds alone
(--stance-height-m 0.07, --stance-speed-m-s 2.0, --no-toe-stance), with --stance-from-clip
(--no-toe-stance) and with the fixed thresholds and --toe-stance (the default). The force
method: the clip replayed in MuJoCo with contacts on (mj_forward at each frame's qpos and
qvel); a foot is in stance where MuJoCo's contact force on it exceeds 2 % of body weight. The
frames where it disagrees with each kinematic method are counted.

Run: ostrich-study stance --out reports/stance (stance_by_clip.csv)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import list_clips, load_clip
from workbench.config import option
from workbench.control.physics import OstrichPhysics
from workbench.inverse.smoothing import interior_frames
from workbench.inverse.static_optimization import static_optimization
from workbench.studies.output import Progress, StudyOutput, csv_text, quiet


@dataclass
class StanceConfig:
    clips: list[str] = option("these clips only (default: every clip of the full model)", [])
    contact_fraction: float = option("a foot is in stance by force where MuJoCo's contact force "
                                     "on it exceeds this fraction of body weight", 0.02)


def force_stance(model, clip, weight: float, fraction: float = 0.02) -> np.ndarray:
    """(frames, 2) stance of the right and left foot from MuJoCo's contact forces on the clip
    (``weight`` in N; a foot is in stance above ``fraction`` of it)."""
    physics = OstrichPhysics.from_built(model)
    stance = np.zeros((clip.frames, 2), dtype=bool)
    for frame in range(clip.frames):
        physics.data.qpos[:], physics.data.qvel[:] = clip.qpos[frame], clip.qvel[frame]
        physics.forward()
        stance[frame] = physics.feet_contact_forces() > fraction * weight
    return stance


def method_columns(label: str, result, weight: float, inside: np.ndarray,
                   by_force: np.ndarray) -> dict:
    """One stance method's columns: duty per foot, root residual force (median, 95th
    percentile; all and interior frames; BW), peak vertical ground force (BW) and the share of
    frames (%) where it disagrees with the force method."""
    duty = result.stance.mean(axis=0)
    force = np.linalg.norm(result.residuals[:, :3], axis=1)
    return {f"{label}_duty_right": duty[0], f"{label}_duty_left": duty[1],
            f"{label}_residual_median_bw": float(np.median(force) / weight),
            f"{label}_residual_p95_bw": float(np.percentile(force, 95) / weight),
            f"{label}_residual_median_bw_interior": float(np.median(force[inside]) / weight),
            f"{label}_residual_p95_bw_interior": float(np.percentile(force[inside], 95) / weight),
            f"{label}_peak_vertical_force_bw":
                float((result.contact_forces[..., 2]).sum(axis=1).max() / weight),
            f"force_vs_{label}_disagreeing_frames_pct":
                float(100 * (result.stance != by_force).any(axis=1).mean())}


def clip_row(model, name: str, weight: float, fraction: float) -> dict:
    """The table's row of one clip (module docstring)."""
    clip = load_clip(name)
    fixed = static_optimization(model, clip, toe_stance=False)
    own = static_optimization(model, clip, stance_from_clip=True, toe_stance=False)
    toes = static_optimization(model, clip, toe_stance=True)
    inside = interior_frames(clip.frames)
    by_force = force_stance(model, clip, weight, fraction)
    row = {"clip": name, "frames": clip.frames}
    for label, result in (("fixed", fixed), ("clip", own), ("toes", toes)):
        row.update(method_columns(label, result, weight, inside, by_force))
    row.update(force_duty_right=by_force[:, 0].mean(), force_duty_left=by_force[:, 1].mean())
    row["disagreeing_frames_pct"] = float(100 * (fixed.stance != own.stance).any(axis=1).mean())
    return row


def run(config: StanceConfig, progress: Progress = quiet) -> StudyOutput:
    """stance_by_clip.csv over ``config.clips`` (module docstring)."""
    model = build_model("full")
    weight = float(model.body_mass.sum() * np.linalg.norm(model.opt.gravity))
    rows = []
    for name in config.clips or list_clips(model=model):
        rows.append(clip_row(model, name, weight, config.contact_fraction))
        progress(f"{name}: done")
    table = pd.DataFrame(rows)
    lines = [table[["clip", "fixed_duty_right", "clip_duty_right", "force_duty_right",
                    "fixed_residual_median_bw", "clip_residual_median_bw",
                    "disagreeing_frames_pct", "force_vs_clip_disagreeing_frames_pct"]
                   ].round(3).to_string()]
    for label in ("fixed", "clip", "toes"):
        lines.append(f"{label}: median over clips of the residual median "
                     f"{table[f'{label}_residual_median_bw'].median():.3f} BW, of the interior "
                     f"95th percentile {table[f'{label}_residual_p95_bw_interior'].median():.3f} BW")
    return StudyOutput({"stance_by_clip.csv": csv_text(table)}, "\n".join(lines),
                       {"stance_by_clip": table})

"""Stance detection on every published clip: fixed thresholds vs each clip's own (Otsu).

For each clip: duty factor per foot and the root residual force of static optimisation with
the fixed thresholds (--stance-height-m 0.07, --stance-speed-m-s 2.0) and with
--stance-from-clip, and the frames where the two disagree.

Run: python scripts/stance_by_clip.py --out reports/stance/stance_by_clip.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    from workbench.build import build_model
    from workbench.control.static_optimization import static_optimization
    from workbench.mocap.clips import list_clips, load_clip
    from workbench.outputs import write_files_atomically

    model = build_model("full")
    weight = float(model.body_mass.sum() * np.linalg.norm(model.opt.gravity))
    rows = []
    for name in list_clips():
        clip = load_clip(name)
        fixed = static_optimization(model, clip)
        own = static_optimization(model, clip, stance_from_clip=True)
        row = {"clip": name, "frames": clip.frames}
        for label, result in (("fixed", fixed), ("clip", own)):
            duty = result.stance.mean(axis=0)
            force = np.linalg.norm(result.residuals[:, :3], axis=1)
            row.update({f"{label}_duty_right": duty[0], f"{label}_duty_left": duty[1],
                        f"{label}_residual_median_bw": float(np.median(force) / weight),
                        f"{label}_residual_p95_bw": float(np.percentile(force, 95) / weight)})
        row["disagreeing_frames_pct"] = float(100 * (fixed.stance != own.stance).any(axis=1).mean())
        rows.append(row)
    table = pd.DataFrame(rows)
    write_files_atomically({args.out: table.to_csv(index=False, float_format="%.4g")})
    print(table[["clip", "fixed_duty_right", "clip_duty_right", "fixed_residual_median_bw",
                 "clip_residual_median_bw", "disagreeing_frames_pct"]].round(3).to_string())
    print(f"median over clips: residual {table.fixed_residual_median_bw.median():.3f} BW fixed, "
          f"{table.clip_residual_median_bw.median():.3f} BW from the clip")


if __name__ == "__main__":
    main()

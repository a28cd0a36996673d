"""Inverse kinematics on synthetic markers of held-out clips: leg-joint and marker errors.

Markers of five clips that the committed BLSTM filler never saw in training (0005, 0006, 0035,
0048, 0061) by forward kinematics; conditions: exact; 5 mm noise; 5 mm noise with 20 % of the
samples hidden in ~0.1 s runs, the gaps bridged by the fit alone (cubic first guess) or filled
by the BLSTM (reports/mocap_fill; its samples kept at its held-out RMS error). Four seeds of
occlusions and noise; the table gives their mean, ik_errors_by_seed.csv each. All five clips in
one batch per condition, one shared set of marker offsets; the smoothness prior's per-joint
accelerations (specs/joint_accelerations.csv) and the legs' pose prior
(specs/leg_pose_prior.csv) come from the 28 clips the filler trained on.

Run: python scripts/ik_evaluation.py --out reports/mocap_ik [--fill FILLER_FOLDER]
Choosing between fillers or IK settings is done on other clips (the held-out 0068 and 0082 that
this evaluation does not use): ``--clips 0068 0082 --out FOLDER``.
"""

from __future__ import annotations

import argparse
import io
import time
from pathlib import Path

import numpy as np
import pandas as pd

CLIPS = ("0005", "0006", "0035", "0048", "0061")
SEEDS = (0, 10, 20, 30)
"""Occlusion and noise seeds (clip k uses seed + k); the table averages over them."""
ROOT = Path(__file__).resolve().parents[1]


def _rms_deg(errors: np.ndarray) -> float:
    return float(np.degrees(np.sqrt((errors ** 2).mean())))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--fill", type=Path, default=ROOT / "reports" / "mocap_fill",
                        help="the trained filler folder (default: the committed one)")
    parser.add_argument("--clips", nargs="+", default=list(CLIPS),
                        help="clips whose synthetic markers are fitted (default: the five)")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.build import build_model
    from workbench.clips import load_clip
    from workbench.mocap.from_markers import MarkersToClips, filler_for_ik
    from workbench.mocap.ik import default_ik_config, solve_ik
    from workbench.mocap.markers import load_markers, synthetic_markers
    from workbench.outputs import replace_directory

    model, markers = build_model("full"), load_markers()
    truth = [load_clip(n).qpos for n in args.clips]
    filler, blstm = filler_for_ik(MarkersToClips(fill=str(args.fill)), markers)
    prior = default_ik_config()  # accelerations and leg pose prior from the 28 training clips
    conditions = {"exact": (0.0, 0.0, prior, None), "noise 5 mm": (0.0, 0.005, prior, None),
                  "20 % missing, bridged": (0.2, 0.005, prior, None),
                  "20 % missing, BLSTM": (0.2, 0.005, blstm, filler)}
    legs = [j for j in range(model.njnt) if model.joint(j).name[:2] in ("r_", "l_")]
    rows = []
    for seed in SEEDS:
        for name, (missing, noise, config, gap_filler) in conditions.items():
            observed = [synthetic_markers(model, q, markers, missing, noise, seed=seed + k)[0]
                        for k, q in enumerate(truth)]
            start = time.perf_counter()
            result = solve_ik(model, observed, markers, config, gap_filler=gap_filler)
            row = {"condition": name, "seed": seed, "seconds": time.perf_counter() - start,
                   "marker_rmse_mm": 1000 * float(np.mean(result.marker_rmse_m))}
            errors = np.concatenate([f - t for f, t in zip(result.qpos, truth)])
            row["leg_rmse_deg"] = _rms_deg(errors[:, model.jnt_qposadr[legs]])
            for joint in legs:
                column = errors[:, model.jnt_qposadr[joint]]
                row[f"{model.joint(joint).name}_deg"] = _rms_deg(column)
            rows.append(row)
    by_seed = pd.DataFrame(rows)
    table = by_seed.drop(columns="seed").groupby("condition", sort=False).mean().reset_index()
    figure, axis = plt.subplots(figsize=(11, 4))
    joints = [c for c in table.columns if c.startswith(("r_", "l_"))]
    per_joint = table.set_index("condition")[joints]
    per_joint.columns = [c[:-4] for c in per_joint.columns]
    per_joint.T.plot.bar(ax=axis, width=0.8)
    axis.axhline(3.0, color="k", lw=0.8, ls="--", label="goal 3 deg")
    axis.set_ylabel("RMS error (deg)")
    axis.set_title(f"Leg joints from synthetic markers of clips {', '.join(args.clips)}")
    axis.legend(fontsize=8)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100)
    replace_directory(args.out, {
        args.out / "ik_errors.csv": table.to_csv(index=False, float_format="%.4g"),
        args.out / "ik_errors_by_seed.csv": by_seed.to_csv(index=False, float_format="%.4g"),
        args.out / "ik_errors.png": buffer.getvalue()}, "ik_errors.csv")
    print(by_seed[["condition", "seed", "marker_rmse_mm", "leg_rmse_deg"]].to_string(index=False))
    print(table[["condition", "seconds", "marker_rmse_mm", "leg_rmse_deg"]].to_string(index=False))


if __name__ == "__main__":
    main()

"""Inverse kinematics on synthetic markers of held-out clips: leg-joint and marker errors.

Markers of five clips that the committed BLSTM filler never saw in training (0005, 0006, 0035,
0048, 0061) by forward kinematics; conditions: exact; 5 mm noise; 5 mm noise with 20 % of the
samples hidden in ~0.1 s runs, the gaps bridged by the fit alone (cubic first guess) or filled
by the BLSTM (models/mocap_fill, evaluated in reports/mocap_fill; its samples kept at its held-
out RMS error). Four seeds of occlusions and noise; the table gives their mean,
ik_errors_by_seed.csv each. All five clips in one batch per condition, one shared set of marker
offsets; the smoothness prior's per-joint accelerations (specs/joint_accelerations.csv) and the
legs' pose prior (specs/leg_pose_prior.csv) come from the 28 clips the filler trained on.

Run: ostrich-study ik-evaluation --out reports/mocap_ik [--fill FILLER_FOLDER]
Choosing between fillers or IK settings is done on other clips (the held-out 0068 and 0082 that
this evaluation does not use): ``--clips 0068 0082 --out FOLDER``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.build.source import PROJECT_ROOT
from workbench.clips import load_clip
from workbench.config import option, path_field
from workbench.figures import png_bytes
from workbench.mocap.from_markers import MarkersToClips, filler_for_ik
from workbench.mocap.ik import default_ik_config, solve_ik
from workbench.mocap.markers import load_markers, synthetic_markers
from workbench.studies.output import Progress, StudyOutput, csv_text, quiet

CLIPS = ["0005", "0006", "0035", "0048", "0061"]
SEEDS = [0, 10, 20, 30]
"""Occlusion and noise seeds (clip k uses seed + k); the table averages over them."""
FILLER = PROJECT_ROOT / "models" / "mocap_fill"
"""The committed BLSTM gap filler (``ostrich-mocap train-filler``; reports/mocap_fill)."""


@dataclass
class IkEvaluationConfig:
    fill: Path = path_field("the trained filler folder (default: the committed one, "
                            "models/mocap_fill)", FILLER)
    clips: list[str] = option("clips whose synthetic markers are fitted (default: the five "
                              "held-out clips 0005 0006 0035 0048 0061)", CLIPS)
    seeds: list[int] = option("occlusion and noise seeds (default: 0 10 20 30)", SEEDS)


def _rms_deg(errors: np.ndarray) -> float:
    return float(np.degrees(np.sqrt((errors ** 2).mean())))


def conditions(fill: Path, markers) -> dict:
    """Per condition: the share of samples hidden, the noise (m), the IK config and the gap
    filler (module docstring)."""
    filler, blstm = filler_for_ik(MarkersToClips(fill=str(fill)), markers)
    prior = default_ik_config()  # accelerations and leg pose prior from the 28 training clips
    return {"exact": (0.0, 0.0, prior, None), "noise 5 mm": (0.0, 0.005, prior, None),
            "20 % missing, bridged": (0.2, 0.005, prior, None),
            "20 % missing, BLSTM": (0.2, 0.005, blstm, filler)}


def condition_row(model, truth, markers, name: str, condition, seed: int) -> dict:
    """One condition and seed: IK time, marker RMSE (mm), the leg joints' RMS errors (deg)."""
    missing, noise, config, gap_filler = condition
    legs = [j for j in range(model.njnt) if model.joint(j).name[:2] in ("r_", "l_")]
    observed = [synthetic_markers(model, q, markers, missing, noise, seed=seed + k)[0]
                for k, q in enumerate(truth)]
    start = time.perf_counter()
    result = solve_ik(model, observed, markers, config, gap_filler=gap_filler)
    row = {"condition": name, "seed": seed, "seconds": time.perf_counter() - start,
           "marker_rmse_mm": 1000 * float(np.mean(result.marker_rmse_m))}
    errors = np.concatenate([f - t for f, t in zip(result.qpos, truth)])
    row["leg_rmse_deg"] = _rms_deg(errors[:, model.jnt_qposadr[legs]])
    for joint in legs:
        row[f"{model.joint(joint).name}_deg"] = _rms_deg(errors[:, model.jnt_qposadr[joint]])
    return row


def figure_png(table: pd.DataFrame, clips) -> bytes:
    """Each leg joint's RMS error per condition, against the 3-degree goal."""
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(11, 4))
    joints = [c for c in table.columns if c.startswith(("r_", "l_"))]
    per_joint = table.set_index("condition")[joints]
    per_joint.columns = [c[:-4] for c in per_joint.columns]
    per_joint.T.plot.bar(ax=axis, width=0.8)
    axis.axhline(3.0, color="k", lw=0.8, ls="--", label="goal 3 deg")
    axis.set_ylabel("RMS error (deg)")
    axis.set_title(f"Leg joints from synthetic markers of clips {', '.join(clips)}")
    axis.legend(fontsize=8)
    figure.tight_layout()
    return png_bytes(figure, dpi=100)


def run(config: IkEvaluationConfig, progress: Progress = quiet) -> StudyOutput:
    """ik_errors.csv (mean over seeds), ik_errors_by_seed.csv and ik_errors.png."""
    model, markers = build_model("full"), load_markers()
    truth = [load_clip(n).qpos for n in config.clips]
    rows = []
    for seed in config.seeds:
        for name, condition in conditions(config.fill, markers).items():
            rows.append(condition_row(model, truth, markers, name, condition, seed))
            progress(f"seed {seed}, {name}: leg RMSE {rows[-1]['leg_rmse_deg']:.2f} deg")
    by_seed = pd.DataFrame(rows)
    table = by_seed.drop(columns="seed").groupby("condition", sort=False).mean().reset_index()
    summary = table[["condition", "seconds", "marker_rmse_mm", "leg_rmse_deg"]].to_string(index=False)
    return StudyOutput({"ik_errors.csv": csv_text(table), "ik_errors_by_seed.csv": csv_text(by_seed),
                        "ik_errors.png": figure_png(table, config.clips)}, summary,
                       {"ik_errors": table, "ik_errors_by_seed": by_seed})

"""Rankin et al.'s (2016) walk and run retargeted onto our ostrich, and the report.

Virtual markers (reference_data/rankin2016/virtual_markers.csv, written by
ostrich-study rankin-placements) are moved by Ostrich_Walk.mot and Ostrich_Run.mot on
Rankin's OpenSim model and located by OpenSim (``ostrich-mocap virtual-markers``); the
batched IK of ``ostrich-mocap ik`` fits our ostrich to both (one set of offsets). Writes the
clips ``rankin2016_walk`` and ``rankin2016_run`` into --clips-out (never over a file; none
without it) and, into --out, ``report.csv`` (marker RMSE, speed and duty factor, ours against Rankin's),
``joint_angles.csv`` and ``joint_angles.png`` (our hinges against Rankin's coordinates where
they correspond; sign and offset aligned, since the two models' zero poses differ).

Run: ostrich-study rankin-retarget --out reports/retarget_rankin2016 [--clips-out clips/ostrich]
(``--variant flexion-first --out reports/hip_flexion_first/retarget``: the clips
``rankin2016_walk_flexion_first`` and ``rankin2016_run_flexion_first`` of that variant)
"""

from __future__ import annotations

import dataclasses
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import clip_bytes
from workbench.config import option, path_field
from workbench.figures import png_bytes
from workbench.gait import contact_from_kinematics
from workbench.inverse.foot_contact import ground_frame
from workbench.inverse.frame_balance import clip_stance_thresholds
from workbench.mocap.from_markers import MarkersToClips, markers_to_clips
from workbench.mocap.ik import default_ik_config
from workbench.mocap.marker_files import marker_csv_text
from workbench.mocap.markers import load_markers
from workbench.mocap.virtual_markers import osim_virtual_markers
from workbench.osim_files import read_mot
from workbench.studies.output import StudyOutput, csv_text
from workbench.studies.rankin import DATA


@dataclass
class RankinRetargetConfig:
    variant: str = option("our model variant to fit (its clips are named rankin2016_GAIT_VARIANT "
                          "unless it is full)", "full")
    clips_out: Path | None = path_field("folder for the two clips (none written without it; an "
                                        "existing clip is never replaced)")


GAITS = {"walk": "Ostrich_Walk", "run": "Ostrich_Run"}
PAIRS = {"hip": ("R_hip_extension", "r_hip_y"), "knee": ("R_knee_angle", "r_knee_y"),
         "ankle": ("R_ankle_angle", "r_ankle_y"), "mtp": ("R_mtp_angle", "r_mtp_y")}
FEET = ("r_pes", "l_pes")


def _duty_from_force(gait: str) -> list[float]:

    forces = read_mot(DATA / f"{GAITS[gait]}_GRF.mot", angles=False)
    return [float((forces[f"{prefix}ground_force_vy"] > 20.0).mean()) for prefix in ("", "1_")]


def _duty_from_kinematics(model, clip) -> list[float]:

    heights, speeds = clip_stance_thresholds(model, clip.qpos, FEET, clip.timestep_s)
    feet = [clip.body_names.index(f) for f in FEET]
    position = clip.xipos[:, feet]
    height = position @ ground_frame(model)[0]
    speed = np.linalg.norm(np.gradient(position, clip.timestep_s, axis=0), axis=2)
    return [float(contact_from_kinematics(height[:, k], speed[:, k], heights[k], speeds[k]).mean())
            for k in range(2)]


def _speed(xy: np.ndarray, seconds: float) -> float:
    return float(np.linalg.norm(xy[-1] - xy[0]) / seconds)


def _angles(model, clip, gait: str) -> pd.DataFrame:
    """Our hinge and Rankin's coordinate (deg) at the clip's times."""

    motion = read_mot(DATA / f"{GAITS[gait]}.mot", {"pelvis_tx", "pelvis_ty", "pelvis_tz"})
    time = motion.time_s.iloc[0] + clip.timestep_s * np.arange(clip.frames)
    columns = {"gait": gait, "time_s": time}
    for joint, (theirs, ours) in PAIRS.items():
        columns[f"rankin_{joint}_deg"] = np.degrees(np.interp(time, motion.time_s, motion[theirs]))
        columns[f"ours_{joint}_deg"] = np.degrees(clip.qpos[:, model.joint(ours).qposadr[0]])
    return pd.DataFrame(columns)


def _agreement(angles: pd.DataFrame, joint: str) -> tuple[float, float, float, float]:
    """Pearson r, the sign and offset (deg) that best map ours onto Rankin's, and the RMS
    difference after that mapping (deg)."""
    theirs, ours = angles[f"rankin_{joint}_deg"], angles[f"ours_{joint}_deg"]
    r = float(np.corrcoef(theirs, ours)[0, 1])
    sign = 1.0 if r >= 0 else -1.0
    offset = float((theirs - sign * ours).mean())
    return r, sign, offset, float(np.sqrt(((theirs - sign * ours - offset) ** 2).mean()))


def figure_png(angles: pd.DataFrame) -> bytes:
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(PAIRS), 2, figsize=(11, 10), sharex="col")
    for column, gait in enumerate(GAITS):
        part = angles[angles.gait == gait]
        for row, joint in enumerate(PAIRS):
            r, sign, offset, rms = _agreement(part, joint)
            axis = axes[row, column]
            axis.plot(part.time_s, part[f"rankin_{joint}_deg"], "k", label="Rankin (OpenSim)")
            axis.plot(part.time_s, sign * part[f"ours_{joint}_deg"] + offset, "C1",
                      label=f"ours ({'+' if sign > 0 else '-'}{PAIRS[joint][1]} {offset:+.0f} deg)")
            axis.set_title(f"{gait} {joint}: r = {r:.2f}, RMS {rms:.1f} deg", fontsize=9)
            axis.set_ylabel("deg")
            axis.legend(fontsize=7)
        axes[-1, column].set_xlabel("time (s)")
    figure.tight_layout()
    return png_bytes(figure, dpi=100)


def markers_files(folder: Path, placements=None, gaits: dict = GAITS) -> list[Path]:
    """Marker CSVs in ``folder`` of the virtual markers (``placements``; None:
    ``virtual_markers.csv``) moved by each of ``gaits``' motions on Rankin's model."""

    if placements is None:
        placements = load_markers(DATA / "virtual_markers.csv")
    paths = []
    for gait, stem in gaits.items():
        data, _ = osim_virtual_markers(DATA / "Rankin2016_Ostrich.osim", DATA / f"{stem}.mot",
                                       placements)
        paths.append(folder / f"rankin2016_{gait}.csv")
        paths[-1].write_text(marker_csv_text(data))
    return paths


def retarget_setup():
    """The IK setup of the retarget: the defaults without the leg pose prior (learnt from the
    OstrichRL bird's clips; Rankin's is another bird)."""

    return MarkersToClips(ik=dataclasses.replace(default_ik_config(), pose_prior=None))


def gait_row(model, gait: str, stem: str, clip, fit) -> dict:
    """One gait's row of report.csv: the fit, speed and duty factor, ours against Rankin's."""
    motion = read_mot(DATA / f"{stem}.mot", {"pelvis_tx", "pelvis_ty", "pelvis_tz"})
    root = [model.joint(j).qposadr[0] for j in ("root_x", "root_y")]
    ours, theirs = _duty_from_kinematics(model, clip), _duty_from_force(gait)
    seconds = float(motion.time_s.iloc[-1] - motion.time_s.iloc[0])
    return {"clip": clip.name, "frames": clip.frames,
            "marker_rmse_mm": fit.marker_rmse_m * 1000, "scale": fit.scale,
            "ground_shift_m": fit.ground_shift_m,
            "speed_m_s": _speed(clip.qpos[:, root], clip.duration_s),
            "rankin_speed_m_s": _speed(motion[["pelvis_tx", "pelvis_tz"]].to_numpy(), seconds),
            "duty_right": ours[0], "duty_left": ours[1],
            "rankin_duty_force_plate_0": theirs[0], "rankin_duty_force_plate_1": theirs[1]}


def run(config: RankinRetargetConfig) -> StudyOutput:
    """report.csv, joint_angles.csv and .png, agreement.csv, and the clips (module docstring)."""
    suffix = "" if config.variant == "full" else f"_{config.variant.replace('-', '_')}"
    model = build_model(config.variant)
    with tempfile.TemporaryDirectory() as folder:
        result = markers_to_clips(model, markers_files(Path(folder)), load_markers(),
                                  retarget_setup())
    rows, angles = [], []
    for (gait, stem), clip, fit in zip(GAITS.items(), result.clips, result.report.itertuples()):
        rows.append(gait_row(model, gait, stem, clip, fit))
        angles.append(_angles(model, clip, gait))
    angles = pd.concat(angles)
    agreement = pd.DataFrame([{"gait": g, "joint": j, **dict(zip(
        ("r", "sign", "offset_deg", "rms_deg"), _agreement(angles[angles.gait == g], j)))}
        for g in GAITS for j in PAIRS])
    report = pd.DataFrame(rows)
    clips = {} if config.clips_out is None else {
        Path(config.clips_out) / f"rankin2016_{g}{suffix}.npz": clip_bytes(c)
        for g, c in zip(GAITS, result.clips)}
    files = {"report.csv": csv_text(report), "joint_angles.csv": csv_text(angles),
             "agreement.csv": csv_text(agreement), "joint_angles.png": figure_png(angles)}
    summary = "\n".join(t.to_string(index=False, float_format=lambda v: f"{v:.3g}")
                        for t in (report, agreement))
    return StudyOutput(files, summary, {"report": report, "agreement": agreement}, clips)

"""How far the retargeted Rankin run sits from Rankin's own pose, segment by segment, and whether
our hip can take Rankin's pose at all.

Our femur, tibiotarsus and tarsometatarsus frames are Rankin's with the axes renamed (their
muscle attachments agree within 0.1 mm), and our trunk frame is Rankin's pelvis frame moved
rigidly (``rankin.pelvis_transform``: 28 attachments within 0.05 mm; a pure pitch of
28.65 degrees). So, frame by frame of ``rankin2016_run`` (ours, retargeted) against
``Rankin2016_Ostrich/rankin2016_run`` (Rankin's model and motion), this writes:

* each segment's world orientation difference (degrees) and each joint centre's distance (m);
* Rankin's femur-in-pelvis orientation expressed in our hip's hinges (``r_hip_x``, ``_y``,
  ``_z``, in that order, fitted by least squares from the retargeted angles), against our
  joint limits.

The committed retarget's trunk markers are ours mapped into Rankin's pelvis frame through the
attachment fit (``ostrich-study rankin-placements``, since 2026-12-20); before, they ignored
the frames' 28.65-degree pitch and the retargeted trunk sat 20.8 degrees from Rankin's pelvis.

Run: ostrich-study rankin-pose-check --out reports/retarget_rankin2016 (pose_check.csv)
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import load_clip
from workbench.kinematics import Y_UP_TO_Z_UP
from workbench.mocap.from_markers import markers_to_clips
from workbench.mocap.markers import load_markers
from workbench.studies.output import StudyOutput, csv_text
from workbench.studies.rankin import (
    CLIPS,
    RENAMED,
    pelvis_transform,
    rankin_model,
    turn_deg,
    with_rankin_hip,
)
from workbench.studies.rankin_retarget import GAITS, markers_files, retarget_setup


@dataclass
class RankinPoseCheckConfig:
    """No options: the run and both models are fixed (module docstring)."""


SEGMENTS = (("ostrich", "pelvis"), ("r_femur", "R_femur"), ("r_tibiotarsus", "R_tibiotarsus"),
            ("r_tarsometatarsus", "R_tarsometatarsus"))
HIPS = ("r_hip_x", "r_hip_y", "r_hip_z")


def segment_rows(ours, rankin, our_qpos, their_qpos, pelvis_to_trunk) -> list[dict]:
    """Per frame: world orientation differences (deg) and joint-centre distances (m)."""

    mine, theirs = mujoco.MjData(ours), mujoco.MjData(rankin)
    rows = []
    for frame, (q_ours, q_theirs) in enumerate(zip(our_qpos, their_qpos)):
        mine.qpos[:], theirs.qpos[:] = q_ours, q_theirs
        mujoco.mj_kinematics(ours, mine)
        mujoco.mj_kinematics(rankin, theirs)
        row = {"frame": frame}
        for our_body, their_body in SEGMENTS:
            frame_map = pelvis_to_trunk if their_body == "pelvis" else RENAMED
            wanted = Y_UP_TO_Z_UP @ theirs.xmat[rankin.body(their_body).id].reshape(3, 3) \
                @ frame_map.T
            row[f"{our_body}_turn_deg"] = turn_deg(
                mine.xmat[ours.body(our_body).id].reshape(3, 3), wanted)
            if their_body != "pelvis":
                row[f"{our_body}_origin_m"] = float(np.linalg.norm(
                    mine.xpos[ours.body(our_body).id]
                    - Y_UP_TO_Z_UP @ theirs.xpos[rankin.body(their_body).id]))
        rows.append(row)
    return rows


def rankin_hip_angles(ours, rankin, our_qpos, their_qpos, rotation) -> np.ndarray:
    """(frames, 3) rad: our hip hinges that put our femur in our trunk's frame as Rankin's sits
    in its pelvis's (``rankin.with_rankin_hip`` per frame, from the retargeted
    angles; limits not applied); ``rotation`` the pelvis attachment fit's."""
    columns = [ours.joint(name).qposadr[0] for name in HIPS]
    return np.array([with_rankin_hip(ours, q_ours, rankin, q_theirs, rotation)[0][columns]
                     for q_ours, q_theirs in zip(our_qpos, their_qpos)])


def retargeted_run(placements: pd.DataFrame, model=None, markers: pd.DataFrame | None = None,
                   setup=None):
    """The run retargeted onto our ostrich (``model``; None: ``full``) with ``placements`` (as
    ``rankin_retarget`` does; ``markers``, ``setup``: our markers table and the
    ``MarkersToClips``, None: the project's and ``retarget_setup()``): the clip and its marker
    RMSE (m)."""

    with tempfile.TemporaryDirectory() as folder:
        paths = markers_files(Path(folder), placements, {"run": GAITS["run"]})
        result = markers_to_clips(build_model("full") if model is None else model, paths,
                                  load_markers() if markers is None else markers,
                                  setup or retarget_setup())
    return result.clips[0], float(result.report.marker_rmse_m.iloc[0])


def run(config: RankinPoseCheckConfig | None = None) -> StudyOutput:
    """pose_check.csv (module docstring)."""
    ours, rankin = build_model("full"), rankin_model()
    rotation, _, residual = pelvis_transform()
    clip = load_clip("rankin2016_run")
    theirs = load_clip("rankin2016_run", CLIPS).qpos
    frames = min(len(clip.qpos), len(theirs))
    table = pd.DataFrame(segment_rows(ours, rankin, clip.qpos[:frames], theirs[:frames],
                                      rotation @ RENAMED))
    hips = rankin_hip_angles(ours, rankin, clip.qpos[:frames], theirs[:frames], rotation)
    for index, name in enumerate(HIPS):
        joint = ours.joint(name)
        table[f"{name}_ours_deg"] = np.degrees(clip.qpos[:frames, joint.qposadr[0]])
        table[f"{name}_as_rankin_deg"] = np.degrees(hips[:, index])
        table[f"{name}_as_rankin_within_limits"] = (
            (hips[:, index] >= joint.range[0]) & (hips[:, index] <= joint.range[1]))
    summary = (f"pelvis attachments fitted within {residual * 1000:.2f} mm, the frames "
               f"{turn_deg(np.eye(3), rotation):.2f} degrees apart\n"
               + table.median(numeric_only=True).round(3).to_string())
    return StudyOutput({"pose_check.csv": csv_text(table)}, summary, {"pose_check": table})

"""Hip muscles' moment arms on our ostrich against Rankin et al.'s (2016) OpenSim ostrich.

Both right legs at mid-stance of the same run: Rankin's run on Rankin's model (its clip
``Rankin2016_Ostrich/rankin2016_run``) and the same run retargeted onto ours
(``rankin2016_run``); mid-stance is the middle frame of those in which the right foot is in its
lowest 30 % of heights. Two axes through the hip, defined from each model's own bones so that
the two models' frames need not agree (both are right-handed):

* ``long_axis``: the femur's, from the hip's centre to the knee's;
* ``lateral``: the pelvis's axis pointing to the bird's left (ours: the trunk frame's y; Rankin's,
  an OpenSim model whose z points right: its pelvis frame's -z).

A moment arm is -dL/dtheta (m), L the muscle-tendon length and theta the femur's turn about the
axis (right-handed) with the hip's three hinges moving together to make it; a positive one
means the muscle's tension turns the femur positively about that axis. Also written: the
published OstrichRL wrapping (``--variant published`` of our tables), and ours with the femur
turned, relative to the trunk, as Rankin's is relative to its pelvis (``ours_rankin_pose``).
The two models' hip paths are the same points: the femur's attachments are Rankin's with the
axes renamed (OpenSim's y up becomes z up), the pelvis's are Rankin's moved rigidly (the fit's
residual is printed), so that column says how much of a difference is the pose.

Run: ostrich-study hip-moment-arms --out reports/residuals (hip_moment_arms.csv)
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import load_clip
from workbench.config import option
from workbench.studies.output import StudyOutput, csv_text
from workbench.studies.rankin import CLIPS, pelvis_transform, rankin_model, with_rankin_hip

MUSCLES = ("ic", "ila", "ilp", "amb1", "amb2", "ilfba", "ilfbp", "ife", "itca", "itcp", "itcr",
           "itm", "ifi", "fclp", "fcm", "pifml", "om", "isf", "cfp")
"""The hip muscles both models share (ours lower case, Rankin's mostly upper case)."""
MODELS = {"ours": ("r_hip_x", "r_hip_y", "r_hip_z", "r_femur", "r_tibiotarsus", "r_pes"),
          "rankin": ("R_hip_extension", "R_hip_abduction", "R_hip_rotation", "R_femur",
                     "R_tibiotarsus", "R_pes")}


@dataclass
class HipMomentArmsConfig:
    clip: str = option("the run (a clip of ours and of Rankin's model)", "rankin2016_run")
    stance_fraction: float = option("mid-stance: the middle of the frames in which the right "
                                    "foot is in this lowest fraction of its heights", 0.3)


def mid_stance(model, qpos: np.ndarray, foot: str, fraction: float = 0.3) -> np.ndarray:
    """The middle of the frames in which ``foot`` is in its lowest ``fraction`` of heights."""
    data, heights = mujoco.MjData(model), []
    for values in qpos:
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        heights.append(data.xpos[model.body(foot).id][2 if model.opt.gravity[2] else 1])
    heights = np.array(heights)
    low = np.flatnonzero(heights <= np.percentile(heights, 100 * fraction))
    return qpos[low[len(low) // 2]]


def axis_moment_arms(model, qpos, names, hips, axis) -> dict[str, float]:
    """Moment arm (m) of each actuator in ``names`` about the world ``axis`` (unit) through
    the hip, the hip's hinges ``hips`` turning the femur about it."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    axes = np.array([data.xaxis[model.joint(j).id] for j in hips]).T
    rates = np.linalg.solve(axes, axis)  # hinge rates turning the femur at 1 rad/s about axis
    step, lengths = 1e-5, []
    for sign in (1.0, -1.0):
        moved = qpos.copy()
        for joint, rate in zip(hips, rates):
            moved[model.joint(joint).qposadr[0]] += sign * step * rate
        data.qpos[:] = moved
        mujoco.mj_forward(model, data)
        lengths.append(np.array([data.actuator_length[model.actuator(n).id] for n in names]))
    return dict(zip(names, -(lengths[0] - lengths[1]) / (2 * step)))


def model_arms(model, qpos, names, joints, left_axis) -> dict[str, dict[str, float]]:
    """Per axis (long_axis, lateral), the moment arms at ``qpos`` (see the module docstring)."""
    hip_x, hip_y, hip_z, femur, shank, _ = joints
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    along = data.xpos[model.body(shank).id] - data.xpos[model.body(femur).id]
    axes = {"long_axis": along / np.linalg.norm(along), "lateral": left_axis(data)}
    return {label: axis_moment_arms(model, qpos, names, (hip_x, hip_y, hip_z), axis)
            for label, axis in axes.items()}


def run(config: HipMomentArmsConfig) -> StudyOutput:
    """hip_moment_arms.csv: per muscle and axis, the moment arms (mm) of our ostrich, ours at
    Rankin's femur pose, the published model and Rankin's (module docstring)."""
    rankin = rankin_model()
    by_lower = {rankin.actuator(a).name.lower(): rankin.actuator(a).name
                for a in range(rankin.nu)}
    ours, published = build_model("full"), build_model("published")
    pose = mid_stance(ours, load_clip(config.clip).qpos, MODELS["ours"][5],
                      config.stance_fraction)
    their_pose = mid_stance(rankin, load_clip(config.clip, CLIPS).qpos, MODELS["rankin"][5],
                            config.stance_fraction)
    trunk = int(ours.jnt_bodyid[0])
    pelvis = rankin.body("pelvis").id
    ours_names = [f"r_{n}" for n in MUSCLES]
    rotation, _, residual = pelvis_transform()
    matched, turn = with_rankin_hip(ours, pose, rankin, their_pose, rotation)
    def left(d):
        return d.xmat[trunk].reshape(3, 3)[:, 1]

    results = {
        "ours": model_arms(ours, pose, ours_names, MODELS["ours"], left),
        "ours_rankin_pose": model_arms(ours, matched, ours_names, MODELS["ours"], left),
        "published": model_arms(published, pose, ours_names, MODELS["ours"], left),
        "rankin": model_arms(rankin, their_pose, [by_lower[f"r_{n}"] for n in MUSCLES],
                             MODELS["rankin"], lambda d: -d.xmat[pelvis].reshape(3, 3)[:, 2])}
    rows = []
    for k, muscle in enumerate(MUSCLES):
        row = {"muscle": muscle.upper()}
        for axis in ("long_axis", "lateral"):
            for label, arms in results.items():
                row[f"{axis}_{label}_mm"] = 1000 * list(arms[axis].values())[k]
        rows.append(row)
    table = pd.DataFrame(rows)
    summary = (f"pelvis attachments: Rankin's moved rigidly to ours within {1000 * residual:.2f} "
               f"mm; at mid-stance our femur is turned {turn:.1f} degrees from Rankin's, relative "
               f"to the pelvis\n{table.round(1).to_string(index=False)}")
    return StudyOutput({"hip_moment_arms.csv": csv_text(table, "%.1f")}, summary,
                       {"hip_moment_arms": table})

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

Run: python scripts/hip_moment_arms.py --out reports/residuals/hip_moment_arms.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
MUSCLES = ("ic", "ila", "ilp", "amb1", "amb2", "ilfba", "ilfbp", "ife", "itca", "itcp", "itcr",
           "itm", "ifi", "fclp", "fcm", "pifml", "om", "isf", "cfp")
"""The hip muscles both models share (ours lower case, Rankin's mostly upper case)."""
MODELS = {"ours": ("r_hip_x", "r_hip_y", "r_hip_z", "r_femur", "r_tibiotarsus", "r_pes"),
          "rankin": ("R_hip_extension", "R_hip_abduction", "R_hip_rotation", "R_femur",
                     "R_tibiotarsus", "R_pes")}


def mid_stance(model, qpos: np.ndarray, foot: str) -> np.ndarray:
    """The middle of the frames in which ``foot`` is in its lowest 30 % of heights."""
    data, heights = mujoco.MjData(model), []
    for values in qpos:
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        heights.append(data.xpos[model.body(foot).id][2 if model.opt.gravity[2] else 1])
    heights = np.array(heights)
    low = np.flatnonzero(heights <= np.percentile(heights, 30))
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


def pelvis_transform(ours_points: pd.DataFrame, rankin_points: pd.DataFrame):
    """(R, t, largest residual in m): our trunk-frame position of a point given in Rankin's
    pelvis frame (axes renamed) is R p + t, fitted rigidly (``workbench.kinematics.rigid_fit``)
    to the right leg's shared pelvis attachments."""
    pairs = []
    for row in ours_points[(ours_points.body == "ostrich")
                           & ours_points.muscle.str.startswith("r_")].itertuples():
        match = rankin_points[(rankin_points.muscle.str.lower() == row.muscle)
                              & (rankin_points.point == row.point)
                              & (rankin_points.body == "pelvis")]
        if len(match) == 1:
            theirs = RENAMED @ match[["x_m", "y_m", "z_m"]].to_numpy(float)[0]
            pairs.append((theirs, np.array([row.x_m, row.y_m, row.z_m])))
    from workbench.kinematics import rigid_fit

    return rigid_fit(*(np.array(side) for side in zip(*pairs)))


RENAMED = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
"""OpenSim's axes (x forward, y up, z right) to ours (x forward, y left, z up)."""


def relative_femur(model, qpos, pelvis: str, femur: str) -> np.ndarray:
    """The femur's orientation in the pelvis's (trunk's) frame at ``qpos``."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return (data.xmat[model.body(pelvis).id].reshape(3, 3).T
            @ data.xmat[model.body(femur).id].reshape(3, 3))


def with_rankin_hip(ours, pose, rankin, their_pose, rotation, side: str = "r",
                    tolerance: float | None = None) -> tuple[np.ndarray, float]:
    """``pose`` with our hip's hinges on ``side`` (r, l) set, by least squares from ``pose``'s
    (``tolerance``: its x, f and g tolerances; None: SciPy's), so that the femur sits in the
    trunk's frame as Rankin's sits in its pelvis's at ``their_pose``; and the angle (degrees)
    it turned."""
    from scipy.optimize import least_squares

    femur = f"{side}_femur"
    wanted = (rotation @ RENAMED) @ relative_femur(rankin, their_pose, "pelvis",
                                                   f"{side.upper()}_femur") @ RENAMED.T
    columns = [ours.joint(f"{side}_hip_{axis}").qposadr[0] for axis in "xyz"]

    def mismatch(angles):
        moved = pose.copy()
        moved[columns] = angles
        return (relative_femur(ours, moved, "ostrich", femur) - wanted).ravel()

    limits = {} if tolerance is None else dict(xtol=tolerance, ftol=tolerance, gtol=tolerance)
    moved = pose.copy()
    moved[columns] = least_squares(mismatch, pose[columns], **limits).x
    turn = relative_femur(ours, pose, "ostrich", femur).T @ wanted
    return moved, float(np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    from workbench.build import build_model, load_source
    from workbench.clips import load_clip
    from workbench.outputs import refuse_existing, write_files_atomically

    refuse_existing(args.out, option="--out")
    rankin_folder = ROOT / "models" / "rankin2016"
    rankin = build_model("full", load_source(rankin_folder / "tables", rankin_folder / "specs"))
    by_lower = {rankin.actuator(a).name.lower(): rankin.actuator(a).name
                for a in range(rankin.nu)}
    ours, published = build_model("full"), build_model("published")
    pose = mid_stance(ours, load_clip("rankin2016_run").qpos, MODELS["ours"][5])
    their_pose = mid_stance(rankin, load_clip("rankin2016_run", "Rankin2016_Ostrich").qpos,
                            MODELS["rankin"][5])
    trunk = int(ours.jnt_bodyid[0])
    pelvis = rankin.body("pelvis").id
    ours_names = [f"r_{n}" for n in MUSCLES]
    rotation, _, residual = pelvis_transform(
        pd.read_csv(ROOT / "muscle_tables" / "path_points.csv"),
        pd.read_csv(rankin_folder / "tables" / "path_points.csv"))
    matched, turn = with_rankin_hip(ours, pose, rankin, their_pose, rotation)
    print(f"pelvis attachments: Rankin's moved rigidly to ours within {1000 * residual:.2f} mm; "
          f"at mid-stance our femur is turned {turn:.1f} degrees from Rankin's, relative to the "
          f"pelvis")
    results = {
        "ours": model_arms(ours, pose, ours_names, MODELS["ours"],
                           lambda d: d.xmat[trunk].reshape(3, 3)[:, 1]),
        "ours_rankin_pose": model_arms(ours, matched, ours_names, MODELS["ours"],
                                       lambda d: d.xmat[trunk].reshape(3, 3)[:, 1]),
        "published": model_arms(published, pose, ours_names, MODELS["ours"],
                                lambda d: d.xmat[trunk].reshape(3, 3)[:, 1]),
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
    write_files_atomically({args.out: table.to_csv(index=False, float_format="%.1f")})
    print(table.round(1).to_string(index=False))


if __name__ == "__main__":
    main()

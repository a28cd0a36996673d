"""Rankin et al.'s (2016) OpenSim ostrich beside ours: where its files are, and how its frames
map onto ours.

Our femur, tibiotarsus and tarsometatarsus frames are Rankin's with the axes renamed
(:data:`RENAMED`; their muscle attachments agree within 0.1 mm); our trunk frame is Rankin's
pelvis frame moved rigidly (:func:`pelvis_transform`, fitted on the shared attachments).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model, load_source
from workbench.build.source import DEFAULT_TABLES, PROJECT_ROOT
from workbench.kinematics import rigid_fit

MODEL = PROJECT_ROOT / "models" / "rankin2016"
"""Rankin's model as workbench tables and specs (``scripts/import_rankin2016.sh``)."""
DATA = PROJECT_ROOT / "reference_data" / "rankin2016"
"""Rankin's published files (CC0): the .osim model, motions, force plates."""
CLIPS = "Rankin2016_Ostrich"
"""The clip folder of Rankin's own model."""
RENAMED = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
"""OpenSim's axes (x forward, y up, z right) to ours (x forward, y left, z up)."""


def rankin_model() -> mujoco.MjModel:
    """Rankin's model built from its committed tables."""
    return build_model("full", load_source(MODEL / "tables", MODEL / "specs"))


def pelvis_transform(ours_points: pd.DataFrame | None = None,
                     rankin_points: pd.DataFrame | None = None):
    """(R, t, largest residual in m): our trunk-frame position of a point given in Rankin's
    pelvis frame (axes renamed) is R p + t, fitted rigidly (``workbench.kinematics.rigid_fit``)
    to the right leg's shared pelvis attachments (``path_points.csv`` tables; None: ours and
    Rankin's committed ones)."""
    if ours_points is None:
        ours_points = pd.read_csv(DEFAULT_TABLES / "path_points.csv")
    if rankin_points is None:
        rankin_points = pd.read_csv(MODEL / "tables" / "path_points.csv")
    pairs = []
    for row in ours_points[(ours_points.body == "ostrich")
                           & ours_points.muscle.str.startswith("r_")].itertuples():
        match = rankin_points[(rankin_points.muscle.str.lower() == row.muscle)
                              & (rankin_points.point == row.point)
                              & (rankin_points.body == "pelvis")]
        if len(match) == 1:
            theirs = RENAMED @ match[["x_m", "y_m", "z_m"]].to_numpy(float)[0]
            pairs.append((theirs, np.array([row.x_m, row.y_m, row.z_m])))
    return rigid_fit(*(np.array(side) for side in zip(*pairs)))


def relative_femur(model, qpos, pelvis: str, femur: str) -> np.ndarray:
    """The femur's orientation in the pelvis's (trunk's) frame at ``qpos``."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return (data.xmat[model.body(pelvis).id].reshape(3, 3).T
            @ data.xmat[model.body(femur).id].reshape(3, 3))


def turn_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (degrees) of the rotation between orientations ``a`` and ``b``."""
    return float(np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))))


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
    return moved, turn_deg(relative_femur(ours, pose, "ostrich", femur), wanted)

"""The inverse kinematics' priors learnt from recorded clips, as tables in ``specs/``.

* ``joint_accelerations.csv``: per joint, a scale of its acceleration (the smoothness prior);
* ``leg_pose_prior.csv``: the mean and covariance of the legs' joint angles (a Gaussian pose
  prior). A hidden toe leaves the mtp joint to the smoothness prior alone; the joints move
  together through a stride (the mtp's spread given the other leg joints is a third of its
  spread alone over the published clips), so the other joints, which the markers see, say where
  it probably is.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.errors import TableError, WorkbenchError
from workbench.tables import read_csv

SPECS = Path(__file__).resolve().parents[2] / "specs"
DEFAULT_ACCELERATIONS = SPECS / "joint_accelerations.csv"
DEFAULT_POSE_PRIOR = SPECS / "leg_pose_prior.csv"
LEG_PREFIXES = ("r_", "l_")


@dataclass
class PosePrior:
    """A Gaussian over some joints' positions (rad; m for slides)."""

    joints: list[str]
    mean: np.ndarray
    """(joints,) mean position."""
    covariance: np.ndarray
    """(joints, joints) covariance, rad²; symmetric positive definite."""


def joint_acceleration_scales(model: mujoco.MjModel, clips, percentile: float = 99.0
                              ) -> pd.DataFrame:
    """Per joint, the ``percentile`` of its absolute acceleration (second differences over
    each clip's timestep², rad/s² or m/s²) over ``clips``: the smoothness prior's scales."""
    rows = []
    accelerations = np.concatenate([np.abs(np.diff(c.qpos, 2, axis=0)) / c.timestep_s ** 2
                                    for c in clips if c.frames > 2])
    for joint in range(model.njnt):
        value = float(np.percentile(accelerations[:, model.jnt_qposadr[joint]], percentile))
        rows.append({"joint": model.joint(joint).name, "acceleration_per_s2": max(value, 1.0)})
    return pd.DataFrame(rows)


def load_joint_accelerations(path: Path | str | None = None) -> dict[str, float]:
    """A joint-accelerations table (``joint``, ``acceleration_per_s2`` > 0) as a dict."""
    path = Path(path) if path else DEFAULT_ACCELERATIONS
    table = _read(path, ("joint", "acceleration_per_s2"))
    values = pd.to_numeric(table.acceleration_per_s2, errors="coerce")
    bad = ~(values > 0)
    if bad.any():
        row = int(bad.to_numpy().argmax())
        raise TableError(str(path), "must be a positive number", line=row + 2,
                         column="acceleration_per_s2", row_name=str(table.joint[row]))
    return dict(zip(table.joint, values.astype(float)))


def _read(path: Path, columns) -> pd.DataFrame:
    """The table at ``path``, refused unless it has ``columns``."""
    table = read_csv(path)
    _require(table, path, columns)
    return table


def _require(table: pd.DataFrame, path: Path, columns) -> None:
    for column in columns:
        if column not in table.columns:
            raise TableError(str(path), f"missing column {column}", column=column)


def leg_pose_prior(model: mujoco.MjModel, clips, prefixes=LEG_PREFIXES) -> pd.DataFrame:
    """The mean and covariance of the positions of the joints whose names start with
    ``prefixes`` over every frame of ``clips``, as a table: ``joint``, ``mean_rad`` and one
    column ``cov_<joint>_rad2`` per joint."""
    joints = [model.joint(j).name for j in range(model.njnt)
              if model.joint(j).name.startswith(tuple(prefixes))]
    columns = [model.joint(name).qposadr[0] for name in joints]
    values = np.concatenate([c.qpos[:, columns] for c in clips])
    if len(values) <= len(joints):
        raise WorkbenchError(f"{len(values)} frames cannot give the covariance of {len(joints)} "
                             f"joints")
    table = pd.DataFrame({"joint": joints, "mean_rad": values.mean(axis=0)})
    covariance = np.cov(values.T)
    for k, name in enumerate(joints):
        table[f"cov_{name}_rad2"] = covariance[:, k]
    return table


def load_pose_prior(path: Path | str | None = None) -> PosePrior:
    """A pose-prior table (``leg_pose_prior``'s columns); a covariance that is not symmetric
    positive definite, or a cell that is not a number, is refused naming the file."""
    path = Path(path) if path else DEFAULT_POSE_PRIOR
    table = _read(path, ("joint", "mean_rad"))
    joints = [str(name) for name in table.joint]
    columns = ["mean_rad"] + [f"cov_{name}_rad2" for name in joints]
    _require(table, path, columns)
    values = table[columns].apply(pd.to_numeric, errors="coerce")
    if values.isna().any().any():
        line, column = np.argwhere(values.isna().to_numpy())[0]
        raise TableError(str(path), "must be a number", line=int(line) + 2,
                         column=columns[column], row_name=joints[line])
    covariance = values.to_numpy()[:, 1:]
    if not np.allclose(covariance, covariance.T, rtol=1e-6, atol=1e-12):
        raise TableError(str(path), "the covariance columns are not symmetric")
    if np.linalg.eigvalsh(covariance).min() <= 0:
        raise TableError(str(path), "the covariance is not positive definite")
    return PosePrior(joints, values.mean_rad.to_numpy(), covariance)

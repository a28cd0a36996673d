"""Inverse kinematics by gradient descent through differentiable forward kinematics.

All frames of all clips are fitted in one batch (``TorchKinematics``): joint
positions per frame and one offset per marker shared by every clip. The loss is
the mean squared distance of the observed markers (missing ones, NaN, are left
out) plus three priors, each weighted in ``IKConfig``:

* the neck's S shape: squared deviation of the vertebral joints from the
  model's default pose (14 markers cannot pin 34 neck joints);
* smoothness: squared second differences of every joint over time in each clip;
* the markers' offsets: squared distance from the table's positions.

Joint limits are kept by projection (each step clips the limited joints into
their range). The first guess is the default pose moved to the trunk markers'
mean. Units: m, rad; the result's clips are at the observed rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

TRUNK_MARKERS = ("spine", "r_breast", "l_breast")


@dataclass
class IKConfig:
    iterations: int = 600
    learning_rate: float = 0.02
    neck_weight: float = 1e-3
    """m² per rad²: deviation of each vertebral joint from the default S-shaped neck."""
    smooth_weight: float = 1e-5
    """m² per (rad or m)²: squared second difference per frame and joint."""
    offset_weight: float = 1.0
    """Squared offset change (m²) per squared marker error (m²)."""


@dataclass
class IKResult:
    qpos: list[np.ndarray]
    """Per clip, (frames, nq) joint positions."""
    offsets: np.ndarray
    """(markers, 3) fitted offsets in the body frames, m."""
    marker_rmse_m: list[float]
    """Per clip, RMS distance of the observed markers from the fitted ones."""
    loss: list[float]


def _first_guess(model, observed: np.ndarray, markers: pd.DataFrame) -> np.ndarray:
    qpos = np.repeat(model.qpos0[None], len(observed), axis=0)
    trunk = [list(markers.name).index(n) for n in TRUNK_MARKERS if n in list(markers.name)]
    centre = np.nanmean(observed[:, trunk], axis=1)
    from workbench.mocap.markers import marker_positions

    default = marker_positions(model, model.qpos0[None], markers)[0, trunk].mean(axis=0)
    shift = np.nan_to_num(centre - default)
    for axis, name in enumerate(("root_x", "root_y", "root_z")):
        qpos[:, model.joint(name).qposadr[0]] += shift[:, axis]
    return qpos


def solve_ik(model: mujoco.MjModel, observed: list[np.ndarray], markers: pd.DataFrame,
             config: IKConfig = IKConfig(), progress=None) -> IKResult:
    """Fit joint positions and marker offsets to ``observed`` markers (per clip, (frames,
    markers, 3), NaN where missing); see the module docstring."""
    import torch

    from workbench.mocap.kinematics_torch import TorchKinematics

    fk = TorchKinematics(model)
    lengths = [len(o) for o in observed]
    target = torch.as_tensor(np.concatenate(observed), dtype=torch.float64)
    seen = ~torch.isnan(target)
    target = torch.nan_to_num(target)
    qpos = torch.tensor(np.concatenate([_first_guess(model, o, markers) for o in observed]),
                        requires_grad=True)
    table = torch.as_tensor(markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float))
    offsets = table.clone().requires_grad_(True)
    bodies = [model.body(b).id for b in markers.body]
    neck = torch.as_tensor([model.jnt_qposadr[j] for j in range(model.njnt)
                            if model.joint(j).name.startswith("v")], dtype=torch.long)
    limited = np.flatnonzero(model.jnt_limited)
    low = torch.as_tensor(model.jnt_range[limited, 0])
    high = torch.as_tensor(model.jnt_range[limited, 1])
    columns = torch.as_tensor(model.jnt_qposadr[limited], dtype=torch.long)
    starts = np.cumsum([0] + lengths)
    optimiser = torch.optim.Adam([qpos, offsets], lr=config.learning_rate)
    history = []
    for _ in range(config.iterations):
        optimiser.zero_grad()
        error = (fk.points(qpos, bodies, offsets) - target)[seen]
        loss = (error ** 2).sum() / seen.sum() * 3
        loss = loss + config.neck_weight * ((qpos[:, neck] - fk.qpos0[neck]) ** 2).mean() \
            + config.offset_weight * ((offsets - table) ** 2).sum(dim=1).mean()
        for a, b in zip(starts[:-1], starts[1:]):
            if b - a > 2:
                second = qpos[a + 2:b] - 2 * qpos[a + 1:b - 1] + qpos[a:b - 2]
                loss = loss + config.smooth_weight * (second ** 2).sum(dim=1).mean()
        loss.backward()
        optimiser.step()
        with torch.no_grad():
            qpos[:, columns] = torch.maximum(torch.minimum(qpos[:, columns], high), low)
        history.append(float(loss.detach()))
        if progress:
            progress(1)
    with torch.no_grad():
        fitted = fk.points(qpos, bodies, offsets)
        residual = torch.where(seen, fitted - target, torch.zeros_like(target))
    per_clip = [np.split(arr, starts[1:-1]) for arr in (qpos.detach().numpy(),
                                                        residual.numpy(), seen.numpy())]
    rmse = [float(np.sqrt((r ** 2).sum() / max(1, s.sum()) * 3)) for r, s in zip(per_clip[1],
                                                                                 per_clip[2])]
    return IKResult(per_clip[0], offsets.detach().numpy(), rmse, history)

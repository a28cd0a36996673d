"""The paper's 14-marker set on the ostrich, and synthetic marker data with realistic gaps.

Markers (``specs/markers.csv``: name, body, position in the body frame, m): head,
spine, left/right breast, and per leg hip, knee, ankle, mtp and toe. They are
placed from the model itself (``marker_rows``): the joint centres (hip at the
femur's joint anchor, knee at the tibiotarsus', ankle at the tarsometatarsus',
mtp at the pes'), the toe at the distal phalanx's centre, the head at the head's
origin, the spine 0.25 m above the trunk's centre of mass and the breast markers
0.25 m forward and 0.15 m to each side of it. Skin markers sit off these points:
inverse kinematics fits one offset per marker, shared by all clips.

Synthetic ground truth (``synthetic_markers``): a clip's markers by forward
kinematics, then occlusions shaped like real ones (runs of missing frames, with
lengths drawn geometrically, several markers hidden at once) and Gaussian noise.
Positions in m, world frame; missing samples are NaN.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.errors import TableError, WorkbenchError, first_of
from workbench.tables import read_csv

MARKER_COLUMNS = ["name", "body", "pos_x_m", "pos_y_m", "pos_z_m", "basis"]
DEFAULT_MARKERS = Path(__file__).resolve().parents[2] / "specs" / "markers.csv"


def _joint_anchor(model, body: str) -> np.ndarray:
    return model.jnt_pos[model.body_jntadr[model.body(body).id]].copy()


def marker_rows(model: mujoco.MjModel) -> pd.DataFrame:
    """The 14 markers placed from ``model`` (module docstring), in body frames."""
    trunk = model.body("ostrich").id
    com = model.body_ipos[trunk]
    rows = [("head", "head", model.body_ipos[model.body("head").id] * 0, "head origin"),
            ("spine", "ostrich", com + [0, 0, 0.25], "0.25 m above the trunk's COM"),
            ("r_breast", "ostrich", com + [0.25, -0.15, 0], "trunk COM + 0.25 m fwd, 0.15 m right"),
            ("l_breast", "ostrich", com + [0.25, 0.15, 0], "trunk COM + 0.25 m fwd, 0.15 m left")]
    for side in ("r", "l"):
        for marker, body in (("hip", "femur"), ("knee", "tibiotarsus"),
                             ("ankle", "tarsometatarsus"), ("mtp", "pes")):
            rows.append((f"{side}_{marker}", f"{side}_{body}", _joint_anchor(model, f"{side}_{body}"),
                         f"{body} joint centre"))
        toe = model.geom(f"{side}_phalanx4")
        rows.append((f"{side}_toe", f"{side}_pes", model.geom_pos[toe.id].copy(),
                     "distal phalanx (digit III) centre"))
    return pd.DataFrame([{"name": n, "body": b, "pos_x_m": float(p[0]), "pos_y_m": float(p[1]),
                          "pos_z_m": float(p[2]), "basis": basis} for n, b, p, basis in rows],
                        columns=MARKER_COLUMNS)


def load_markers(path: Path | str | None = None) -> pd.DataFrame:
    """A markers table (``MARKER_COLUMNS``), checked."""
    path = Path(path) if path else DEFAULT_MARKERS
    frame = read_csv(path)
    missing = [c for c in MARKER_COLUMNS if c not in frame.columns]
    if missing:
        raise TableError(str(path), f"missing column(s) {', '.join(missing)}", column=missing[0])
    for column in ("pos_x_m", "pos_y_m", "pos_z_m"):
        frame[column] = pd.to_numeric(frame[column], errors="coerce")
        bad = frame[column].isna() | ~np.isfinite(frame[column])
        if bad.any():
            raise TableError(str(path), "must be a finite number", line=int(bad.idxmax()) + 2,
                             column=column, row_name=frame.name[bad.idxmax()])
    return frame


def check_marker_bodies(model: mujoco.MjModel, markers: pd.DataFrame, path: Path | str | None,
                        variant: str) -> None:
    """Refuse a markers table row whose body the model (``variant``) lacks: a TableError
    naming the file, line, marker and the model's bodies."""
    bodies = [model.body(i).name for i in range(1, model.nbody)]
    for index, body in enumerate(markers.body):
        if body not in bodies:
            raise TableError(str(path or DEFAULT_MARKERS), f"no body {body!r} in variant "
                             f"{variant}; its bodies: {first_of(bodies, 15)}", line=index + 2,
                             column="body",
                             row_name=markers.name.iloc[index])


def marker_positions(model: mujoco.MjModel, qpos: np.ndarray, markers: pd.DataFrame,
                     offsets: np.ndarray | None = None) -> np.ndarray:
    """(frames, markers, 3) world positions by MuJoCo's kinematics; ``offsets`` (markers, 3)
    replace the table's body-frame positions."""
    data = mujoco.MjData(model)
    bodies = [model.body(b).id for b in markers.body]
    local = markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float) if offsets is None \
        else np.asarray(offsets, float)
    out = np.empty((len(qpos), len(bodies), 3))
    for frame, values in enumerate(qpos):
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        out[frame] = data.xpos[bodies] + np.einsum("kij,kj->ki", data.xmat[bodies].reshape(-1, 3, 3),
                                                   local)
    return out


MEAN_GAP_S = 0.1
"""Mean length of an occlusion: a wing or the other leg passing in front of a marker."""


def occlusion_mask(frames: int, markers: int, missing_fraction: float, rng: np.random.Generator,
                   mean_gap_frames: float = 4.0, group: int = 3) -> np.ndarray:
    """(frames, markers) True where a sample is missing: gaps of geometric length (mean
    ``mean_gap_frames``) hiding up to ``group`` markers at once (neighbours in the table, as
    when a wing or the other leg covers them), added until ``missing_fraction`` is reached."""
    mask = np.zeros((frames, markers), dtype=bool)
    while mask.mean() < missing_fraction:
        length = min(frames, int(rng.geometric(1.0 / mean_gap_frames)))
        start = int(rng.integers(0, frames - length + 1))
        first = int(rng.integers(0, markers))
        hidden = [(first + k) % markers for k in range(int(rng.integers(1, group + 1)))]
        mask[start:start + length, hidden] = True
    return mask


def synthetic_markers(model, qpos, markers: pd.DataFrame, missing_fraction: float = 0.2,
                      noise_m: float = 0.005, seed: int = 0, timestep_s: float = 0.025,
                      mean_gap_s: float = MEAN_GAP_S) -> tuple[np.ndarray, np.ndarray]:
    """Observed markers (NaN where missing) and the true ones, (frames, markers, 3) each."""
    rng = np.random.default_rng(seed)
    truth = marker_positions(model, qpos, markers)
    observed = truth + rng.normal(0.0, noise_m, truth.shape)
    mask = occlusion_mask(len(qpos), len(markers), missing_fraction, rng,
                          max(1.0, mean_gap_s / timestep_s))
    observed[mask] = np.nan
    return observed, truth


def fill_gaps(observed: np.ndarray, method: str = "cubic") -> np.ndarray:
    """Missing samples (NaN) of each marker coordinate interpolated over time from the
    observed ones: ``cubic`` (spline) or ``linear``; before the first and after the last
    observation the nearest one is held. A marker never seen stays NaN. (frames, markers, 3)."""
    from scipy.interpolate import CubicSpline

    if method not in ("cubic", "linear"):
        raise WorkbenchError(f"unknown gap filling {method!r}; use cubic or linear")
    filled = observed.copy()
    frames = np.arange(len(observed))
    for marker in range(observed.shape[1]):
        seen = ~np.isnan(observed[:, marker, 0])
        if seen.sum() < 2 or seen.all():
            continue
        known = observed[seen, marker]
        if method == "cubic" and seen.sum() >= 4:
            values = CubicSpline(frames[seen], known, axis=0)(frames)
        else:
            values = np.column_stack([np.interp(frames, frames[seen], known[:, k]) for k in range(3)])
        first, last = frames[seen][0], frames[seen][-1]
        values[:first], values[last + 1:] = known[0], known[-1]
        filled[~seen, marker] = values[~seen]
    return filled

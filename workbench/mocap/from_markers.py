"""Marker files to clips: the markers onto the model's marker set, scaled to its size,
resampled, gaps optionally filled, then inverse kinematics over all files in one batch.

``markers_to_clips(model, files, config)`` returns the clips (tasks' format, 40 Hz by
default) and a per-file table: frames, seconds, missing share, scale factor and marker
RMSE of the fit (m). Files of one session share the marker offsets (one bird, one
marker placement), which is why they are fitted together.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.clips import clip_from_qpos
from workbench.errors import WorkbenchError
from workbench.figures import png_bytes
from workbench.mocap.fill import SETTINGS_FILE, load_filler
from workbench.mocap.ik import IKConfig, default_ik_config, solve_ik
from workbench.mocap.marker_files import on_marker_set, read_marker_file, resample, scale_to_model
from workbench.mocap.markers import fill_gaps, marker_positions


@dataclass
class MarkersToClips:
    rate_hz: float = 40.0
    """Rate of the clips (the tasks' 40 Hz)."""
    scale: bool = True
    """Scale each file's markers so that the bird's legs are as long as the model's."""
    fill: str = "none"
    """Gaps: ``none`` (the fit bridges them, starting from a cubic-spline guess), ``linear`` or
    ``cubic`` (filled before the fit and fitted as if observed), or the folder of a trained
    BLSTM filler (``ostrich-mocap train-filler``): its filling is the fit's first guess and
    stays in the fit as observations as noisy as the filler's held-out RMS error."""
    up: str | None = None
    """Vertical axis of the files (``y`` or ``z``; default: the format's convention)."""
    ground: bool = True
    """Move each clip vertically so that its feet's lowest point over the clip touches the
    floor (``ground_feet``): feet shaped unlike the recorded bird's would float or sink."""
    ik: IKConfig = field(default_factory=default_ik_config)


@dataclass
class MarkerClips:
    clips: list
    report: pd.DataFrame
    notes: list[str]
    offsets: np.ndarray
    """(markers, 3) fitted marker offsets in their bodies' frames, m."""
    marker_errors: pd.DataFrame
    """Per clip and marker: RMS distance (m) of the observed samples from the fitted marker,
    and the share of frames in which the marker was seen."""


def filled_markers(positions: np.ndarray, method: str, names) -> np.ndarray:
    """``positions`` (frames, markers, 3) with gaps filled by ``method``: ``none``, ``linear``,
    ``cubic`` or a trained filler's folder (its marker names must be ``names``)."""
    if method == "none":
        return positions
    if method in ("linear", "cubic"):
        return fill_gaps(positions, method)
    return checked_filler(Path(method), names).fill(positions)


def checked_filler(folder: Path, names):
    """The trained filler in ``folder``, refused unless it was trained on markers ``names``."""
    filler = load_filler(folder)
    if tuple(filler.names) != tuple(names):
        raise WorkbenchError(f"the filler in {folder} was trained on markers "
                             f"{', '.join(filler.names)}; these are {', '.join(names)}")
    return filler


def ground_feet(model, qpos: np.ndarray, feet=("r_pes", "l_pes"),
                root: str = "root_z") -> tuple[np.ndarray, float]:
    """``qpos`` with the ``root`` slide moved so that the smallest signed distance (MuJoCo's
    ``mj_geomDistance``) between the floor and the feet's collision geoms over all frames is
    zero, and the shift (m, along the slide's axis, which must be vertical)."""
    floors = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    if not floors:
        raise WorkbenchError("the model has no floor (plane geom) to ground the feet on")
    bodies = {model.body(f).id for f in feet}
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies
             and (model.geom_contype[g] or model.geom_conaffinity[g])]
    data = mujoco.MjData(model)
    lowest = np.inf
    for values in qpos:
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        for geom in geoms:
            lowest = min(lowest, mujoco.mj_geomDistance(model, data, floors[0], geom, 1.0, None))
    moved = qpos.copy()
    moved[:, model.joint(root).qposadr[0]] -= lowest
    return moved, -float(lowest)


def prepare_markers(model, path: Path | str, markers: pd.DataFrame, config: MarkersToClips):
    """One file's markers on the table's set, scaled and resampled: (positions, scale, notes)."""
    data = read_marker_file(path, config.up)
    positions, notes = on_marker_set(data, markers)
    factor = 1.0
    if config.scale:
        positions, factor = scale_to_model(positions, markers, model)
    positions = resample(positions, data.rate_hz, config.rate_hz)
    if len(positions) < 3:
        raise WorkbenchError(f"{path}: {len(positions)} frames at {config.rate_hz} Hz; need >= 3")
    if config.fill in ("linear", "cubic"):
        positions = filled_markers(positions, config.fill, list(markers.name))
    return positions, factor, notes


def filler_for_ik(config: MarkersToClips, markers: pd.DataFrame):
    """(gap_filler, IK config) for a filler folder; (None, config.ik) otherwise."""
    if config.fill in ("none", "linear", "cubic"):
        return None, config.ik
    folder = Path(config.fill)
    filler = checked_filler(folder, list(markers.name))
    return filler.fill, dataclasses.replace(config.ik, filled_noise_m=held_out_rmse(folder))


def held_out_rmse(folder: Path, unknown_m: float = 0.04) -> float:
    """The filler's RMS error (m) on held-out samples: ``held_out_rmse_m`` of its filler.json
    (``ostrich-mocap train-filler`` writes it), else from an ``errors.csv`` beside it (fillers
    trained before), else ``unknown_m``."""
    settings = json.loads((Path(folder) / SETTINGS_FILE).read_text())
    if "held_out_rmse_m" in settings:
        return float(settings["held_out_rmse_m"])
    if (Path(folder) / "errors.csv").is_file():
        return blstm_rmse(pd.read_csv(Path(folder) / "errors.csv"))
    return unknown_m


def blstm_rmse(errors: pd.DataFrame) -> float:
    """The BLSTM's RMS error (m) over a filler evaluation's hidden samples (errors.csv)."""
    return float(np.sqrt((errors.error_m[errors.method == "blstm"] ** 2).mean()))


def markers_to_clips(model, paths: list[Path | str], markers: pd.DataFrame,
                     config: MarkersToClips | None = None, progress=None) -> MarkerClips:
    """Clips named after the files' stems (module docstring)."""
    config = config or MarkersToClips()

    prepared = [prepare_markers(model, p, markers, config) for p in paths]
    observed = [positions for positions, _, _ in prepared]
    gap_filler, ik = filler_for_ik(config, markers)
    result = solve_ik(model, observed, markers, ik, 1.0 / config.rate_hz, progress, gap_filler)
    clips, rows = [], []
    for path, (positions, factor, _), qpos, rmse in zip(paths, prepared, result.qpos,
                                                       result.marker_rmse_m):
        shift = 0.0
        if config.ground:
            qpos, shift = ground_feet(model, qpos)
        clip = clip_from_qpos(model, Path(path).stem, qpos, 1.0 / config.rate_hz)
        clips.append(clip)
        rows.append({"clip": clip.name, "frames": clip.frames, "duration_s": clip.duration_s,
                     "missing_fraction": float(np.isnan(positions[..., 0]).mean()),
                     "scale": factor, "marker_rmse_m": rmse, "ground_shift_m": shift})
    notes = [note for _, _, file_notes in prepared for note in file_notes]
    errors = marker_errors(model, [c.name for c in clips], result.qpos, observed, markers,
                           result.offsets)  # the fit as made, before grounding
    return MarkerClips(clips, pd.DataFrame(rows), notes, result.offsets, errors)


def marker_errors(model, names, qpos, observed, markers: pd.DataFrame, offsets) -> pd.DataFrame:
    """RMS distance (m) of each marker's observed samples from the fitted marker (MuJoCo's
    kinematics at each clip's fitted ``qpos`` and the fitted offsets), per clip and marker."""
    rows = []
    for name_of_clip, poses, seen in zip(names, qpos, observed):
        fitted = marker_positions(model, poses, markers, offsets)
        distance = np.linalg.norm(fitted - seen, axis=-1)  # NaN where unseen
        for index, name in enumerate(markers.name):
            column = distance[:, index]
            known = ~np.isnan(column)
            rms = float(np.sqrt(np.mean(column[known] ** 2))) if known.any() else float("nan")
            rows.append({"clip": name_of_clip, "marker": name, "rmse_m": rms,
                         "seen_fraction": float(known.mean())})
    return pd.DataFrame(rows)


def marker_errors_png(errors: pd.DataFrame) -> bytes:
    """Bars of each marker's RMS error (mm), one colour per clip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = errors.pivot(index="marker", columns="clip", values="rmse_m") * 1000
    table = table.loc[list(dict.fromkeys(errors.marker))]
    figure, axis = plt.subplots(figsize=(10, 4))
    table.plot.bar(ax=axis, width=0.8)
    axis.set_ylabel("RMS distance, observed to fitted (mm)")
    axis.set_title("Inverse kinematics: marker errors")
    axis.grid(axis="y", alpha=0.3)
    figure.tight_layout()
    return png_bytes(figure)

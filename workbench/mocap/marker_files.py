"""Marker files in and out: C3D (ezc3d), TRC and CSV; units, rates, vertical axis, size.

Every reader returns ``MarkerData``: marker names, positions (frames, markers, 3)
in metres in a world frame with z up, NaN where a sample is missing, and the
sampling rate (Hz). Missing samples are what each format uses: empty or NaN
cells (TRC, CSV), NaN coordinates or a negative residual (C3D). Units come from
the file (TRC ``Units``, C3D ``POINT:UNITS``, CSV column suffixes ``_m``,
``_mm``, ``_cm``). Labs record with y or z up; ``up="y"`` turns y-up data to z up
(a quarter turn about x, so +y becomes +z and +z becomes −y).

The CSV format (``write_marker_csv``): ``time_s`` and, per marker, the columns
``<name>_x_m``, ``<name>_y_m``, ``<name>_z_m``.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.c3d_files import read_c3d_contents
from workbench.errors import TableError, WorkbenchError
from workbench.kinematics import turned_to_z_up
from workbench.mocap.markers import marker_positions
from workbench.tables import read_csv

UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001}


@dataclass(frozen=True)
class MarkerData:
    names: tuple[str, ...]
    positions: np.ndarray
    """(frames, markers, 3), m, z up, NaN where missing."""
    rate_hz: float
    source: str = ""

    @property
    def frames(self) -> int:
        return len(self.positions)


def _scale(units: str, path: Path) -> float:
    unit = units.strip().lower()
    if unit not in UNIT_SCALE:
        raise WorkbenchError(f"{path}: unknown length unit {units!r}; known: m, cm, mm")
    return UNIT_SCALE[unit]


def read_trc(path: Path | str, up: str = "y") -> MarkerData:
    """A TRC file (OpenSim's marker format; y up by its convention)."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except UnicodeDecodeError as error:
        raise WorkbenchError(f"{path}: not a text TRC file (byte {error.start} is not "
                             "UTF-8)") from None
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise WorkbenchError(f"{path}: not a TRC file (no PathFileType header)")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    header = dict(zip((k.strip() for k in keys), (v.strip() for v in values)))
    try:
        rate, units = float(header["DataRate"]), header["Units"]
    except (KeyError, ValueError):
        raise WorkbenchError(f"{path}: line 3 needs DataRate and Units values") from None
    _check_rate(rate, path, "DataRate")
    names = tuple(n.strip() for n in lines[3].split("\t")[2:] if n.strip())
    rows = [(number, line) for number, line in enumerate(lines[5:], 6) if line.strip()]
    _check_trc_rows(rows, 2 + 3 * len(names), header.get("NumFrames"), path)
    body = "\n".join(line for _, line in rows)
    try:
        table = pd.read_csv(io.StringIO(body), sep="\t", header=None)
    except pd.errors.ParserError as error:
        raise WorkbenchError(f"{path}: its data rows are not a table of the header's columns "
                             f"({' '.join(str(error).split())}; line 1 is the file's line "
                             f"{rows[0][0]})") from None
    table = table.apply(pd.to_numeric, errors="coerce")
    coordinates = table.iloc[:, 2:2 + 3 * len(names)].to_numpy(float)
    if coordinates.shape[1] < 3 * len(names):
        coordinates = np.pad(coordinates, ((0, 0), (0, 3 * len(names) - coordinates.shape[1])),
                             constant_values=np.nan)
    positions = coordinates.reshape(len(table), len(names), 3) * _scale(units, path)
    _refuse_infinite(positions, names, path, rows[0][0])
    return MarkerData(names, turned_to_z_up(positions, up), rate, str(path))


def _refuse_infinite(positions: np.ndarray, names: tuple, path: Path, first_line: int) -> None:
    """A coordinate that is infinite (or overflowed in the unit conversion) is no position; a
    missing sample is NaN (an empty cell), which the gap filling handles."""
    bad = np.isinf(positions)
    if bad.any():
        frame, marker, axis = np.argwhere(bad)[0]
        raise WorkbenchError(f"{path}, line {first_line + frame}: marker {names[marker]}'s "
                             f"{'xyz'[axis]} is not a finite number (leave a missing sample "
                             "empty)")


def _check_rate(rate: float, path: Path, name: str) -> None:
    if not (np.isfinite(rate) and rate > 0):
        raise WorkbenchError(f"{path}: {name} must be a positive number of frames per second, "
                             f"got {rate}")


def _check_trc_rows(rows: list[tuple[int, str]], fields: int, frames: str | None,
                    path: Path) -> None:
    """Refuse a TRC whose data stops short: a last line with fewer values than the header's
    markers need (a file cut mid-line), or fewer frames than its NumFrames says."""
    if not rows:
        raise WorkbenchError(f"{path}: no frames after the header")
    counts = [len(line.split("\t")) for _, line in rows]
    full = max(counts[:-1], default=fields)  # writers that drop trailing empty cells do it on
    if counts[-1] < min(full, fields):       # every row; a cut shortens the last row alone
        raise WorkbenchError(f"{path}, line {rows[-1][0]}: {counts[-1]} of {fields} values "
                             "(the file is truncated?)")
    if frames not in (None, "") and str(frames).strip().isdigit() and int(frames) != len(rows):
        raise WorkbenchError(f"{path}: NumFrames says {int(frames)} frames, the file holds "
                             f"{len(rows)} (truncated or edited?)")


def _c3d_header_frames(path: Path, frames_parameter: np.ndarray) -> int | None:
    """The frame count a C3D file's own header states (header words 4 and 5, in the byte order
    of its processor type; POINT:FRAMES past 65535 frames), or None where it says nothing:
    ezc3d reads what is there and shortens its copy of the header to match."""
    with open(path, "rb") as handle:
        raw = handle.read(16)
        if len(raw) < 16 or raw[1] != 0x50:
            return None
        handle.seek(512 * (raw[0] - 1) + 3)
        big = handle.read(1) == bytes([86])  # a MIPS processor's file: big-endian words
    first, last = struct.unpack(">HH" if big else "<HH", raw[6:10])
    if last == 65535 and len(frames_parameter):
        return int(frames_parameter[0])
    return last - first + 1 if last >= first else None


def read_c3d(path: Path | str, up: str = "z") -> MarkerData:
    """A C3D file (read with ezc3d in a child process, ``workbench.c3d_files``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no marker file {path}")
    contents = read_c3d_contents(path)
    names = tuple(contents["point_labels"])
    units = contents["point_units"][0] if len(contents["point_units"]) else "mm"
    positions = contents["positions"] * _scale(units, path)
    if contents["residuals"].shape != positions.shape[:2] or len(names) != positions.shape[1]:
        raise WorkbenchError(f"{path}: {len(names)} point labels for {positions.shape[1]} points "
                             "(a damaged C3D file)")
    positions[contents["residuals"] < 0] = np.nan
    frames = _c3d_header_frames(path, contents["point_frames"])
    if frames is not None and frames != len(positions):
        raise WorkbenchError(f"{path}: its header says {frames} frames, the file holds "
                             f"{len(positions)} (truncated?)")
    if not len(contents["point_rate"]):
        raise WorkbenchError(f"{path}: no POINT:RATE parameter")
    rate = float(contents["point_rate"][0])
    _check_rate(rate, path, "POINT:RATE")
    return MarkerData(names, turned_to_z_up(positions, up), rate, str(path))


def read_marker_csv(path: Path | str, up: str = "z") -> MarkerData:
    """A CSV with ``time_s`` and ``<name>_<axis>_<unit>`` columns (module docstring)."""
    path = Path(path)
    table = read_csv(path)
    if "time_s" not in table.columns:
        raise TableError(str(path), "needs a time_s column", column="time_s")
    time = pd.to_numeric(table["time_s"], errors="coerce").to_numpy(float)
    if len(time) < 2 or not np.all(np.diff(time) > 0):
        raise TableError(str(path), "time_s must increase from row to row", column="time_s")
    names, columns, scales = [], [], []
    for column in table.columns:
        parts = column.rsplit("_", 2)
        if len(parts) == 3 and parts[1] == "x" and parts[2] in UNIT_SCALE:
            names.append(parts[0])
            axes = [f"{parts[0]}_{axis}_{parts[2]}" for axis in "xyz"]
            absent = [a for a in axes if a not in table.columns]
            if absent:
                raise TableError(str(path), f"marker {parts[0]} has no column {absent[0]}",
                                 column=absent[0])
            columns += axes
            scales.append(UNIT_SCALE[parts[2]])
    cells = table[columns]
    values = cells.apply(pd.to_numeric, errors="coerce").to_numpy(float)
    text = np.isnan(values) & ~cells.apply(lambda c: c.str.strip().str.lower().isin(
        ["", "nan"])).to_numpy()  # empty or NaN: a gap; anything else unreadable is an error
    if text.any():
        row, col = np.argwhere(text)[0]
        raise TableError(str(path), f"not a number: {cells.iat[row, col]!r} (leave the cell "
                         "empty for a missing sample)", line=int(row) + 2, column=columns[col])
    positions = values.reshape(len(table), len(names), 3) * np.array(scales)[None, :, None]
    _refuse_infinite(positions, tuple(names), path, 2)
    rate = 1.0 / float(np.median(np.diff(time)))
    return MarkerData(tuple(names), turned_to_z_up(positions, up), rate, str(path))


def read_marker_file(path: Path | str, up: str | None = None) -> MarkerData:
    """Any supported marker file, by its suffix; ``up`` defaults to the format's convention
    (y for TRC, z for C3D and CSV)."""
    path = Path(path)
    readers = {".trc": (read_trc, "y"), ".c3d": (read_c3d, "z"), ".csv": (read_marker_csv, "z")}
    if path.suffix.lower() not in readers:
        raise WorkbenchError(f"{path}: unknown marker file type; use .c3d, .trc or .csv")
    if not path.is_file():
        raise FileNotFoundError(f"no marker file {path}")
    reader, default_up = readers[path.suffix.lower()]
    return reader(path, up or default_up)


def marker_csv_text(data: MarkerData) -> str:
    """``data`` in the CSV format (metres, z up)."""
    columns = {"time_s": np.arange(data.frames) / data.rate_hz}
    for index, name in enumerate(data.names):
        for axis, letter in enumerate("xyz"):
            columns[f"{name}_{letter}_m"] = data.positions[:, index, axis]
    return pd.DataFrame(columns).to_csv(index=False, float_format="%.6f", na_rep="")


def on_marker_set(data: MarkerData, markers: pd.DataFrame) -> tuple[np.ndarray, list[str]]:
    """Positions (frames, len(markers), 3) in the table's order (NaN for markers the file lacks)
    and one line per marker that the file lacks, never shows (every sample missing) or the
    table does not know."""
    out = np.full((data.frames, len(markers), 3), np.nan)
    notes = []
    for index, name in enumerate(markers.name):
        if name in data.names:
            out[:, index] = data.positions[:, data.names.index(name)]
            if np.isnan(out[:, index]).any(axis=1).all():
                notes.append(f"marker {name}: in {data.source or 'the file'} but never seen (no "
                             "frame has it); fitted as missing")
        else:
            notes.append(f"marker {name}: not in {data.source or 'the file'}; fitted as missing")
    notes += [f"marker {n} of {data.source or 'the file'}: not in the markers table; ignored"
              for n in data.names if n not in set(markers.name)]
    return out, notes


def resample(positions: np.ndarray, rate_hz: float, target_hz: float) -> np.ndarray:
    """Positions at ``target_hz`` by linear interpolation between the two nearest samples (NaN
    where either is missing). Marker motion of running birds lies well below 20 Hz, so
    40 Hz keeps it."""
    duration = (len(positions) - 1) / rate_hz
    times = np.round(np.arange(0.0, duration + 1e-9, 1.0 / target_hz) * rate_hz, 9)
    below = np.minimum(np.floor(times).astype(int), len(positions) - 1)
    above = np.minimum(below + 1, len(positions) - 1)
    weight = (times - below)[:, None, None]
    mixed = (1 - weight) * positions[below] + weight * positions[above]
    return np.where(weight < 1e-9, positions[below], mixed)


LEG_CHAIN = (("hip", "knee"), ("knee", "ankle"), ("ankle", "mtp"))
"""Marker pairs whose distances (femur, tibiotarsus, tarsometatarsus) give a bird's size."""


def leg_length_m(positions: np.ndarray, names: list[str]) -> float:
    """Mean over both legs of femur + tibiotarsus + tarsometatarsus lengths, each the median
    over frames of its two markers' distance (m); NaN if no pair is ever seen."""
    legs = []
    for side in ("r", "l"):
        lengths = []
        for a, b in LEG_CHAIN:
            if f"{side}_{a}" in names and f"{side}_{b}" in names:
                gap = positions[:, names.index(f"{side}_{a}")] - positions[:, names.index(
                    f"{side}_{b}")]
                lengths.append(np.nanmedian(np.linalg.norm(gap, axis=-1)))
        if len(lengths) == len(LEG_CHAIN) and np.isfinite(lengths).all():
            legs.append(sum(lengths))
    return float(np.mean(legs)) if legs else float("nan")


def scale_to_model(positions: np.ndarray, markers: pd.DataFrame, model) -> tuple[np.ndarray, float]:
    """Positions (frames, markers, 3; in the table's order) scaled about the origin (a floor
    at z = 0 stays there) so that the bird's legs are as long as the model's, and the factor."""
    names = list(markers.name)
    own = leg_length_m(marker_positions(model, model.qpos0[None], markers), names)
    theirs = leg_length_m(positions, names)
    if not np.isfinite(theirs) or theirs <= 0:
        raise WorkbenchError("cannot scale: no leg has its hip, knee, ankle and mtp markers seen")
    factor = own / theirs
    return positions * factor, factor

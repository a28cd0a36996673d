"""Reading OpenSim 4 models with the ``opensim`` package (PyPI), loaded lazily.

:func:`read_osim_bodies` gives each body's mass properties as OpenSim itself
reports them. Frames are OpenSim's own (y up; each body's origin where its
parent joint places it), which need not be the MuJoCo model's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from workbench.errors import WorkbenchError


class OsimError(WorkbenchError):
    """An OpenSim model that cannot be read."""


def quiet_opensim():
    """The ``opensim`` module, with its log file off and only its errors printed."""
    try:
        import opensim
    except ImportError:  # pragma: no cover - the 'opensim' extra is part of the test install
        raise OsimError("OpenSim models need the opensim package: "
                        "pip install 'ostrichrl-workbench[opensim]'") from None
    opensim.Logger.removeFileSink()  # no opensim.log in the user's working directory
    opensim.Logger.setLevelString("error")  # its [info] lines would mix into our output
    return opensim


def load_osim(path: Path | str):
    """``opensim.Model`` of the file at ``path`` (OpenSim's own parser), checked."""
    path = Path(path)
    if not path.is_file():
        raise OsimError(f"{path}: file not found")
    opensim = quiet_opensim()
    try:
        model = opensim.Model(str(path))
        model.initSystem()
    except Exception as error:  # opensim raises RuntimeError subclasses with long texts
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise OsimError(f"{path}: OpenSim cannot load it ({first})") from None
    return model


def vec3(vector) -> np.ndarray:
    """A SimTK Vec3 as a numpy array."""
    return np.array([float(vector.get(i)) for i in range(3)])


def read_osim_bodies(path: Path | str) -> pd.DataFrame:
    """One row per body: ``body, mass_kg, com_{x,y,z}_m`` (body frame) and the inertia
    tensor about the COM, ``inertia_{xx,yy,zz,xy,xz,yz}_kg_m2`` (body axes)."""
    model = load_osim(path)
    rows = []
    bodies = model.getBodySet()
    for index in range(bodies.getSize()):
        body = bodies.get(index)
        inertia = body.getInertia()
        moments, products = vec3(inertia.getMoments()), vec3(inertia.getProducts())
        com = vec3(body.getMassCenter())
        rows.append({"body": body.getName(), "mass_kg": float(body.getMass()),
                     **{f"com_{a}_m": v for a, v in zip("xyz", com)},
                     **{f"inertia_{a}_kg_m2": v for a, v in zip(("xx", "yy", "zz"), moments)},
                     **{f"inertia_{a}_kg_m2": v for a, v in zip(("xy", "xz", "yz"), products)}})
    return pd.DataFrame(rows)


def tensor(row) -> np.ndarray:
    """The 3 x 3 inertia tensor of a :func:`read_osim_bodies` row."""
    xx, yy, zz, xy, xz, yz = (row[f"inertia_{a}_kg_m2"] for a in ("xx", "yy", "zz", "xy", "xz", "yz"))
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], float)


def read_mot(path: Path | str, translational: set[str] | frozenset = frozenset(),
             angles: bool = True) -> pd.DataFrame:
    """An OpenSim motion (``.mot``/``.sto``): ``time_s`` and one column per coordinate, angles in
    rad (converted when the header says ``inDegrees=yes``), the ``translational`` coordinates in m.
    ``angles=False``: no column is an angle (ground forces, N, and points, m), none converted.
    Column names like ``/jointset/hip/hip_flexion/value`` become ``hip_flexion``. A file that is
    not a whole motion (no header end, ragged or non-numeric rows, non-finite values, times that
    do not increase, fewer rows than its ``nRows``) is an ``OsimError`` naming it."""
    path = Path(path)
    lines = _motion_lines(path)
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise OsimError(f"{path}: no 'endheader' line; not an OpenSim motion file") from None
    header = {k.strip().lower(): v.strip() for k, _, v in
              (line.partition("=") for line in lines[:end]) if v}
    names = lines[end + 1].split() if end + 1 < len(lines) else []
    if not names or names[0].lower() != "time":
        raise OsimError(f"{path}, line {end + 2}: the first column must be 'time'")
    values = _motion_values(path, names, lines[end + 2:], end + 3, header.get("nrows"))
    columns = ["time_s"] + [_coordinate_name(n) for n in names[1:]]
    frame = pd.DataFrame(values, columns=columns)
    if header.get("indegrees", "no").lower() == "yes" and angles:
        for name in columns[1:]:
            if name not in translational:
                frame[name] = np.radians(frame[name])
    return frame


def _motion_lines(path: Path) -> list[str]:
    if not path.is_file():
        raise OsimError(f"{path}: file not found")
    try:
        return path.read_text().splitlines()
    except UnicodeDecodeError as error:
        raise OsimError(f"{path}: not a text file (byte {error.start} is not UTF-8)") from None


def _motion_values(path: Path, names: list[str], lines: list[str], first: int,
                   rows_said: str | None) -> np.ndarray:
    """The motion's rows as numbers, checked (see :func:`read_mot`)."""
    rows = [line.split() for line in lines if line.strip()]
    for number, row in enumerate(rows, start=first):
        if len(row) != len(names):
            raise OsimError(f"{path}, line {number}: {len(row)} values for {len(names)} columns")
    try:
        values = np.array(rows, float).reshape(len(rows), len(names))
    except ValueError as error:
        raise OsimError(f"{path}: a value is not a number ({error})") from None
    if not len(values):
        raise OsimError(f"{path}: no rows after the column names")
    if rows_said is not None and rows_said.isdigit() and len(values) < int(rows_said):
        raise OsimError(f"{path}: {len(values)} rows, the header says nRows={rows_said} "
                        "(truncated?)")
    bad = np.argwhere(~np.isfinite(values))
    if len(bad):
        raise OsimError(f"{path}, line {first + bad[0][0]}: {names[bad[0][1]]} is not finite")
    if np.any(np.diff(values[:, 0]) <= 0):
        row = int(np.flatnonzero(np.diff(values[:, 0]) <= 0)[0]) + 1
        raise OsimError(f"{path}, line {first + row}: time does not increase")
    return values


def _coordinate_name(column: str) -> str:
    parts = [p for p in column.split("/") if p]
    if len(parts) >= 2 and parts[-1] in ("value", "speed"):
        return parts[-2] if parts[-1] == "value" else f"{parts[-2]}_speed"
    return parts[-1] if parts else column

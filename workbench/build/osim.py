"""Reading OpenSim 4 models with the ``opensim`` package (PyPI), loaded lazily.

:func:`read_osim_bodies` gives each body's mass properties as OpenSim itself
reports them. Frames are OpenSim's own (y up; each body's origin where its
parent joint places it), which need not be the MuJoCo model's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


class OsimError(ValueError):
    """An OpenSim model that cannot be read."""


def load_osim(path: Path | str):
    """``opensim.Model`` of the file at ``path`` (OpenSim's own parser), checked."""
    path = Path(path)
    if not path.is_file():
        raise OsimError(f"{path}: file not found")
    try:
        import opensim
    except ImportError:  # pragma: no cover - the 'opensim' extra is part of the test install
        raise OsimError("reading .osim models needs the opensim package: "
                        "pip install 'ostrichrl-workbench[opensim]'") from None
    opensim.Logger.setLevelString("error")  # its [info] lines would mix into our output
    try:
        model = opensim.Model(str(path))
        model.initSystem()
    except Exception as error:  # opensim raises RuntimeError subclasses with long texts
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise OsimError(f"{path}: OpenSim cannot load it ({first})") from None
    return model


def _vec3(vector) -> list[float]:
    return [float(vector.get(i)) for i in range(3)]


def read_osim_bodies(path: Path | str) -> pd.DataFrame:
    """One row per body: ``body, mass_kg, com_{x,y,z}_m`` (body frame) and the inertia
    tensor about the COM, ``inertia_{xx,yy,zz,xy,xz,yz}_kg_m2`` (body axes)."""
    model = load_osim(path)
    rows = []
    bodies = model.getBodySet()
    for index in range(bodies.getSize()):
        body = bodies.get(index)
        inertia = body.getInertia()
        moments, products = _vec3(inertia.getMoments()), _vec3(inertia.getProducts())
        com = _vec3(body.getMassCenter())
        rows.append({"body": body.getName(), "mass_kg": float(body.getMass()),
                     **{f"com_{a}_m": v for a, v in zip("xyz", com)},
                     **{f"inertia_{a}_kg_m2": v for a, v in zip(("xx", "yy", "zz"), moments)},
                     **{f"inertia_{a}_kg_m2": v for a, v in zip(("xy", "xz", "yz"), products)}})
    return pd.DataFrame(rows)


def tensor(row) -> np.ndarray:
    """The 3 x 3 inertia tensor of a :func:`read_osim_bodies` row."""
    xx, yy, zz, xy, xz, yz = (row[f"inertia_{a}_kg_m2"] for a in ("xx", "yy", "zz", "xy", "xz", "yz"))
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], float)

"""Virtual markers: points fixed on an OpenSim model's bodies, moved by an OpenSim motion and
located by OpenSim itself, so another model's bird can be retargeted onto ours by the same
inverse kinematics as real markers.

A placements table (``name``, ``body`` (an OpenSim body), ``pos_x_m``, ``pos_y_m``,
``pos_z_m`` in that body's frame, ``basis``) says where each of our markers sits on the
OpenSim model. ``placements_from_osim`` derives the paper's 14-marker set for a bird leg
model with a pelvis (Rankin et al. 2016): the joint centres (hip, knee, ankle, mtp: the
origins of each joint's child frame), the toe at a given point of the pes, and the trunk
markers where our marker set puts them on our trunk, mapped into the pelvis's frame through
a rigid fit of the two frames (``trunk_frame``: for Rankin's model the fit of the shared pelvis
attachments, whose frame is pitched 28.65 degrees from our trunk's). Without a fit they sit at
the pelvis's centre of mass plus our offsets, turned from our z-up axes into OpenSim's y-up
axes, which assumes the frames turned alike (the placements before 2026-12-20, whose retarget
had its trunk 20.8 degrees from Rankin's pelvis). The head is left out: such a model has none.
``osim_virtual_markers`` then places them for every frame of a motion (``.mot``, angles
converted as its header says) with ``Body.findStationLocationInGround``; positions are
turned to z up (OpenSim's y up) and in m. opensim is imported lazily.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from workbench.errors import WorkbenchError
from workbench.kinematics import Y_UP_TO_Z_UP, turned_to_z_up
from workbench.mocap.marker_files import MarkerData
from workbench.mocap.markers import MARKER_COLUMNS, load_markers
from workbench.osim_files import load_osim, quiet_opensim, read_mot, vec3

TRUNK_OFFSETS_M = {"spine": (0.0, 0.0, 0.25), "r_breast": (0.25, -0.15, 0.0),
                   "l_breast": (0.25, 0.15, 0.0)}
"""As in ``markers.marker_rows``: from the trunk's centre of mass, in our axes."""


def _joint_child_origin(model, state, joint) -> tuple[str, np.ndarray]:
    frame = joint.getChildFrame()
    body = frame.findBaseFrame()
    return body.getName(), vec3(frame.findTransformBetween(state, body).p())


def placements_from_osim(osim_path: Path | str, joints: dict[str, str], trunk_body: str,
                         toe: dict[str, tuple[str, tuple[float, float, float]]],
                         trunk_frame: tuple[np.ndarray, np.ndarray] | None = None,
                         markers: pd.DataFrame | None = None) -> pd.DataFrame:
    """Placements (module docstring): ``joints`` maps our joint-centre markers (``r_hip``...)
    to OpenSim joint names, ``toe`` our toe markers to (body, point in its frame, m).

    ``trunk_frame`` (rotation (3, 3), shift (3,), m): a point p of ``trunk_body``'s frame (its
    own axes) lies at ``rotation @ p + shift`` in our trunk's frame, e.g. the rigid fit of the
    two models' shared pelvis attachments (``workbench.kinematics.rigid_fit``). The trunk
    markers are then our markers table's (``markers``; default ``specs/markers.csv``) mapped
    back through it: the same points of the bird on both models. None: ``trunk_body``'s
    centre of mass plus ``TRUNK_OFFSETS_M`` with the axes renamed, which assumes the two
    frames turned alike."""
    model = load_osim(osim_path)
    state = model.initSystem()
    rows = []
    trunk = model.getBodySet().get(trunk_body)
    centre = vec3(trunk.getMassCenter())
    if trunk_frame is not None:
        ours = (load_markers() if markers is None else markers).set_index("name")
    for name, offset in TRUNK_OFFSETS_M.items():
        if trunk_frame is None:
            rows.append((name, trunk_body, centre + Y_UP_TO_Z_UP.T @ np.array(offset),
                         f"{trunk_body} centre of mass + {offset} m (our axes)"))
            continue
        rotation, shift = (np.asarray(v, float) for v in trunk_frame)
        point = ours.loc[name, ["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)
        rows.append((name, trunk_body, rotation.T @ (point - shift),
                     "our trunk marker, through the trunk frame fit"))
    for name, joint in joints.items():
        body, origin = _joint_child_origin(model, state, model.getJointSet().get(joint))
        rows.append((name, body, origin, f"joint {joint} centre (child frame origin)"))
    for name, (body, point) in toe.items():
        rows.append((name, body, np.array(point, float), "toe point on the pes"))
    return pd.DataFrame([{"name": n, "body": b, "pos_x_m": float(p[0]), "pos_y_m": float(p[1]),
                          "pos_z_m": float(p[2]), "basis": basis} for n, b, p, basis in rows],
                        columns=MARKER_COLUMNS)


def osim_virtual_markers(osim_path: Path | str, motion_path: Path | str,
                         placements: pd.DataFrame) -> tuple[MarkerData, list[str]]:
    """The placed markers over every frame of the motion, located by OpenSim (m, z up), and
    one line per motion column the model has no coordinate for (left out)."""
    opensim = quiet_opensim()
    opensim_model = load_osim(osim_path)
    state = opensim_model.initSystem()
    known = {opensim_model.getBodySet().get(i).getName()
             for i in range(opensim_model.getBodySet().getSize())}
    unknown = sorted(set(placements.body) - known)
    if unknown:
        raise WorkbenchError(f"placements name bodies {unknown} that {Path(osim_path).name} lacks; "
                             f"its bodies: {', '.join(sorted(known))}")
    coordinates = opensim_model.getCoordinateSet()
    names = [coordinates.get(i).getName() for i in range(coordinates.getSize())]
    slides = {n for n in names if coordinates.get(n).getMotionType() == 2}  # translational
    motion = read_mot(motion_path, slides)
    notes = [f"{motion_path}: column {c} is no coordinate of {Path(osim_path).name}; left out"
             for c in motion.columns if c != "time_s" and c not in names]
    bodies = [opensim_model.getBodySet().get(b) for b in placements.body]
    stations = [opensim.Vec3(*row) for row in
                placements[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)]
    positions = np.empty((len(motion), len(placements), 3))
    columns = [c for c in motion.columns if c in names]
    for frame, row in enumerate(motion[columns].to_numpy(float)):
        for name, value in zip(columns, row):
            coordinates.get(name).setValue(state, float(value), False)
        opensim_model.realizePosition(state)
        for k, (body, station) in enumerate(zip(bodies, stations)):
            positions[frame, k] = vec3(body.findStationLocationInGround(state, station))
    step = float(np.median(np.diff(motion["time_s"].to_numpy(float))))
    marker_data = MarkerData(tuple(placements.name), turned_to_z_up(positions, "y"), 1.0 / step,
                             str(motion_path))
    return marker_data, notes

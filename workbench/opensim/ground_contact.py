"""Ground contact for an imported model, placed from its measured ground forces
(``ostrich-import contact``).

An OpenSim model usually has no contact geometry: its ground forces are applied
as ExternalLoads at measured centres of pressure (COP). To let such a model
stand and walk in MuJoCo, this step adds to a copy of its specs

* a floor: a plane through the ground origin, its normal against gravity;
* on each loaded foot body, two contact spheres of radius R (default 0.02 m):
  one where the COP lies at touch-down (the heel) and one where it lies at
  toe-off (the toe), averaged over the stance phases. Each sphere's centre
  is R above the COP at that instant, expressed in the foot's frame through
  the motion's kinematics, so the sphere touches the floor where the force
  plate measured the force.

A foot counts as loaded where its force along the up direction exceeds
``LOADED_FRACTION`` of body weight: under small loads a force plate's COP is
unreliable (at 5 % of body weight the walk's and the run's touch-down points
part by 14 cm, at 20 % by 7 cm). The spheres carry no mass. Units: m, N.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.build.builder import build_model
from workbench.build.schema import SPEC_TABLES
from workbench.build.source import load_source
from workbench.build.tables import csv_text, validate_frame
from workbench.clips import motion_clip
from workbench.config import GivenModel, option, path_field
from workbench.errors import WorkbenchError, said
from workbench.kinematics import turned_to_z_up, up_direction
from workbench.osim_files import OsimError, read_mot
from workbench.outputs import FORCE_HELP, check_new_output, replace_directory
from workbench.tables import read_csv

LOADED_FRACTION = 0.2
"""Load (fraction of body weight) above which a foot's centre of pressure is used."""


@dataclass
class FootLoad:
    """One ExternalForce of an OpenSim ExternalLoads file."""

    body: str
    force: str
    """Column prefix of the force (e.g. ``ground_force_v``: columns ``…vx``, ``…vy``, ``…vz``)."""
    point: str
    """Column prefix of the point of application (``ground_force_p``)."""
    torque: str = ""
    """Column prefix of the free torque (``ground_torque_``; empty: none)."""


@dataclass
class FootContact:
    """The contact spheres found for one foot, in its body frame (m)."""

    body: str
    heel_m: np.ndarray
    toe_m: np.ndarray
    events: int
    """Touch-downs and toe-offs the spheres are averaged over."""
    cop_travel_m: float
    """Mean distance the COP moves over the floor from touch-down to toe-off (NaN: the
    record holds no whole stance)."""


def read_external_loads(path: Path | str) -> tuple[list[FootLoad], Path]:
    """The foot loads of an OpenSim ExternalLoads XML file and the data file it names."""
    path = Path(path)
    if not path.is_file():
        raise OsimError(f"{path}: file not found")
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, UnicodeError, ValueError, LookupError) as error:
        raise OsimError(f"{path}: not an XML file ({said(error)})") from None
    loads = []
    for element in root.iter("ExternalForce"):
        text = {child.tag: (child.text or "").strip() for child in element}
        for frame in ("force_expressed_in_body", "point_expressed_in_body"):
            if text.get(frame, "ground") != "ground":
                raise OsimError(f"{path}: ExternalForce on {text.get('applied_to_body')!r} has "
                                f"{frame} {text[frame]!r}; only 'ground' is supported")
        missing = [tag for tag in ("applied_to_body", "force_identifier", "point_identifier")
                   if not text.get(tag)]
        if missing:
            raise OsimError(f"{path}: an ExternalForce has no {missing[0]}")
        loads.append(FootLoad(text["applied_to_body"], text["force_identifier"],
                              text["point_identifier"], text.get("torque_identifier", "")))
    datafile = root.findtext(".//datafile")
    if not loads or not datafile:
        raise OsimError(f"{path}: no ExternalForce with a datafile; not an ExternalLoads file")
    return loads, path.parent / datafile.strip()


def _columns(forces: pd.DataFrame, prefix: str, source: Path) -> np.ndarray:
    names = [f"{prefix}{axis}" for axis in "xyz"]
    missing = [n for n in names if n not in forces.columns]
    if missing:
        raise OsimError(f"{source}: no column {missing[0]!r}")
    return forces[names].to_numpy(float)


def stance_events(stance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames of touch-down (first stance frame) and toe-off (last stance frame) that the
    record shows: a stance already under way at its start has no touch-down, one still
    under way at its end no toe-off."""
    change = np.diff(np.concatenate([[0], stance.astype(int), [0]]))
    starts, ends = np.flatnonzero(change == 1), np.flatnonzero(change == -1) - 1
    return starts[starts > 0], ends[ends < len(stance) - 1]


def foot_contacts(model: mujoco.MjModel, qpos: np.ndarray, forces: pd.DataFrame,
                  loads: list[FootLoad], radius_m: float, source: Path) -> list[FootContact]:
    """Heel and toe spheres per loaded foot; ``qpos`` (frames, nq) at the rows of ``forces``."""
    up = up_direction(model)
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    data, contacts = mujoco.MjData(model), []
    for load in loads:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, load.body)
        if body < 0:
            raise OsimError(f"{source}: the model has no body {load.body!r}")
        force, point = _columns(forces, load.force, source), _columns(forces, load.point, source)
        touchdowns, toe_offs = stance_events(force @ up > LOADED_FRACTION * weight)
        if not len(touchdowns) or not len(toe_offs):
            raise OsimError(f"{source}: {load.body} needs a touch-down and a toe-off in the "
                            f"record ({len(touchdowns)} and {len(toe_offs)} found)")

        def local(frames, point=point, body=body):
            centres = []
            for frame in frames:
                data.qpos[:] = qpos[frame]
                mujoco.mj_kinematics(model, data)
                centre = point[frame] + radius_m * up
                centres.append(data.xmat[body].reshape(3, 3).T @ (centre - data.xpos[body]))
            return np.mean(centres, axis=0)

        travel = [np.linalg.norm(point[off] - point[down]) for down in touchdowns
                  for off in toe_offs[toe_offs > down][:1]]
        contacts.append(FootContact(load.body, local(touchdowns), local(toe_offs),
                                    len(touchdowns) + len(toe_offs),
                                    float(np.mean(travel)) if travel else float("nan")))
    return contacts


def floor_quaternion(up: np.ndarray) -> np.ndarray:
    """The rotation (w, x, y, z) that turns a plane's normal (its z axis) onto ``up``."""
    z = np.array([0.0, 0.0, 1.0])
    axis, cosine = np.cross(z, up), float(np.dot(z, up))
    if np.linalg.norm(axis) < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if cosine > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    angle = np.arccos(np.clip(cosine, -1.0, 1.0))
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


FLOOR_SIZE_M = (20.0, 20.0, 0.1)
CONTACT = dict(condim=3, priority=0, friction=(1.0, 0.005, 0.0001), solref=(0.02, 1.0),
               solimp=(0.9, 0.95, 0.001, 0.5, 2.0), solmix=1.0, margin=0.0, gap=0.0,
               material="", mass_kg=float("nan"), density_kg_m3=0.0, mesh="", variants="*")
"""Contact settings of the added geoms (MuJoCo's defaults, Coulomb friction 1.0)."""


def contact_rows(model: mujoco.MjModel, contacts: list[FootContact],
                 radius_m: float) -> list[dict]:
    """geoms.csv rows: the floor, then each foot's heel and toe spheres. Feet collide with the
    floor only (contype 1, conaffinity 0 against the floor's 1/1)."""
    up = up_direction(model)
    w, x, y, z = (float(v) for v in floor_quaternion(up))
    rows = [dict(CONTACT, name="floor", body="world", type="plane", size_m=FLOOR_SIZE_M,
                 pos_x_m=0.0, pos_y_m=0.0, pos_z_m=0.0, quat_w=w, quat_x=x, quat_y=y, quat_z=z,
                 contype=1, conaffinity=1, group=0, rgba=(0.5, 0.5, 0.5, 1.0))]
    for contact in contacts:
        for part, position in (("heel", contact.heel_m), ("toe", contact.toe_m)):
            rows.append(dict(CONTACT, name=f"{contact.body}_{part}", body=contact.body,
                             type="sphere", size_m=(radius_m, 0.0, 0.0), pos_x_m=float(position[0]),
                             pos_y_m=float(position[1]), pos_z_m=float(position[2]), quat_w=1.0, quat_x=0.0,
                             quat_y=0.0, quat_z=0.0, contype=1, conaffinity=0, group=0,
                             rgba=(0.8, 0.3, 0.2, 1.0)))
    return rows


@dataclass
class MeasuredLoads:
    """Measured ground loads at a clip's frames, the feet in the order asked for; every
    array (frames, feet, 3), world (ground) frame."""

    forces: np.ndarray
    """N, the ground's force on each foot (zero while the foot is off the plates)."""
    points: np.ndarray
    """m, where it acts (the centre of pressure)."""
    moments: np.ndarray
    """N m, the free moment about that point."""


def measured_ground_loads(path: Path | str, feet, frames: int, timestep_s: float,
                          start_s: float | None = None, up: str = "") -> MeasuredLoads:
    """The ground loads of an OpenSim ExternalLoads file (``path``: forces, centres of
    pressure and free torques, all in ground) at ``frames`` clip frames ``timestep_s`` (s)
    apart, the first at ``start_s`` of the data file's clock (None: its first time), for
    the bodies ``feet`` (a load's body matched by name, then ignoring case: ``R_pes`` loads
    ``r_pes``); a foot the file does not load gets none. ``up`` "y": the record is y-up
    (OpenSim's convention) and the model z-up, so every vector is turned by
    ``workbench.kinematics.Y_UP_TO_Z_UP``; "" or "z": as recorded. The record must cover the
    clip's time span."""
    if up not in ("", "y", "z"):
        raise WorkbenchError(f"up must be 'y' or 'z', got {up!r}")
    loads, datafile = read_external_loads(path)
    data = read_mot(datafile, angles=False)
    start = float(data["time_s"].iloc[0]) if start_s is None else float(start_s)
    times = start + timestep_s * np.arange(frames)
    span = data["time_s"].iloc[0], data["time_s"].iloc[-1]
    if times[0] < span[0] - 1e-9 or times[-1] > span[1] + 1e-9:
        raise OsimError(f"{datafile}: the forces cover {span[0]:g}-{span[1]:g} s, the clip "
                        f"{times[0]:g}-{times[-1]:g} s")
    sampled = resampled_forces(data, times)
    arrays = [np.zeros((frames, len(feet), 3)) for _ in range(3)]
    for load in loads:
        foot = _loaded_foot(load.body, list(feet), path)
        for array, prefix in zip(arrays, (load.force, load.point, load.torque)):
            if prefix:
                array[:, foot] = turned_to_z_up(_columns(sampled, prefix, datafile), up or "z")
    return MeasuredLoads(*arrays)


def _loaded_foot(body: str, feet: list[str], path) -> int:
    """Index in ``feet`` of the load's ``body``: by name, else the one name equal ignoring case."""
    if body in feet:
        return feet.index(body)
    same = [index for index, foot in enumerate(feet) if foot.lower() == body.lower()]
    if len(same) != 1:
        raise OsimError(f"{path}: loads {body}, not among the feet {', '.join(feet)}")
    return same[0]


def resampled_forces(forces: pd.DataFrame, times: np.ndarray) -> pd.DataFrame:
    """Every column of ``forces`` linearly interpolated at ``times`` (s)."""
    source = forces["time_s"].to_numpy(float)
    return pd.DataFrame({name: np.interp(times, source, forces[name].to_numpy(float))
                         for name in forces.columns})


@dataclass
class ContactImportConfig(GivenModel):
    """What ``ostrich-import contact`` reads and where it writes the specs with contact."""

    path: Path = path_field("OpenSim ExternalLoads file (.xml) naming the loaded feet and its "
                            "ground-force data file", positional=True)
    motion: Path | None = path_field("OpenSim motion (.mot) recorded with those forces", required=True)
    out: Path | None = path_field("new specs folder: a copy of --specs with the floor and foot "
                                  "spheres added (not overwritten)", required=True)
    force: bool = option(FORCE_HELP, False)
    radius_m: float = option("radius of each foot contact sphere, m (a toe pad)", 0.02)


def run_contact_import(config: ContactImportConfig) -> list[FootContact]:
    """Write a copy of ``config.specs`` with a floor and heel/toe spheres (module docstring)."""
    if None in (config.motion, config.tables, config.specs, config.out):
        raise WorkbenchError("give --motion, --tables, --specs (the model) and --out (new specs)")
    if not config.radius_m > 0:
        raise WorkbenchError(f"--radius-m must be positive, got {config.radius_m}")
    check_new_output(config.out, directory=True, force=config.force)
    model = build_model("full", load_source(config.tables, config.specs))
    loads, datafile = read_external_loads(config.path)
    slides = {model.joint(i).name for i in range(model.njnt)
              if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE}
    step = float(np.median(np.diff(read_mot(datafile, angles=False)["time_s"])))
    clip = motion_clip(model, read_mot(config.motion, slides), "contact", step)
    times = read_mot(config.motion, slides)["time_s"].iloc[0] + step * np.arange(clip.frames)
    forces = resampled_forces(read_mot(datafile, angles=False), times)
    contacts = foot_contacts(model, clip.qpos, forces, loads, config.radius_m, datafile)
    geoms = Path(config.specs) / "geoms.csv"
    rows = validate_frame(read_csv(geoms), SPEC_TABLES["geoms"], str(geoms))
    clash = {r["name"] for r in rows} & {r["name"] for r in contact_rows(model, contacts, 0.1)}
    if clash:
        raise WorkbenchError(f"{geoms}: already has geoms {sorted(clash)}; contact was added before?")
    files = {Path(config.out) / f.relative_to(config.specs): f.read_bytes()
             for f in Path(config.specs).rglob("*") if f.is_file()}
    files[Path(config.out) / "geoms.csv"] = csv_text(
        rows + contact_rows(model, contacts, config.radius_m), SPEC_TABLES["geoms"])
    replace_directory(config.out, files, marker="geoms.csv", force=config.force)
    return contacts

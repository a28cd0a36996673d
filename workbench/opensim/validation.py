"""Validation of a model held in both MuJoCo and OpenSim (imported or exported) against
OpenSim's own computation.

At the same coordinate values, OpenSim (``opensim`` package) and MuJoCo (the
converted model) give body origins in ground, muscle–tendon lengths and moment
arms about every coordinate. Moment arms follow OpenSim's sign convention
(``-dL/dq``; MuJoCo's ``-ten_J``). Lengths in m, moment arms in m per rad (per m
for translations). OpenSim's moment arm about a coordinate that cannot move a muscle's path
(``workbench.opensim.crossings``) is its structural 0, not asked of OpenSim; MuJoCo's is
computed about every coordinate, so a converted path that depends on such a coordinate shows.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd

from workbench.figures import png_bytes
from workbench.kinematics import apply_joint_couplings, coupled_tendon_jacobian
from workbench.opensim.crossings import crossed_coordinates
from workbench.osim_files import load_osim

MOMENT_ARM_FLOOR_M = 1e-4  # a coordinate is crossed where a moment arm exceeds this anywhere
JUMP_M, STEADY_M = 0.02, 0.005  # a jump of OpenSim's path between frames, while MuJoCo's is steady


def random_poses(osim_model, coordinates: list[str], count: int, seed: int = 0) -> pd.DataFrame:
    """``count`` poses, each coordinate uniform in its OpenSim range (clipped to ±π), rad or m;
    translations of a free root stay at 0."""
    rng = np.random.default_rng(seed)
    values = {}
    coordinate_set = osim_model.getCoordinateSet()
    for name in coordinates:
        coordinate = coordinate_set.get(name)
        if coordinate.getMotionType() == 2:  # translational: keep the root still
            values[name] = np.zeros(count)
            continue
        low, high = max(coordinate.getRangeMin(), -np.pi), min(coordinate.getRangeMax(), np.pi)
        values[name] = rng.uniform(low, high, count)
    return pd.DataFrame(values)


def _mujoco_pose(model, data, pose: pd.Series) -> None:
    data.qpos[:] = 0.0
    for name, value in pose.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    apply_joint_couplings(model, data.qpos)
    mujoco.mj_fwdPosition(model, data)


def _opensim_pose(osim_model, state, pose: pd.Series) -> None:
    coordinates = osim_model.getCoordinateSet()
    for name, value in pose.items():
        coordinates.get(name).setValue(state, float(value), False)
    osim_model.realizePosition(state)


def opensim_lengths(osim_model, poses: pd.DataFrame, muscles: list[str]) -> np.ndarray:
    """OpenSim's muscle-tendon lengths (m), (poses, muscles), at each pose (coordinate columns)."""
    state = osim_model.initSystem()
    paths = [osim_model.getMuscles().get(name).getGeometryPath() for name in muscles]
    lengths = np.empty((len(poses), len(muscles)))
    for row, (_, pose) in enumerate(poses.iterrows()):
        _opensim_pose(osim_model, state, pose)
        lengths[row] = [path.getLength(state) for path in paths]
    return lengths


def mujoco_lengths(model: mujoco.MjModel, poses: pd.DataFrame, muscles: list[str]) -> np.ndarray:
    """The converted model's lengths (m) of the muscles' tendons, (poses, muscles)."""
    data = mujoco.MjData(model)
    tendons = [model.actuator_trnid[model.actuator(name).id, 0] for name in muscles]
    lengths = np.empty((len(poses), len(muscles)))
    for row, (_, pose) in enumerate(poses.iterrows()):
        _mujoco_pose(model, data, pose)
        lengths[row] = data.ten_length[tendons]
    return lengths


def compare(osim_model, model: mujoco.MjModel, poses: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per pose and body: origin distance (m); per muscle and coordinate: length and moment
    arm, OpenSim and MuJoCo side by side (long tables)."""
    state = osim_model.initSystem()
    data = mujoco.MjData(model)
    bodies = [b for b in osim_model.getBodySet()]
    muscles = [m for m in osim_model.getMuscles()]
    dofs = {name: model.jnt_dofadr[model.joint(name).id] for name in poses.columns}
    crossed = crossed_coordinates(osim_model)
    body_rows, muscle_rows = [], []
    for index, pose in poses.iterrows():
        _opensim_pose(osim_model, state, pose)
        _mujoco_pose(model, data, pose)
        for body in bodies:
            ours = data.xpos[model.body(body.getName()).id]
            theirs = body.getPositionInGround(state)
            theirs = np.array([theirs.get(i) for i in range(3)])
            body_rows.append({"pose": index, "body": body.getName(),
                              "error_m": float(np.linalg.norm(ours - theirs))})
        jacobian = coupled_tendon_jacobian(model, data)
        for muscle in muscles:
            tendon = model.actuator_trnid[model.actuator(muscle.getName()).id, 0]
            path = muscle.getGeometryPath()
            row = {"pose": index, "muscle": muscle.getName(),
                   "opensim_length_m": path.getLength(state),
                   "mujoco_length_m": float(data.ten_length[tendon])}
            for name, dof in dofs.items():
                coordinate = osim_model.getCoordinateSet().get(name)
                row[f"opensim_arm:{name}"] = path.computeMomentArm(state, coordinate) \
                    if name in crossed[muscle.getName()] else 0.0
                row[f"mujoco_arm:{name}"] = float(-jacobian[tendon, dof])
            muscle_rows.append(row)
    return pd.DataFrame(body_rows), pd.DataFrame(muscle_rows)


def opensim_jumps(opensim_m: np.ndarray, mujoco_m: np.ndarray) -> np.ndarray:
    """Which frames of a motion (in order) lie inside a jump of OpenSim's own path: its length
    changes by more than ``JUMP_M`` between two frames while MuJoCo's changes by less than
    ``STEADY_M`` (OpenSim's wrapping failing, e.g. over a torus), until it jumps back. A frame
    is flagged where the sum of such jumps up to it is ``JUMP_M / 2`` from its median over the
    motion (so a motion that starts inside a jump is read the right way round)."""
    opensim_change, mujoco_change = np.diff(opensim_m), np.diff(mujoco_m)
    jumps = np.where((np.abs(opensim_change) > JUMP_M) & (np.abs(mujoco_change) < STEADY_M),
                     opensim_change, 0.0)
    offset = np.concatenate([[0.0], np.cumsum(jumps)])
    return np.abs(offset - np.median(offset)) > JUMP_M / 2


def summarise(muscles: pd.DataFrame, ordered: bool = False) -> pd.DataFrame:
    """Per muscle: RMS and max length error (mm), and over its crossed coordinates the RMS and
    max moment-arm error (mm), with the worst coordinate. ``ordered`` (the poses are a motion's
    frames in order): also the frames inside jumps of OpenSim's own path
    (:func:`opensim_jumps`) and the RMS length error outside them."""
    rows = []
    for name, group in muscles.groupby("muscle", sort=False):
        length = 1000 * (group.mujoco_length_m - group.opensim_length_m)
        row = {"muscle": name, "length_rms_mm": float(np.sqrt((length ** 2).mean())),
               "length_max_mm": float(length.abs().max())}
        if ordered:
            inside = opensim_jumps(group.opensim_length_m.to_numpy(),
                                   group.mujoco_length_m.to_numpy())
            row["opensim_jump_frames"] = int(inside.sum())
            row["length_rms_mm_outside_jumps"] = float(np.sqrt((length[~inside] ** 2).mean()))
        worst, worst_value, errors = "", 0.0, []
        for column in [c for c in group.columns if c.startswith("opensim_arm:")]:
            coordinate = column.split(":", 1)[1]
            theirs, ours = group[column], group[f"mujoco_arm:{coordinate}"]
            if max(theirs.abs().max(), ours.abs().max()) < MOMENT_ARM_FLOOR_M:
                continue
            error = 1000 * (ours - theirs)
            errors.append(error.to_numpy())
            if error.abs().max() > worst_value:
                worst, worst_value = coordinate, float(error.abs().max())
        every = np.concatenate(errors) if errors else np.zeros(1)
        row.update({"moment_arm_rms_mm": float(np.sqrt((every ** 2).mean())),
                    "moment_arm_max_mm": float(np.abs(every).max()), "worst_coordinate": worst,
                    "crossed_coordinates": len(errors)})
        rows.append(row)
    return pd.DataFrame(rows)


def validation_report(osim_path, model: mujoco.MjModel, coordinates: list[str],
                      motions: dict[str, pd.DataFrame], random_count: int, seed: int = 0,
                      notes: list[str] = ()):
    """Per muscle and pose set (each motion, and ``random_count`` random poses): length and
    moment-arm errors against OpenSim (:func:`summarise`), the worst body-origin error, the
    import's approximations on the muscle's path (``notes`` naming it or its wrap objects: the
    reason a muscle is off), and a figure (PNG bytes)."""
    osim_model = load_osim(osim_path)
    reasons = path_approximations(osim_model, notes)
    sets = {name: frame[coordinates] for name, frame in motions.items()}
    if random_count:
        sets[f"random in the coordinate ranges ({random_count})"] = random_poses(
            osim_model, coordinates, random_count, seed)
    if random_count and motions:
        every = pd.concat(list(sets.values())[:len(motions)])
        rng = np.random.default_rng(seed + 1)
        sets[f"random within the motions ({random_count})"] = pd.DataFrame(
            {c: rng.uniform(every[c].min(), every[c].max(), random_count) for c in coordinates})
    tables = []
    for name, poses in sets.items():
        bodies, muscles = compare(osim_model, model, poses)
        table = summarise(muscles, ordered=name in motions)
        table.insert(0, "poses", name)
        table["body_origin_error_max_m"] = float(bodies.error_m.max())
        table["approximations"] = table.muscle.map(reasons).fillna("")
        tables.append(table)
    table = pd.concat(tables, ignore_index=True)
    return table, _figure(table)


def path_approximations(osim_model, notes) -> dict[str, str]:
    """Per muscle, the import's notes about its path: those naming the muscle or one of the
    wrap objects on its path (an ellipsoid's stand-in, a torus left out, a moving point fixed)."""
    found = {}
    for muscle in osim_model.getMuscles():
        name, wraps = muscle.getName(), muscle.getGeometryPath().getWrapSet()
        keys = [f"muscle {name!r}"] + [f"wrap {wraps.get(i).getWrapObjectName()!r}"
                                       for i in range(wraps.getSize())]
        found[name] = "; ".join(note for note in notes if any(key in note for key in keys))
    return found


def _figure(table: pd.DataFrame) -> bytes:
    
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = list(dict.fromkeys(table.poses))
    muscles = list(dict.fromkeys(table.muscle))
    x = np.arange(len(muscles))
    width = 0.8 / len(sets)
    fig, axes = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    for k, name in enumerate(sets):
        rows = table[table.poses == name].set_index("muscle").reindex(muscles)
        axes[0].bar(x + k * width, rows.length_rms_mm, width, label=name)
        axes[1].bar(x + k * width, rows.moment_arm_rms_mm, width, label=name)
    for axis, what in zip(axes, ("length", "moment arm")):
        axis.set_yscale("symlog", linthresh=1.0)
        axis.axhline(1.0, color="green", lw=0.8, ls="--")
        axis.axhline(5.0, color="orange", lw=0.8, ls="--")
        axis.set_ylabel(f"{what} RMS error (mm)")
    axes[0].legend(fontsize=8)
    axes[1].set_xticks(x + 0.4 - width / 2, muscles, rotation=70, fontsize=8)
    fig.suptitle("MuJoCo vs OpenSim, same model: muscle-tendon lengths and moment arms "
                 "(goals: 1 mm without wrapping, 5 mm with)")
    fig.tight_layout()
    return png_bytes(fig)

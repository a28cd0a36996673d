"""Another order for a body's hinges: the same joint, parametrised differently.

A body turned by three hinges about its own x, y and z axes (the published ostrich's hips: x, y, z
in that order) reaches the same orientations in any order of the three, but its angles mean
different things, its limits bound a different set of orientations, and its gimbal lock sits
elsewhere: a hip that flexes by its middle hinge (x, y, z) locks at 90 degrees of flexion, where
a running bird's femur is; flexion first (y, x, z, as OpenSim's hips turn) locks at 90 degrees
of abduction instead.

:func:`with_hinge_order` gives a copy of a :class:`~workbench.build.source.ModelSource` whose
``joints`` table lists the named bodies' hinges in a new order (and, optionally, new limits);
everything else, muscles included, is unchanged, so the built model has the same bodies, paths
and actuators. :func:`workbench.kinematics.reordered_qpos` converts joint positions between the
two parametrisations, orientation for orientation.
"""

from __future__ import annotations

from fnmatch import fnmatch
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import yaml

from workbench.build.source import ModelSource
from workbench.errors import TableError, WorkbenchError
from workbench.outputs import write_files_atomically


def with_hinge_order(source: ModelSource, orders: dict[str, tuple[str, ...]],
                     ranges: dict[str, tuple[float, float]] | None = None) -> ModelSource:
    """A copy of ``source`` with each body's hinges in ``orders`` (body name -> its joints'
    names, first applied first), and the joint limits in ``ranges`` (joint name -> (low, high),
    rad) replaced. A body's order must name each of its joints once, in every variant that has
    them; raises ValueError naming the body or joint otherwise."""
    moved = source.copy()
    joints = moved.tables["joints"]
    for body, order in orders.items():
        rows = joints.index[joints.body == body].tolist()
        if not rows:
            raise WorkbenchError(f"with_hinge_order: no joints on body {body!r}")
        names = joints.loc[rows, "name"].tolist()
        if sorted(names) != sorted(order) or len(set(order)) != len(order):
            raise WorkbenchError(f"with_hinge_order: body {body!r} has the joints "
                                 f"{', '.join(names)}; the order {', '.join(order)} must name each once")
        if any(joints.loc[rows, "type"] != "hinge"):
            raise WorkbenchError(f"with_hinge_order: body {body!r} has joints other than hinges")
        if joints.loc[rows, "variants"].nunique() != 1:
            raise WorkbenchError(f"with_hinge_order: body {body!r}'s joints belong to different "
                                 "variants; reorder them in the tables instead")
        index = joints.index.tolist()
        label = dict(zip(names, rows))
        for position, name in zip(sorted(rows), order):
            index[position] = label[name]
        joints = moved.tables["joints"] = joints.loc[index].reset_index(drop=True)
    for name, (low, high) in (ranges or {}).items():
        row = joints.index[joints.name == name]
        if len(row) == 0:
            raise WorkbenchError(f"with_hinge_order: no joint {name!r} to give a range")
        if not low < high:
            raise WorkbenchError(f"with_hinge_order: joint {name!r}'s range {low}…{high} is empty")
        joints.loc[row, ["range_lo", "range_hi"]] = [low, high]
        joints.loc[row, "limited"] = "true"
    return moved


def _welded_frame(body: pd.Series, hinges: pd.DataFrame, pose: dict[str, float]):
    """Position and quaternion, in the parent's frame, of ``body`` with its ``hinges`` turned
    to ``pose`` (joint -> qpos, rad; absent: the joint's ref), as MuJoCo's kinematics turn
    them: each hinge in order about its axis through its anchor, by qpos - ref."""
    position = body[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)
    quaternion = body[["quat_w", "quat_x", "quat_y", "quat_z"]].to_numpy(float)
    quaternion = quaternion / np.linalg.norm(quaternion)
    for _, hinge in hinges.iterrows():
        anchor_local = hinge[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)
        anchor, turned, turn = np.zeros(3), np.zeros(4), np.zeros(4)
        mujoco.mju_rotVecQuat(anchor, anchor_local, quaternion)
        anchor += position
        axis = hinge[["axis_x", "axis_y", "axis_z"]].to_numpy(float)
        angle = float(pose.get(hinge["name"], hinge["ref"])) - float(hinge["ref"])
        mujoco.mju_axisAngle2Quat(turn, axis / np.linalg.norm(axis), angle)
        mujoco.mju_mulQuat(turned, quaternion, turn)
        offset = np.zeros(3)
        mujoco.mju_rotVecQuat(offset, anchor_local, turned)
        position, quaternion = anchor - offset, turned
    return position, quaternion


def with_fixed_bodies(source: ModelSource, bodies: list[str],
                      muscle_groups: list[str] | None = None,
                      pose: dict[str, float] | None = None) -> ModelSource:
    """A copy of ``source`` whose bodies matching ``bodies`` (names or fnmatch patterns, e.g.
    ``vertebra*``) have no joints: each is welded to its parent where its hinges at ``pose``
    (joint -> qpos, rad; absent joints at their ``ref``, the reference pose) put it; and whose
    muscles are only those of ``muscle_groups`` (None: all), with their path points and wraps.
    ValueError naming the pattern, joint or group that matches nothing."""
    fixed, pose = source.copy(), dict(pose or {})
    joints, muscles = fixed.tables["joints"], fixed.tables["muscles"]
    for pattern in bodies:
        if not joints.body.map(lambda body, pattern=pattern: fnmatch(body, pattern)).any():
            raise WorkbenchError(f"fixed_bodies: {pattern!r} matches no body with joints")
    welded = joints.body.map(lambda body: any(fnmatch(body, p) for p in bodies))
    unknown = sorted(set(pose) - set(joints.name[welded]))
    if unknown:
        raise WorkbenchError(f"fixed_pose_rad: {', '.join(unknown)} is not a joint of a fixed body")
    if (joints.type[welded] != "hinge").any():
        raise WorkbenchError("fixed_bodies: only bodies turned by hinges can be fixed")
    table = fixed.tables["bodies"]
    for body in joints.body[welded].unique():
        row = table.index[table.name == body]
        position, quaternion = _welded_frame(table.loc[row[0]],
                                             joints[welded & (joints.body == body)], pose)
        table.loc[row, ["pos_x_m", "pos_y_m", "pos_z_m"]] = position
        table.loc[row, ["quat_w", "quat_x", "quat_y", "quat_z"]] = quaternion
    fixed.tables["joints"] = joints[~welded].reset_index(drop=True)
    if muscle_groups is not None:
        unknown = sorted(set(muscle_groups) - set(muscles.group))
        if unknown:
            raise WorkbenchError(f"muscle_groups: no muscle group {', '.join(unknown)} (the tables "
                                 f"have {', '.join(sorted(set(muscles.group)))})")
        kept = set(muscles.name[muscles.group.isin(muscle_groups)])
        fixed.tables["muscles"] = muscles[muscles.name.isin(kept)].reset_index(drop=True)
        for table in ("path_points", "wrapping"):
            rows = fixed.tables[table]
            fixed.tables[table] = rows[rows.muscle.isin(kept)].reset_index(drop=True)
    return fixed


DERIVED_KEYS = {"model_name", "base", "hinge_order", "joint_ranges_rad", "fixed_bodies",
                "fixed_pose_rad", "muscle_groups", "description"}


def derived_variant(source: ModelSource, variant: str) -> tuple[ModelSource, str]:
    """The source and variant to build for ``variant``: itself, or, for a variant that
    ``model.yaml`` derives from another (``base``) by a ``hinge_order`` (body -> its joints in
    order) and ``joint_ranges_rad`` (joint -> [low, high]), that other variant of the source
    ``with_hinge_order`` gives, or with ``fixed_bodies`` (body names or patterns) welded at
    ``fixed_pose_rad`` and only the ``muscle_groups`` kept (:func:`with_fixed_bodies`). Raises
    TableError naming model.yaml on a bad entry."""
    entry = source.settings.get("variants", {}).get(variant) or {}
    if "base" not in entry:
        return source, variant
    where = source.origin.get("settings", "model.yaml")
    unknown = sorted(set(entry) - DERIVED_KEYS)
    base = entry["base"]
    problem = (f"unknown key(s) {', '.join(unknown)} (a derived variant takes "
               f"{', '.join(sorted(DERIVED_KEYS))})" if unknown else
               f"base {base!r} is not a variant of its own tables"
               if base not in source.variants or "base" in (source.settings["variants"][base] or {})
               else None)
    if problem:
        raise TableError(where, f"variant {variant}: {problem}")
    try:
        orders = {body: tuple(joints) for body, joints in (entry.get("hinge_order") or {}).items()}
        ranges = {joint: (float(low), float(high))
                  for joint, (low, high) in (entry.get("joint_ranges_rad") or {}).items()}
        derived = with_hinge_order(source, orders, ranges)
        if entry.get("fixed_bodies") or entry.get("muscle_groups"):
            groups = entry.get("muscle_groups")
            pose = {joint: float(value) for joint, value in
                    (entry.get("fixed_pose_rad") or {}).items()}
            derived = with_fixed_bodies(derived, list(entry.get("fixed_bodies") or []),
                                        list(groups) if groups is not None else None, pose)
        return derived, base
    except (TypeError, ValueError) as error:
        raise TableError(where, f"variant {variant}: {error}") from None


def write_variant(specs, name: str, entry: dict, author: str) -> None:
    """Put ``entry`` into ``specs``/model.yaml as variant ``name`` (replacing one of that name),
    the rest of the file as it was, with a header line saying that ``author`` added it."""
    path = Path(specs) / "model.yaml"
    text = path.read_text()
    header = "".join(line for line in text.splitlines(True) if line.startswith("#"))
    settings = yaml.safe_load(text[len(header):])
    settings["variants"][name] = entry
    note = f"# Variant {name} added by {author}.\n"
    write_files_atomically({path: (header if note in header else header + note) + yaml.safe_dump(
        settings, sort_keys=False, default_flow_style=None, width=100)})

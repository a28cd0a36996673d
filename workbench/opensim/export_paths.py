"""Muscles and motors of ``osim_export`` (see its docstring)."""

from __future__ import annotations

import re

import mujoco
import numpy as np

from workbench.kinematics import apply_joint_couplings
from workbench.opensim.wrap_rules import fit_active_direction

MINIMUM_ACTIVATION = 0.01
FIT_POSES = 2000
"""Random poses within the joint limits over which a side site's quadrant is fitted."""


def osim_name(name: str) -> str:
    """``name`` without the characters OpenSim refuses in component names (\\ * + space / tab)."""
    return re.sub(r"[\\*+\s/]", "_", name)


def _side_direction(exporter, geom: int, site: int) -> np.ndarray:
    """Unit direction from the wrap geom's centre to its side site, in the geom's frame (at
    qpos0: the two may sit on different bodies); for a cylinder, within its cross-section."""
    model = exporter.mj
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    local = data.geom_xmat[geom].reshape(3, 3).T @ (data.site_xpos[site] - data.geom_xpos[geom])
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
        local[2] = 0.0
    norm = np.linalg.norm(local)
    return local / norm if norm > 1e-12 else np.array([1.0, 0.0, 0.0])


def sampled_frames(exporter) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World positions of every site (poses, sites, 3) and geom (poses, geoms, 3), and the
    geoms' orientations (poses, geoms, 3, 3), at ``FIT_POSES`` poses drawn uniformly within
    the joint limits (unlimited hinges: ±π; slide, ball and free joints stay at their
    reference), joint couplings applied; computed once per export."""
    if exporter.samples is None:
        model, rng = exporter.mj, np.random.default_rng(0)
        data = mujoco.MjData(model)
        hinges = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
        limits = np.where(model.jnt_limited[hinges, None], model.jnt_range[hinges], [-np.pi, np.pi])
        sites = np.zeros((FIT_POSES, model.nsite, 3))
        centres = np.zeros((FIT_POSES, model.ngeom, 3))
        frames = np.zeros((FIT_POSES, model.ngeom, 9))
        for pose in range(FIT_POSES):
            data.qpos[:] = model.qpos0
            data.qpos[model.jnt_qposadr[hinges]] = rng.uniform(limits[:, 0], limits[:, 1])
            apply_joint_couplings(model, data.qpos)
            mujoco.mj_kinematics(model, data)
            sites[pose], centres[pose] = data.site_xpos, data.geom_xpos
            frames[pose] = data.geom_xmat
        exporter.samples = sites, centres, frames.reshape(FIT_POSES, model.ngeom, 3, 3)
    return exporter.samples


def _cross_sections(exporter, geom: int, sites: tuple[int, ...]) -> np.ndarray:
    """Positions (m) of ``sites`` in ``geom``'s frame at every sampled pose, (sites, poses, 3)."""
    positions, centres, frames = sampled_frames(exporter)
    offsets = positions[:, list(sites)] - centres[:, geom, None]
    return np.einsum("nsj,nji->sni", offsets, frames[:, geom])


def _fitted_side_direction(exporter, geom: int, side: int, before: int, after: int) -> np.ndarray:
    """The quadrant direction (geom frame) under which OpenSim's cylinder wrap best follows
    MuJoCo's side-site rule for the path between sites ``before`` and ``after`` over the
    sampled poses (``workbench.opensim.wrap_rules``); a note names every turned quadrant."""
    model = exporter.mj
    first, second, side_site = _cross_sections(exporter, geom, (before, after, side))
    start, radius = _side_direction(exporter, geom, side), float(model.geom_size[geom, 0])
    if np.linalg.norm(side_site, axis=1).min() < radius:  # MuJoCo's inside wrap: not fitted
        return start
    direction, was, now = fit_active_direction(first[:, :2], second[:, :2], side_site[:, :2],
                                               radius, start[:2])
    turn = np.degrees(np.arctan2(start[0] * direction[1] - start[1] * direction[0],
                                 start[:2] @ direction))
    if abs(turn) > 1e-9:
        exporter.notes.append(
            f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, before)}–"
            f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, after)} around "
            f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom)}: quadrant turned "
            f"{turn:+.0f}° from the side site to follow MuJoCo's wrap (cross-section RMS "
            f"{1000 * was:.1f} -> {1000 * now:.1f} mm over {FIT_POSES} poses)")
    return np.array([direction[0], direction[1], 0.0])


def side_frame(direction: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is ``direction`` (unit) and, where ``direction`` lies in the
    xy plane, whose z axis stays z (a turn about a cylinder's axis)."""
    x = np.asarray(direction, float)
    z = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 1e-9 else np.cross(x, [0.0, 1.0, 0.0])
    if np.linalg.norm(z) < 1e-9:
        z = np.cross(x, [1.0, 0.0, 0.0])
    z = z - np.dot(z, x) * x
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def _path(exporter, muscle, tendon: int) -> None:
    model = exporter.mj
    path, points, pending, previous = muscle.getGeometryPath(), 0, [], -1
    for slot in range(model.tendon_adr[tendon], model.tendon_adr[tendon] + model.tendon_num[tendon]):
        kind, target = model.wrap_type[slot], model.wrap_objid[slot]
        if kind == mujoco.mjtWrap.mjWRAP_SITE:
            points += 1
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, target)
            body = exporter.bodies[model.site_bodyid[target]]
            muscle.addNewPathPoint(osim_name(f"{muscle.getName()}-{name}"), body,
                                   exporter.vec(model.site_pos[target]))
            between = (previous, target) if len(pending) == 1 and previous >= 0 else None
            for geom, side in pending:  # a wrap between the previous point and this one
                _add_wrap(exporter, path, geom, side, points - 1, points, between)
            pending, previous = [], target
        else:
            pending.append((target, int(model.wrap_prm[slot])))


def _add_wrap(exporter, path, geom: int, side: int, start: int, end: int,
              between: tuple[int, int] | None = None) -> None:
    """The path wraps geom's OpenSim object between points ``start`` and ``end``. A side site
    becomes quadrant +x of a copy of the object turned so that its x axis points at the site,
    the half-space that MuJoCo's side site selects; for a cylinder between two sites
    (``between``), turned further where that follows MuJoCo's rule better (one copy per
    distinct direction)."""
    wrap = exporter.wraps[geom]
    if side >= 0:
        cylinder = exporter.mj.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER
        direction = (_fitted_side_direction(exporter, geom, side, *between)
                     if cylinder and between else _side_direction(exporter, geom, side))
        key = (geom, tuple(np.round(direction, 6)))
        if key not in exporter.quadrant_copies:
            copy = wrap.clone()
            copy.setName(f"{wrap.getName()}_side{len(exporter.quadrant_copies)}")
            copy.set_quadrant("+x")
            exporter.turn_wrap(copy, geom, side_frame(direction))
            exporter.bodies[exporter.mj.geom_bodyid[geom]].addWrapObject(copy)
            exporter.quadrant_copies[key] = copy
        wrap = exporter.quadrant_copies[key]
    path.addPathWrap(wrap)
    added = path.getWrapSet().get(path.getWrapSet().getSize() - 1)
    added.set_range(0, start)
    added.set_range(1, end)


def add_muscle(exporter, index: int) -> None:
    """A rigid-tendon Millard muscle for MuJoCo muscle ``index``."""
    model, osim = exporter.mj, exporter.osim
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, index)
    if model.actuator_trntype[index] != mujoco.mjtTrn.mjTRN_TENDON:
        exporter.notes.append(f"muscle {name!r}: not on a tendon; left out")
        return
    low, high = model.actuator_gainprm[index, :2]
    lengths = model.actuator_lengthrange[index]
    fibre = (lengths[1] - lengths[0]) / (high - low)
    slack, pennation = lengths[0] - low * fibre, 0.0
    if name in exporter.architecture:
        fibre, slack, pennation = exporter.architecture[name]
    muscle = osim.Millard2012EquilibriumMuscle(name, float(model.actuator_gainprm[index, 2]),
                                               float(fibre), float(slack), float(pennation))
    muscle.set_ignore_tendon_compliance(True)
    muscle.set_minimum_activation(MINIMUM_ACTIVATION)  # Millard's floor; MuJoCo's is 0
    muscle.setMinControl(MINIMUM_ACTIVATION)
    muscle.set_activation_time_constant(float(model.actuator_dynprm[index, 0]))
    muscle.set_deactivation_time_constant(float(model.actuator_dynprm[index, 1]))
    _path(exporter, muscle, model.actuator_trnid[index, 0])
    exporter.out.addForce(muscle)


def add_motor(exporter, index: int) -> None:
    """A CoordinateActuator for a joint motor, optimal force = gear."""
    model, osim = exporter.mj, exporter.osim
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, index)
    if model.actuator_trntype[index] != mujoco.mjtTrn.mjTRN_JOINT:
        exporter.notes.append(f"actuator {name!r}: not a joint motor; left out")
        return
    joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[index, 0])
    motor = osim.CoordinateActuator(joint)
    motor.setName(name)
    motor.setOptimalForce(float(model.actuator_gear[index, 0]))
    if model.actuator_ctrllimited[index]:
        motor.setMinControl(float(model.actuator_ctrlrange[index, 0]))
        motor.setMaxControl(float(model.actuator_ctrlrange[index, 1]))
    exporter.out.addForce(motor)

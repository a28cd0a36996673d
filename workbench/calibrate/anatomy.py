"""Which joints a muscle crosses, from the body tree and the muscle's path.

A muscle's length depends only on the joints between the bodies its path
touches (path sites, wrapping geoms and their side sites): the joints of every
body on the chain from a path body up to, but not including, the lowest body
that all of them share.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

_SITE = int(mujoco.mjtWrap.mjWRAP_SITE)
_GEOMS = (int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER))


@dataclass(frozen=True)
class MuscleJoints:
    """A muscle actuator, its tendon and the joints it crosses."""

    muscle: str
    actuator: int
    tendon: int
    joints: tuple[int, ...]
    """Joint ids, root side first."""
    unlimited: tuple[str, ...]
    """Names of crossed joints without limits, or not hinge/slide (cannot be sampled)."""


def _path_bodies(model: mujoco.MjModel, tendon: int) -> set[int]:
    bodies = set()
    start, count = model.tendon_adr[tendon], model.tendon_num[tendon]
    for wrap in range(start, start + count):
        kind, obj = int(model.wrap_type[wrap]), int(model.wrap_objid[wrap])
        if kind == _SITE:
            bodies.add(int(model.site_bodyid[obj]))
        elif kind in _GEOMS:
            bodies.add(int(model.geom_bodyid[obj]))
            side = int(model.wrap_prm[wrap])  # the side site's id, or -1
            if side >= 0:
                bodies.add(int(model.site_bodyid[side]))
    return bodies


def _chain(model: mujoco.MjModel, body: int) -> list[int]:
    chain = [body]
    while chain[-1] != 0:
        chain.append(int(model.body_parentid[chain[-1]]))
    return chain


def crossed_joints(model: mujoco.MjModel, tendon: int) -> list[int]:
    """Joint ids whose motion can change the length of ``tendon``."""
    chains = [_chain(model, b) for b in _path_bodies(model, tendon)]
    shared = set(chains[0]).intersection(*chains[1:]) if chains else set()
    moving = sorted({b for chain in chains for b in chain if b not in shared})
    joints = []
    for body in moving:
        start = model.body_jntadr[body]
        joints += list(range(start, start + model.body_jntnum[body])) if start >= 0 else []
    return sorted(joints)


def muscle_joints(model: mujoco.MjModel) -> list[MuscleJoints]:
    """Every muscle actuator of ``model`` with the joints it crosses."""
    found = []
    for actuator in range(model.nu):
        if model.actuator_dyntype[actuator] != mujoco.mjtDyn.mjDYN_MUSCLE or \
                model.actuator_trntype[actuator] != mujoco.mjtTrn.mjTRN_TENDON:
            continue
        tendon = int(model.actuator_trnid[actuator, 0])
        joints = crossed_joints(model, tendon)
        scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        unlimited = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints
                          if not model.jnt_limited[j] or int(model.jnt_type[j]) not in scalar)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
        found.append(MuscleJoints(name, actuator, tendon, tuple(joints), unlimited))
    return found


def joint_names(model: mujoco.MjModel, joints) -> list[str]:
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]


def pose_text(model: mujoco.MjModel, joints, pose) -> str:
    """``joint=value ...`` for ``joints`` at ``pose`` (qpos), at full precision: the printed
    pose gives the printed length exactly."""
    return " ".join(f"{n}={float(pose[model.jnt_qposadr[j]])!r}"
                    for n, j in zip(joint_names(model, joints), joints))


def parse_pose(model: mujoco.MjModel, text: str):
    """qpos from a ``pose_text`` (qpos0 for the other joints); None for an empty text."""
    if not text:
        return None
    pose = model.qpos0.copy()
    for item in text.split():
        name, value = item.split("=")
        pose[model.joint(name).qposadr[0]] = float(value)
    return pose

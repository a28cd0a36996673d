"""Discontinuities of muscle–tendon length within the joint limits (``path_jumps.csv``).

A wrapped path's length is continuous in the joint angles except where MuJoCo's
wrapping switches between solutions: a path end or the side site passes into
the wrap geom, or the path flips to the other side. There the moment arm is
meaningless and the muscle force steps.

The scan sweeps each limited joint over its range in ``steps`` equal steps,
from ``base_poses`` poses drawn uniformly within the joint limits (the joint's
muscles all at once). A step is a candidate where the length changes by more
than the neighbouring steps' moment arms predict (the mean of the two
neighbouring changes), by over ``JUMP_FACTOR`` times their difference plus
``MIN_JUMP_M``. Each candidate is
bisected down to ``TOLERANCE_RAD``: a continuous path changes by almost nothing
over such an interval, so a change still above ``MIN_JUMP_M`` is a jump.
Lengths in metres, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from workbench.calibrate.anatomy import MuscleJoints, pose_text

JUMP_FACTOR = 4.0
MIN_JUMP_M = 5e-4
"""Smallest reported jump, m (half a millimetre: below any muscle-length resolution used)."""
TOLERANCE_RAD = 1e-7
COLUMNS = ["muscle", "joint", "pose_before", "pose_after", "joint_before", "joint_after",
           "length_before_m", "length_after_m", "jump_m", "wrap_geoms", "cause"]


@dataclass
class _Sweep:
    model: mujoco.MjModel
    data: mujoco.MjData

    def lengths(self, pose: np.ndarray) -> np.ndarray:
        self.data.qpos[:] = pose
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_tendon(self.model, self.data)
        return self.data.ten_length.copy()

    def wraps(self, pose: np.ndarray, tendon: int) -> dict[int, np.ndarray]:
        """Wrap geoms the tendon's path touches at ``pose``, with their tangent points."""
        self.lengths(pose)
        start, count = self.data.ten_wrapadr[tendon], self.data.ten_wrapnum[tendon]
        objects = self.data.wrap_obj.ravel()[start:start + count]
        points = self.data.wrap_xpos.reshape(-1, 3)[start:start + count]
        touched: dict[int, list] = {}
        for geom, point in zip(objects, points):
            if geom >= 0:
                touched.setdefault(int(geom), []).append(point)
        return {g: np.array(p) for g, p in touched.items()}


def candidates(lengths: np.ndarray) -> np.ndarray:
    """(step, tendon) pairs whose change departs from the neighbouring steps' (their mean) by
    more than ``JUMP_FACTOR`` times the neighbours' own difference plus ``MIN_JUMP_M``; at the
    ends of the sweep the single neighbour is the prediction. ``lengths``: (steps + 1, tendons)."""
    change = np.diff(lengths, axis=0)
    if len(change) < 2:
        return np.empty((0, 2), dtype=int)
    before = np.vstack([change[1:2], change[:-1]])  # the first step borrows its successor
    after = np.vstack([change[1:], change[-2:-1]])  # the last its predecessor
    deviation = np.abs(change - 0.5 * (before + after))
    return np.argwhere(deviation > JUMP_FACTOR * np.abs(before - after) + MIN_JUMP_M)


def bisect(sweep: _Sweep, pose: np.ndarray, adr: int, low: float, high: float,
           tendon: int) -> tuple[float, float, float, float]:
    """Narrow [low, high] of qpos[adr] around the length jump of ``tendon``; returns the two
    ends and the lengths there."""
    def length(value):
        pose[adr] = value
        return sweep.lengths(pose)[tendon]

    lengths = [length(low), length(high)]
    while high - low > TOLERANCE_RAD:
        middle = 0.5 * (low + high)
        at = length(middle)
        if abs(at - lengths[0]) >= abs(lengths[1] - at):
            high, lengths[1] = middle, at
        else:
            low, lengths[0] = middle, at
    return low, high, lengths[0], lengths[1]


CAUSES = {
    "end inside": "a path point next to the wrap geom passes into it (MuJoCo stops wrapping)",
    "side switch": "the path wraps on both sides of the jump, round opposite sides",
    "wrap dropped": "the path wraps on one side only with both neighbours outside: a wrap over "
                    "180 degrees, or the side site's half-plane boundary, ends it",
}
"""Why a jump happens, in MuJoCo's wrapping rules (``mju_wrap``)."""


def _neighbours_inside(model, data, tendon: int, geom: int) -> bool:
    """Whether a site next to ``geom`` in the tendon's path lies inside it at ``data``."""
    start, count = model.tendon_adr[tendon], model.tendon_num[tendon]
    rotation, centre = data.geom_xmat[geom].reshape(3, 3), data.geom_xpos[geom]
    cylinder = model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER
    for slot in range(start, start + count):
        if model.wrap_type[slot] == mujoco.mjtWrap.mjWRAP_SITE or model.wrap_objid[slot] != geom:
            continue
        for neighbour in (slot - 1, slot + 1):
            local = rotation.T @ (data.site_xpos[model.wrap_objid[neighbour]] - centre)
            if np.linalg.norm(local[:2] if cylinder else local) < model.geom_size[geom, 0]:
                return True
    return False


def _geom_change(model, sweep: _Sweep, before, after, tendon: int) -> tuple[str, str]:
    """The wrap geom(s) the jump is about, and its cause (a key of ``CAUSES``)."""
    first, second = sweep.wraps(before, tendon), sweep.wraps(after, tendon)
    changed = sorted(set(first) ^ set(second))
    cause = "wrap dropped"
    if not changed:  # same geoms both sides: the one whose tangent points moved most
        moved = {g: np.abs(first[g] - second[g]).max() for g in first
                 if first[g].shape == second[g].shape}
        changed, cause = ([max(moved, key=moved.get)] if moved else []), "side switch"
    for pose in (before, after):
        sweep.lengths(pose)
        if any(_neighbours_inside(model, sweep.data, tendon, g) for g in changed):
            cause = "end inside"
    names = "+".join(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in changed)
    return names, cause


def swept_joints(model: mujoco.MjModel, muscles: list[MuscleJoints]) -> list[int]:
    """The joints the scan sweeps: limited hinges and slides that some muscle crosses."""
    scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    return sorted({j for m in muscles for j in m.joints
                   if model.jnt_limited[j] and int(model.jnt_type[j]) in scalar})


def scan_jumps(model: mujoco.MjModel, muscles: list[MuscleJoints], base_poses: int = 10,
               steps: int = 100, seed: int = 0, progress=None) -> pd.DataFrame:
    """Every length jump found (module docstring), one row each, largest first."""
    sweep, rng = _Sweep(model, mujoco.MjData(model)), np.random.default_rng(seed)
    crossing: dict[int, list[MuscleJoints]] = {}
    for muscle in muscles:
        for joint in muscle.joints:
            crossing.setdefault(joint, []).append(muscle)
    joints = swept_joints(model, muscles)
    low, high = model.jnt_range[joints, 0], model.jnt_range[joints, 1]
    adrs = model.jnt_qposadr[joints]
    rows = []
    for _ in range(base_poses):
        base = model.qpos0.copy()
        base[adrs] = rng.uniform(low, high)
        for joint in joints:
            rows += _sweep_joint(model, sweep, base, joint, crossing[joint], steps)
            if progress is not None:
                progress.update(1)
    table = pd.DataFrame(rows, columns=COLUMNS)
    return table.sort_values("jump_m", ascending=False, key=np.abs).reset_index(drop=True)


def _sweep_joint(model, sweep: _Sweep, base: np.ndarray, joint: int,
                 muscles: list[MuscleJoints], steps: int) -> list[dict]:
    adr = model.jnt_qposadr[joint]
    grid = np.linspace(*model.jnt_range[joint], steps + 1)
    tendons = np.array([m.tendon for m in muscles])
    poses = np.repeat(base[None], len(grid), axis=0)
    poses[:, adr] = grid
    lengths = np.array([sweep.lengths(p)[tendons] for p in poses])
    rows = []
    for step, column in candidates(lengths):
        muscle = muscles[column]
        pose = base.copy()
        a, b, la, lb = bisect(sweep, pose, adr, grid[step], grid[step + 1], muscle.tendon)
        if abs(lb - la) < MIN_JUMP_M:
            continue  # steep but continuous
        before, after = base.copy(), base.copy()
        before[adr], after[adr] = a, b
        rows.append({"muscle": muscle.muscle, "joint": model.joint(joint).name,
                     "pose_before": pose_text(model, muscle.joints, before),
                     "pose_after": pose_text(model, muscle.joints, after),
                     "joint_before": a, "joint_after": b, "length_before_m": la,
                     "length_after_m": lb, "jump_m": lb - la,
                     **dict(zip(("wrap_geoms", "cause"),
                                _geom_change(model, sweep, before, after, muscle.tendon)))})
    return rows


def dedupe(table: pd.DataFrame) -> pd.DataFrame:
    """One row per jump: the same jump met from several base poses (same muscle, joint, joint
    value to 1e-6 rad and size to 1e-6 m) is kept once."""
    key = table.assign(_q=table.joint_before.round(6), _j=table.jump_m.round(6))
    return table.loc[~key.duplicated(["muscle", "joint", "_q", "_j"])].reset_index(drop=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per muscle: jumps found, the largest (m), the joints and wrap geoms involved."""
    if table.empty:
        return pd.DataFrame(columns=["muscle", "jumps", "largest_jump_m", "joints", "wrap_geoms",
                                     "causes"])
    grouped = table.assign(size=table.jump_m.abs()).groupby("muscle", sort=False)
    return grouped.agg(jumps=("size", "size"), largest_jump_m=("size", "max"),
                       joints=("joint", lambda s: " ".join(dict.fromkeys(s))),
                       wrap_geoms=("wrap_geoms", lambda s: " ".join(dict.fromkeys(s))),
                       causes=("cause", lambda s: ", ".join(dict.fromkeys(s)))
                       ).reset_index().sort_values("largest_jump_m", ascending=False)


def jumps_at(model: mujoco.MjModel, tendon: int, joints, pose: np.ndarray,
             step: float = 1e-3) -> list[str]:
    """Crossed joints along which the tendon's length jumps within ``step`` (rad or m) of
    ``pose``: a change over ``MIN_JUMP_M`` there needs a moment arm of 0.5 m."""
    sweep, found = _Sweep(model, mujoco.MjData(model)), []
    here = sweep.lengths(pose)[tendon]
    for joint in joints:
        adr = model.jnt_qposadr[joint]
        low, high = model.jnt_range[joint] if model.jnt_limited[joint] else (-np.inf, np.inf)
        for value in (max(low, pose[adr] - step), min(high, pose[adr] + step)):
            moved = pose.copy()
            moved[adr] = value
            if abs(sweep.lengths(moved)[tendon] - here) > MIN_JUMP_M:
                found.append(model.joint(joint).name)
                break
    return found

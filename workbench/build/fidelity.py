"""Compare two compiled models element by element, by name.

Used to measure a built model against a reference (the published MJCF, or
the same model written to XML and loaded again): joint axes and ranges, body
masses, muscle counts, tendon lengths and moment arms at random poses within
the joint limits, and a short simulation under identical random excitations.
All distances in metres, masses in kilograms, angles in radians.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from workbench.errors import WorkbenchError
from workbench.kinematics import dense_tendon_jacobian


@dataclass
class FidelityReport:
    """Largest absolute differences between two models (built minus reference)."""

    joints_compared: int
    joint_axis_max_diff: float
    joint_range_max_diff_rad: float
    bodies_compared: int
    body_mass_max_diff_kg: float
    total_mass_kg: float
    reference_total_mass_kg: float
    muscles: int
    reference_muscles: int
    poses: int
    tendon_length_max_diff_m: float
    moment_arm_max_diff_m: float
    simulated_s: float
    qpos_max_diff: float
    qpos_motion: float
    """Largest change of any reference qpos during the simulation (shows it moved)."""

    def as_dict(self) -> dict:
        return asdict(self)


def _names(model: mujoco.MjModel, kind: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, kind, i) for i in range(count)]


def _index(model, kind, count) -> dict[str, int]:
    return {n: i for i, n in enumerate(_names(model, kind, count))}


def _common(a: dict, b: dict, what: str) -> list[str]:
    if set(a) != set(b):
        only = sorted(set(a) ^ set(b))[:5]
        raise WorkbenchError(f"the models differ in their {what}: {only}")
    return list(a)


def random_poses(model: mujoco.MjModel, count: int, seed: int = 0) -> np.ndarray:
    """``count`` configurations, each limited hinge/slide joint uniform in its range.

    Unlimited joints keep their ``qpos0`` value. Shape (count, nq).
    """
    rng = np.random.default_rng(seed)
    poses = np.tile(model.qpos0, (count, 1))
    for joint in range(model.njnt):
        if model.jnt_limited[joint] and model.jnt_type[joint] in (2, 3):  # slide, hinge
            low, high = model.jnt_range[joint]
            poses[:, model.jnt_qposadr[joint]] = rng.uniform(low, high, count)
    return poses


class _Pair:
    """Name-based index maps between a built and a reference model."""

    def __init__(self, built: mujoco.MjModel, reference: mujoco.MjModel):
        self.built, self.ref = built, reference
        J = mujoco.mjtObj
        jb, jr = _index(built, J.mjOBJ_JOINT, built.njnt), _index(reference, J.mjOBJ_JOINT, reference.njnt)
        self.joints = _common(jb, jr, "joints")
        self.qpos_b = np.array([built.jnt_qposadr[jb[n]] for n in self.joints])
        self.qpos_r = np.array([reference.jnt_qposadr[jr[n]] for n in self.joints])
        self.dof_b = np.array([built.jnt_dofadr[jb[n]] for n in self.joints])
        self.dof_r = np.array([reference.jnt_dofadr[jr[n]] for n in self.joints])
        self.jb, self.jr = jb, jr
        tb = _index(built, J.mjOBJ_TENDON, built.ntendon)
        tr = _index(reference, J.mjOBJ_TENDON, reference.ntendon)
        self.tendons = _common(tb, tr, "tendons")
        self.ten_b = np.array([tb[n] for n in self.tendons], dtype=int)
        self.ten_r = np.array([tr[n] for n in self.tendons], dtype=int)
        ub = _index(built, J.mjOBJ_ACTUATOR, built.nu)
        ur = _index(reference, J.mjOBJ_ACTUATOR, reference.nu)
        self.actuators = _common(ub, ur, "actuators")
        self.act_b = np.array([ub[n] for n in self.actuators], dtype=int)
        self.act_r = np.array([ur[n] for n in self.actuators], dtype=int)
        if self.qpos_b.size != built.nq or len(self.joints) != built.njnt:
            raise WorkbenchError("only models of hinge and slide joints are compared")

    def joint_differences(self) -> tuple[float, float]:
        b = np.array([self.jb[n] for n in self.joints])
        r = np.array([self.jr[n] for n in self.joints])
        axis = np.abs(self.built.jnt_axis[b] - self.ref.jnt_axis[r]).max()
        limited = self.built.jnt_limited[b].astype(bool)
        ranges = np.abs(self.built.jnt_range[b][limited] - self.ref.jnt_range[r][limited])
        same_flags = np.array_equal(self.built.jnt_limited[b], self.ref.jnt_limited[r])
        return float(axis), float(ranges.max() if ranges.size else 0.0) if same_flags else np.inf

    def mass_differences(self) -> tuple[int, float]:
        B = mujoco.mjtObj.mjOBJ_BODY
        bb, br = _index(self.built, B, self.built.nbody), _index(self.ref, B, self.ref.nbody)
        names = _common(bb, br, "bodies")
        diff = [abs(self.built.body_mass[bb[n]] - self.ref.body_mass[br[n]]) for n in names]
        return len(names), float(max(diff))

    def tendon_differences(self, poses_built: np.ndarray) -> tuple[float, float]:
        db, dr = mujoco.MjData(self.built), mujoco.MjData(self.ref)
        length, arm = 0.0, 0.0
        for pose in poses_built:
            db.qpos[:] = pose
            dr.qpos[self.qpos_r] = pose[self.qpos_b]
            mujoco.mj_fwdPosition(self.built, db)
            mujoco.mj_fwdPosition(self.ref, dr)
            gap = np.abs(db.ten_length[self.ten_b] - dr.ten_length[self.ten_r])
            length = max(length, gap.max(initial=0.0))
            jb = dense_tendon_jacobian(self.built, db)[np.ix_(self.ten_b, self.dof_b)]
            jr = dense_tendon_jacobian(self.ref, dr)[np.ix_(self.ten_r, self.dof_r)]
            arm = max(arm, np.abs(jb - jr).max(initial=0.0))
        return float(length), float(arm)

    def simulate(self, seconds: float, seed: int) -> tuple[float, float]:
        db, dr = mujoco.MjData(self.built), mujoco.MjData(self.ref)
        rng = np.random.default_rng(seed)
        steps = int(round(seconds / self.built.opt.timestep))
        worst, start = 0.0, dr.qpos.copy()
        for _ in range(steps):
            excitation = rng.uniform(0.0, 1.0, len(self.actuators))
            db.ctrl[self.act_b] = excitation
            dr.ctrl[self.act_r] = excitation
            mujoco.mj_step(self.built, db)
            mujoco.mj_step(self.ref, dr)
            worst = max(worst, np.abs(db.qpos[self.qpos_b] - dr.qpos[self.qpos_r]).max())
        return float(worst), float(np.abs(dr.qpos - start).max(initial=0.0))


def _muscle_count(model: mujoco.MjModel) -> int:
    return int(np.sum(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE))


def compare_models(built: mujoco.MjModel, reference: mujoco.MjModel, poses: int = 2000,
                   seconds: float = 1.0, seed: int = 0) -> FidelityReport:
    """Measure how far ``built`` is from ``reference`` (see module docstring)."""
    pair = _Pair(built, reference)
    axis, ranges = pair.joint_differences()
    bodies, mass = pair.mass_differences()
    length, arm = pair.tendon_differences(random_poses(built, poses, seed)) if poses else (0.0, 0.0)
    qpos, motion = pair.simulate(seconds, seed) if seconds > 0 else (0.0, 0.0)
    return FidelityReport(
        joints_compared=len(pair.joints), joint_axis_max_diff=axis, joint_range_max_diff_rad=ranges,
        bodies_compared=bodies, body_mass_max_diff_kg=mass,
        total_mass_kg=float(built.body_mass.sum()), reference_total_mass_kg=float(reference.body_mass.sum()),
        muscles=_muscle_count(built), reference_muscles=_muscle_count(reference), poses=poses,
        tendon_length_max_diff_m=length, moment_arm_max_diff_m=arm, simulated_s=seconds,
        qpos_max_diff=qpos, qpos_motion=motion)

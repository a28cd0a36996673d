"""Moment-arm curves: each muscle about each joint it crosses, over the joint's range.

Moment arm r = -dL/dq (metres, per radian for hinges): positive when the
muscle shortens as the joint angle grows, so that muscle force F produces the
joint torque r·F. The other joints stay at the model's reference pose
(``qpos0``, clipped into their limits).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd

from workbench.calibrate.anatomy import MuscleJoints
from workbench.kinematics import dense_tendon_jacobian


def reference_pose(model: mujoco.MjModel) -> np.ndarray:
    """``qpos0`` with every limited hinge/slide joint clipped into its range."""
    pose = model.qpos0.copy()
    for joint in range(model.njnt):
        if model.jnt_limited[joint] and model.jnt_type[joint] in (2, 3):
            low, high = model.jnt_range[joint]
            pose[model.jnt_qposadr[joint]] = np.clip(pose[model.jnt_qposadr[joint]], low, high)
    return pose


def moment_arm_curves(model: mujoco.MjModel, muscles: list[MuscleJoints],
                      points: int = 41) -> pd.DataFrame:
    """Long table: muscle, joint, angle (joint position), moment_arm_m, length_m."""
    data = mujoco.MjData(model)
    base = reference_pose(model)
    rows = []
    for joint in sorted({j for m in muscles for j in m.joints if model.jnt_limited[j]}):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        crossing = [m for m in muscles if joint in m.joints]
        tendons = np.array([m.tendon for m in crossing])
        dof, adr = model.jnt_dofadr[joint], model.jnt_qposadr[joint]
        for angle in np.linspace(*model.jnt_range[joint], points):
            data.qpos[:] = base
            data.qpos[adr] = angle
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_tendon(model, data)
            arms = -dense_tendon_jacobian(model, data)[tendons, dof]
            for muscle, arm, length in zip(crossing, arms, data.ten_length[tendons]):
                rows.append((muscle.muscle, name, float(angle), float(arm), float(length)))
    return pd.DataFrame(rows, columns=["muscle", "joint", "angle", "moment_arm_m", "length_m"])

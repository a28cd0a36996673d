"""Kinematic helpers shared by the stages."""

from __future__ import annotations

import mujoco
import numpy as np


def dense_tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Tendon Jacobian d(length)/d(qvel), shape (ntendon, nv), in metres per
    unit of each dof (moment arms for hinge dofs). Needs a position stage."""
    dense = np.zeros((model.ntendon, model.nv))
    if model.ntendon:
        mujoco.mju_sparse2dense(dense, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr,
                                model.ten_J_colind)
    return dense

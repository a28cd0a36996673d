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


def apply_joint_couplings(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """``qpos`` with every joint that a joint equality couples (its ``joint1``) set to the
    polynomial of its driving joint, as the constraint asks (MuJoCo enforces it only softly,
    in dynamics). Returns the same array, changed in place."""
    for index in range(model.neq):
        if model.eq_type[index] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[index]:
            continue
        first, second = model.eq_obj1id[index], model.eq_obj2id[index]
        coefficients = model.eq_data[index, :5]
        a, b = model.jnt_qposadr[first], model.jnt_qposadr[second]
        driver = qpos[b] - model.qpos0[b]
        qpos[a] = model.qpos0[a] + np.polynomial.polynomial.polyval(driver, coefficients)
    return qpos


def up_direction(model) -> np.ndarray:
    """Unit vector against ``model``'s gravity (world frame): z for the ostrich, y for a model
    imported from OpenSim."""
    gravity = np.asarray(model.opt.gravity, float)
    return -gravity / np.linalg.norm(gravity)


def quat_matrix(quat_wxyz) -> np.ndarray:
    """The 3 x 3 rotation matrix of a quaternion (w, x, y, z), normalised first."""
    quat = np.asarray(quat_wxyz, float)
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, quat / np.linalg.norm(quat))
    return matrix.reshape(3, 3)


def subtree(model: mujoco.MjModel, body: int) -> list[int]:
    """``body`` and every body below it (ids)."""
    def ancestors(other: int):
        while other > 0:
            other = int(model.body_parentid[other])
            yield other

    return [b for b in range(model.nbody) if b == body or body in ancestors(b)]


def collision_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    """The geoms that can collide (contype or conaffinity set) on ``body`` and below it."""
    below = set(subtree(model, body))
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] in below
            and (model.geom_contype[g] or model.geom_conaffinity[g])]


Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""A quarter turn about x: a y-up vector v (OpenSim, most TRC files) is ``Y_UP_TO_Z_UP @ v``
in z-up axes (+y becomes +z, +z becomes −y); its transpose turns back."""


def turned_to_z_up(positions: np.ndarray, up: str) -> np.ndarray:
    """Positions (..., 3) recorded with ``up`` (``y`` or ``z``) as the vertical, in z-up axes."""
    if up == "z":
        return positions
    if up == "y":
        return positions @ Y_UP_TO_Z_UP.T
    raise ValueError(f"up must be 'y' or 'z', got {up!r}")

"""Kinematic helpers shared by the stages."""

from __future__ import annotations

import mujoco
import numpy as np

from workbench.errors import WorkbenchError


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


def coupled_tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """:func:`dense_tendon_jacobian` with each joint equality's chain rule folded in: a driving
    joint's column gains the coupled joint's column times the coupling's slope at the pose
    (d p / d q of its polynomial), so a hinge's moment arm counts what its coupled slides and
    hinges do (an imported knee's translations, a moving path point's carrier)."""
    jacobian = dense_tendon_jacobian(model, data)
    for index in range(model.neq):
        if model.eq_type[index] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[index]:
            continue
        first, second = model.eq_obj1id[index], model.eq_obj2id[index]
        if second < 0:
            continue  # a joint held at a constant: nothing drives it
        driver = data.qpos[model.jnt_qposadr[second]] - model.qpos0[model.jnt_qposadr[second]]
        slope = np.polynomial.polynomial.polyval(
            driver, np.polynomial.polynomial.polyder(model.eq_data[index, :5]))
        jacobian[:, model.jnt_dofadr[second]] += slope * jacobian[:, model.jnt_dofadr[first]]
    return jacobian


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
    raise WorkbenchError(f"up must be 'y' or 'z', got {up!r}")


def rigid_fit(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(rotation (3, 3), shift (3,), largest residual): the rigid motion ``p -> rotation @ p +
    shift`` that best maps the points ``source`` (n, 3) onto ``target`` (n, 3) in least squares
    (Kabsch; no reflection), and the largest distance (same units) it leaves."""
    source, target = np.asarray(source, float), np.asarray(target, float)
    a, b = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((target - b).T @ (source - a))
    rotation = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    shift = b - rotation @ a
    return rotation, shift, float(np.linalg.norm(source @ rotation.T + shift - target,
                                                 axis=1).max())


def _hinge_bodies(model: mujoco.MjModel) -> dict[int, list[int]]:
    """Per body, its hinge joints (ids, in the model's order)."""
    bodies: dict[int, list[int]] = {}
    for joint in range(model.njnt):
        if model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_HINGE:
            bodies.setdefault(int(model.jnt_bodyid[joint]), []).append(joint)
    return bodies


def _chain_rates(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(3, n) matrix mapping the hinge rates of a chain about ``axes`` (n, 3; the body's own
    frame, first applied first) at ``angles`` to the body's angular velocity in its frame."""
    columns, after = [], np.eye(3)
    for axis, angle in zip(axes[::-1], angles[::-1]):
        columns.append(after.T @ axis)
        turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, axis, angle)
        after = quat_matrix(turn) @ after
    return np.array(columns[::-1]).T


def _chain_angles(axes: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Angles of a three-hinge chain about ``axes`` (3, 3; each ± a coordinate axis of the
    body's frame, all different) that make ``rotation`` (3, 3)."""
    from scipy.spatial.transform import Rotation

    letters, signs = "", []
    for axis in axes:
        index = int(np.argmax(np.abs(axis)))
        letters += "XYZ"[index]
        signs.append(np.sign(axis[index]))
        if abs(abs(axis[index]) - 1.0) > 1e-9:
            raise WorkbenchError(f"reordered_qpos: hinge axis {axis} is not a coordinate axis")
    if len(set(letters)) != 3:
        raise WorkbenchError(f"reordered_qpos: hinge axes {letters} are not three different axes")
    return np.array(signs) * Rotation.from_matrix(rotation).as_euler(letters)


def reordered_qpos(source: mujoco.MjModel, target: mujoco.MjModel, qpos: np.ndarray,
                   qvel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Joint positions (frames, nq; m, rad) and velocities (frames, nv) of ``source`` in the
    joints of ``target``: the same model with some bodies' hinges in another order
    (``workbench.build.hinge_order``). Every body keeps its orientation relative to its parent
    (to rounding); a joint that keeps its place keeps its values. A reordered body needs three
    hinges about its frame's coordinate axes (the ostrich's hips). The new angles are the
    chain's Euler angles (its middle hinge within ±90°; beyond, the same orientation is given by
    the other solution), unwrapped over the frames. Raises ValueError if the models' joints
    differ other than in order."""
    names = [[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
             for m in (source, target)]
    if sorted(names[0]) != sorted(names[1]) or source.nq != source.njnt or target.nq != target.njnt:
        raise WorkbenchError("reordered_qpos needs two hinge/slide models with the same joints")
    qpos = np.atleast_2d(qpos)
    take = [names[0].index(name) for name in names[1]]
    moved = qpos[:, take].copy()
    rates = None if qvel is None else np.atleast_2d(qvel)[:, take].copy()
    for body, joints in _hinge_bodies(target).items():
        old = [names[0].index(names[1][j]) for j in joints]
        if old == sorted(old):
            continue  # the source applies them in the same order
        old = sorted(old)  # the source's order, in which its hinges turn the body
        if len(joints) != 3:
            raise WorkbenchError(f"reordered_qpos: body {target.body(body).name!r} needs three "
                                 "hinges to be reordered")
        axes_old, axes_new = source.jnt_axis[old], target.jnt_axis[joints]
        for frame, values in enumerate(qpos):
            rotation = np.eye(3)
            for axis, angle in zip(axes_old, values[old]):
                turn = np.zeros(4)
                mujoco.mju_axisAngle2Quat(turn, axis, angle)
                rotation = rotation @ quat_matrix(turn)
            moved[frame, joints] = _chain_angles(axes_new, rotation)
        moved[:, joints] = np.unwrap(moved[:, joints], axis=0)
        if rates is not None:
            for frame in range(len(qpos)):
                spin = _chain_rates(axes_old, qpos[frame, old]) @ np.atleast_2d(qvel)[frame, old]
                rates[frame, joints] = np.linalg.solve(
                    _chain_rates(axes_new, moved[frame, joints]), spin)
    return moved, rates

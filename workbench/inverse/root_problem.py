"""The root balance of a clip, linearised in a change of the root's trajectory: what residual
reduction (``residual_reduction``) minimises and the centre-of-mass shift
(``com_adjustment``) is fitted to (the derivation is in ``residual_reduction``'s docstring)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.clips import Clip
from workbench.inverse.foot_contact import foot_contacts
from workbench.inverse.frame_balance import FEET, applied_loads, inverse_model
from workbench.inverse.qp import ROOT_DOFS
from workbench.inverse.smoothing import derivative_operator, smoothed_derivatives


@dataclass
class RootProblem:
    """Each frame's root rows, scaled (forces by body weight, moments by body weight x COM
    height): ``bias`` (frames, 6) of inverse dynamics, ``inertia`` (frames, 6, 6) the root
    block of the inertia matrix, ``contact`` per frame (6, open pyramid weights); ``second``
    and ``first`` the (frames, frames) Savitzky-Golay derivative operators (1/s^2, 1/s);
    ``pose`` and ``rate`` (frames, 6, 6) the bias's derivatives by the root's positions and
    velocities (None: zero), the positions being the smoothed ones (``smooth``, the (frames,
    frames) Savitzky-Golay operator; None: the change as given); ``scale`` (6,) what the rows
    were multiplied by."""

    bias: np.ndarray
    inertia: np.ndarray
    contact: list[np.ndarray]
    second: np.ndarray
    scale: np.ndarray
    first: np.ndarray | None = None
    pose: np.ndarray | None = None
    rate: np.ndarray | None = None
    timestep_s: float = 0.025
    smooth: np.ndarray | None = None

    def change(self, delta: np.ndarray) -> np.ndarray:
        """(frames, 6) scaled change of the bias for the root change ``delta`` (m, rad)."""
        total = np.einsum("tij,tj->ti", self.inertia, self.second @ delta)
        if self.pose is not None:
            moved = delta if self.smooth is None else self.smooth @ delta
            total += np.einsum("tij,tj->ti", self.pose, moved)
            total += np.einsum("tij,tj->ti", self.rate, self.first @ delta)
        return total

    def roughness(self, delta: np.ndarray) -> tuple[float, np.ndarray]:
        """Half the sum over frames of |H_t (D delta)_t|^2, D the plain second difference
        (1/s^2), and its gradient by delta: the change's own accelerations at the
        generalised forces they need (scaled as residuals)."""
        frames = len(delta)
        if frames < 3:
            return 0.0, np.zeros_like(delta)
        step = 1.0 / self.timestep_s ** 2
        plain = (delta[2:] - 2 * delta[1:-1] + delta[:-2]) * step
        forces = np.einsum("tij,tj->ti", self.inertia[1:-1], plain)
        back = np.einsum("tij,ti->tj", self.inertia[1:-1], forces) * step
        gradient = np.zeros_like(delta)
        gradient[2:] += back
        gradient[1:-1] -= 2 * back
        gradient[:-2] += back
        return 0.5 * float((forces ** 2).sum()), gradient

    def change_gradient(self, rows: np.ndarray) -> np.ndarray:
        """(frames, 6) the gradient by delta of sum_t rows_t . change_t (the adjoint)."""
        total = self.second.T @ np.einsum("tij,ti->tj", self.inertia, rows)
        if self.pose is not None:
            back = np.einsum("tij,ti->tj", self.pose, rows)
            total += back if self.smooth is None else self.smooth.T @ back
            total += self.first.T @ np.einsum("tij,ti->tj", self.rate, rows)
        return total


def residual_scale(model: mujoco.MjModel, feet=FEET) -> np.ndarray:
    """(6,) 1 / body weight (N) for the slides and 1 / (body weight x COM height) (N m) for
    the hinges: the COM's height above the feet's lowest contact point at the model's
    reference pose (the standing height; measured from the world origin instead, a model
    whose root sits at the origin, as Rankin's, gave a negative height)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    contacts = foot_contacts(model, feet)
    lowest = min(float((points @ contacts.up).min()) for points in contacts.positions(data))
    height = float(data.subtree_com[0] @ contacts.up) - lowest
    return np.r_[np.full(3, 1 / weight), np.full(3, 1 / (weight * height))]


def root_problem(model: mujoco.MjModel, clip: Clip, stance: np.ndarray, feet=FEET,
                 contact_points="geoms", model_damping: bool = False,
                 linearise: bool = True, measured=None) -> RootProblem:
    """The linearised root balance of ``clip`` at its pose (module docstring); ``feet``,
    ``contact_points`` and ``model_damping`` as in :func:`static_optimization`. ``linearise``
    False leaves out the derivatives by the root's positions and velocities (``pose``, ``rate``
    None: the balance at the clip's own root, as the centre-of-mass shift needs it).
    ``measured`` (forces, points, moments; each (frames, feet, 3), N / m / N m, world frame;
    points and moments may be None), where a force plate gave the ground forces: they are
    subtracted from the root rows at their world points, which stay where they were measured
    as the root moves (as RRA applies them), and no pyramid is left to solve."""
    inverse = inverse_model(model, model_damping)
    contacts = foot_contacts(inverse, feet, contact_points)
    qpos, qvel, qacc = smoothed_derivatives(clip.qpos, clip.timestep_s)
    scale = residual_scale(model, feet)
    forces, points, moments = measured if measured is not None else (None, None, None)
    data, full = mujoco.MjData(inverse), np.zeros((model.nv, model.nv))
    bias, inertia, contact, pose_rows, rate_rows = [], [], [], [], []
    for index, (pose, velocity, acceleration, down) in enumerate(zip(qpos, qvel, qacc, stance)):
        data.qpos[:], data.qvel[:], data.qacc[:] = pose, velocity, acceleration
        less = None if forces is None else (lambda d, t=index: applied_loads(
            inverse, d, contacts.bodies, forces[t], None if points is None else points[t],
            None if moments is None else moments[t])[:ROOT_DOFS])
        mujoco.mj_inverse(inverse, data)
        mujoco.mj_fullM(inverse, data, full)
        bias.append(scale * (data.qfrc_inverse[:ROOT_DOFS] - (less(data) if less else 0.0)))
        inertia.append(scale[:, None] * full[:ROOT_DOFS, :ROOT_DOFS])
        if forces is None:
            open_columns = contacts.open_columns(np.asarray(down, bool))
            contact.append(scale[:, None] * contacts.matrix(data)[:ROOT_DOFS, open_columns])
        else:
            contact.append(np.zeros((ROOT_DOFS, 0)))
        if linearise:
            pose_rows.append(scale[:, None] * _root_derivative(inverse, data, pose, velocity,
                                                               acceleration, "qpos", less))
            rate_rows.append(scale[:, None] * _root_derivative(inverse, data, pose, velocity,
                                                               acceleration, "qvel"))
    second, first, smooth = (derivative_operator(len(qpos), clip.timestep_s, order)
                             for order in (2, 1, 0))
    pose_rows, rate_rows = (np.array(rows) if linearise else None
                            for rows in (pose_rows, rate_rows))
    return RootProblem(np.array(bias), np.array(inertia), contact, second, scale, first,
                       pose_rows, rate_rows, clip.timestep_s, smooth if linearise else None)


def _root_derivative(model, data, pose, velocity, acceleration, by: str,
                     less=None, step: float = 1e-6) -> np.ndarray:
    """(6, 6) derivative of the root rows of inverse dynamics (less the root rows ``less(data)``
    where given, e.g. measured loads) by the root's positions or velocities (``by``: "qpos" or
    "qvel"), central differences."""
    columns = []
    for dof in range(ROOT_DOFS):
        rows = []
        for sign in (1.0, -1.0):
            data.qpos[:], data.qvel[:], data.qacc[:] = pose, velocity, acceleration
            getattr(data, by)[dof] += sign * step
            mujoco.mj_inverse(model, data)
            rows.append(data.qfrc_inverse[:ROOT_DOFS] - (less(data) if less else 0.0))
        columns.append((rows[0] - rows[1]) / (2 * step))
    return np.array(columns).T


def cone_residuals(wanted: np.ndarray, contact: list[np.ndarray]) -> np.ndarray:
    """(frames, 6) each frame's ``wanted`` root rows less the best force its pyramid columns
    ``contact`` (non-negative weights) give."""
    from scipy.optimize import nnls

    residuals = wanted.copy()
    for frame, columns in enumerate(contact):
        if columns.shape[1]:
            weights, _ = nnls(columns, wanted[frame])
            residuals[frame] -= columns @ weights
    return residuals


def frame_residuals(problem: RootProblem, change: np.ndarray) -> np.ndarray:
    """(frames, 6) scaled root residuals after the root change ``change`` (frames, 6; m, rad),
    each frame's ground forces the best its pyramids allow."""
    return cone_residuals(problem.bias + problem.change(change), problem.contact)

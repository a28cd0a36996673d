"""One frame's balance for static optimisation: the QP's matrices from MuJoCo's inverse
dynamics, the generalised forces of given foot loads, and the inverse-dynamics model itself.

Units: N and N m (generalised forces), m (lengths, points, world frame), m/s, rad/s.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.errors import WorkbenchError
from workbench.gait import stance_thresholds
from workbench.inverse.foot_contact import Points, foot_contacts, ground_frame
from workbench.inverse.qp import ROOT_DOFS
from workbench.kinematics import dense_tendon_jacobian

FEET = ("r_pes", "l_pes")
"""The ostrich's feet: the bodies the ground may push."""


def inverse_model(model: mujoco.MjModel, model_damping: bool = False) -> mujoco.MjModel:
    """A copy of ``model`` for inverse dynamics: contacts off (the feet's forces are unknowns
    of the QP) and, unless ``model_damping``, no joint damping. The published ostrich gives
    every joint, the root's included, the same damping (5 N m s/rad, its default class): a
    simulation aid, not a tissue property. On ``cyclic`` it is 99 % of the mtp's RMS
    inverse-dynamics torque and 78 % of the ankle's, torques the muscles would have to
    supply in swing, and 18 N (2 % of body weight) of fore-aft drag on the root."""
    inverse = copy.deepcopy(model)
    inverse.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if not model_damping:
        inverse.dof_damping[:] = 0.0
    return inverse


def clip_stance_thresholds(model: mujoco.MjModel, qpos: np.ndarray, feet, timestep: float):
    """Per-foot stance thresholds (m, m/s) from the feet's centres of mass over ``qpos``."""
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in feet]
    positions = np.empty((len(qpos), len(ids), 3))
    for index, values in enumerate(qpos):
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        positions[index] = data.xipos[ids]
    up = ground_frame(model)[0]
    speed = np.linalg.norm(np.gradient(positions, timestep, axis=0), axis=2)
    return stance_thresholds(positions @ up, speed)


class FrameBalance:
    """The QP matrices of one frame (module docstring of ``static_optimization``)."""

    def __init__(self, model: mujoco.MjModel, muscles: np.ndarray, weights: np.ndarray,
                 feet: tuple[str, ...] = FEET, points: Points = "geoms"):
        self.model, self.muscles, self.weights = model, muscles, weights
        self.data = mujoco.MjData(model)
        self.tendons = model.actuator_trnid[muscles, 0]
        self.contacts = foot_contacts(model, feet, points)
        self.feet, self.up, self.pyramid = self.contacts.bodies, self.contacts.up, self.contacts.pyramid

    def matrices(self, qpos, qvel, qacc):
        model, data = self.model, self.data
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
        mujoco.mj_inverse(model, data)
        torque = data.qfrc_inverse.copy()
        jacobian = dense_tendon_jacobian(model, data)[self.tendons]  # muscles x nv
        lengths, velocities = data.ten_length[self.tendons], jacobian @ qvel
        gains, passive = np.empty(len(self.muscles)), np.empty(len(self.muscles))
        for k, actuator in enumerate(self.muscles):
            prm = model.actuator_gainprm[actuator, :9]
            lengthrange, acc0 = model.actuator_lengthrange[actuator], model.actuator_acc0[actuator]
            gains[k] = mujoco.mju_muscleGain(lengths[k], velocities[k], lengthrange, acc0, prm)
            passive[k] = mujoco.mju_muscleBias(lengths[k], lengthrange, acc0, prm)
        muscle = (jacobian * gains[:, None]).T  # nv x muscles
        contact = self.contacts.matrix(data)  # nv x (4 x contact points)
        return muscle, contact, torque - jacobian.T @ passive, data.xipos[self.feet].copy()

    def applied(self, forces: np.ndarray, points: np.ndarray | None = None,
                moments: np.ndarray | None = None) -> np.ndarray:
        """:func:`applied_loads` on the feet at the pose of the last :meth:`matrices` call."""
        return applied_loads(self.model, self.data, self.feet, forces, points, moments)


def applied_loads(model: mujoco.MjModel, data: mujoco.MjData, bodies, forces: np.ndarray,
                  points: np.ndarray | None = None,
                  moments: np.ndarray | None = None) -> np.ndarray:
    """Generalised force (nv,) of forces (bodies, 3; N, world frame) on ``bodies`` (ids) at
    world ``points`` (bodies, 3; m; None: their centres of mass), with free ``moments``
    (bodies, 3; N m, world frame; None: none), at ``data``'s pose (kinematics computed)."""
    total = np.zeros(model.nv)
    for index, (body, force) in enumerate(zip(bodies, forces)):
        translation, rotation = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        if points is None:
            mujoco.mj_jacBodyCom(model, data, translation, rotation, body)
        else:
            mujoco.mj_jac(model, data, translation, rotation, np.asarray(points[index], float),
                          body)
        total += translation.T @ force
        if moments is not None:
            total += rotation.T @ moments[index]
    return total


@dataclass
class GivenLoads:
    """Measured foot loads (frames, feet, 3; world frame), or ``forces`` None: solved."""

    forces: np.ndarray | None
    points: np.ndarray | None
    moments: np.ndarray | None

    @classmethod
    def checked(cls, forces, points, moments, shape) -> GivenLoads:
        for name, values in (("measured_forces", forces), ("measured_points", points),
                             ("measured_moments", moments)):
            if values is not None and np.shape(values) != shape:
                raise WorkbenchError(f"{name} must have shape {shape}, got {np.shape(values)}")
        if forces is None and (points is not None or moments is not None):
            raise WorkbenchError("measured_points and measured_moments need measured_forces")
        return cls(forces, points, moments)

    def less(self, frame: FrameBalance, rhs: np.ndarray, index: int) -> np.ndarray:
        """``rhs`` less the generalised force of frame ``index``'s measured loads."""
        if self.forces is None:
            return rhs
        return rhs - frame.applied(*(None if values is None else values[index]
                                     for values in (self.forces, self.points, self.moments)))


@dataclass
class PerFrame:
    """The per-frame arrays ``static_optimization`` fills (its result's units: N, N m, m)."""

    activations: np.ndarray
    forces: np.ndarray
    points: np.ndarray
    moments: np.ndarray
    residuals: np.ndarray
    reserves: np.ndarray
    stance: np.ndarray
    infeasible: np.ndarray

    @classmethod
    def empty(cls, frames: int, muscles: int, feet: int, nv: int) -> PerFrame:
        loads = [np.zeros((frames, feet, 3)) for _ in range(3)]
        return cls(np.zeros((frames, muscles)), *loads, np.zeros((frames, ROOT_DOFS)),
                   np.zeros((frames, nv - ROOT_DOFS)), np.zeros((frames, feet), dtype=bool),
                   np.zeros(frames, dtype=bool))

    def store(self, index, x, bounds, open_columns, frame: FrameBalance, measured: GivenLoads,
              positions) -> None:
        """Frame ``index``'s QP solution ``x`` (``workbench.inverse.qp.solve_frame``)."""
        muscles, nv = self.activations.shape[1], len(self.residuals[0]) + len(self.reserves[0])
        self.activations[index] = np.clip(x[:muscles], *(bounds or (0, 1)))
        beta = x[muscles:muscles + len(open_columns)]
        beta = np.where(open_columns, np.maximum(beta, 0.0), 0.0)  # solver tolerance
        if measured.forces is None:
            self.forces[index], self.points[index], self.moments[index] = \
                frame.contacts.resultants(frame.data, beta)
        else:
            self.forces[index] = measured.forces[index]
            self.points[index] = positions if measured.points is None else measured.points[index]
            if measured.moments is not None:
                self.moments[index] = measured.moments[index]
        self.residuals[index] = x[-nv:][:ROOT_DOFS]
        self.reserves[index] = x[-nv:][ROOT_DOFS:]

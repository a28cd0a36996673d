"""The trunk's centre of mass moved to agree with the motion, as OpenSim's RRA does.

A trunk whose centre of mass sits a little fore or aft, left or right, of the tabulated one
leaves a moment that gravity cannot balance in flight and the feet cannot in stance: a bias
of the root residual moments over the whole clip. Moving the trunk's centre of mass by
``shift`` (m, along the two axes of its own frame that lie nearest the horizontal at the
reference pose: x forward and y left for the ostrich, x and z for a model from OpenSim) changes
the root rows of inverse dynamics by G_t shift (central differences
of MuJoCo's inverse dynamics on the moved model, linear to within the second order of the
shift), so the shift minimises

    sum over interior frames t of  min over beta_t >= 0 of |W (b_t + G_t shift - C_t beta_t)|^2

(the residual reduction's root balance, ``root_problem.RootProblem``), within
``MAX_COM_SHIFT_M`` of the table. The vertical coordinate is left alone (gravity gives it no
moment arm), and so is the mass: in flight the root residual is the mass times the
motion's departure from a ballistic path, so a lighter bird always fits better, and without
force plates nothing else says what the bird weighed.
"""

from __future__ import annotations

import copy
import dataclasses

import mujoco
import numpy as np

from workbench.inverse.frame_balance import inverse_model
from workbench.inverse.qp import ROOT_DOFS
from workbench.inverse.root_problem import cone_residuals, root_problem
from workbench.inverse.smoothing import interior_frames, smoothed_derivatives
from workbench.kinematics import up_direction

MAX_COM_SHIFT_M = 0.03
"""Default bound on each horizontal coordinate of the trunk's centre-of-mass change: the
trunk's centre of mass from the CT bones' flesh envelopes lies 32 mm from the published
model's (reports/inertia), so it is known to about that."""


def trunk_body(model: mujoco.MjModel) -> int:
    """The body the root joints move (the trunk)."""
    return int(model.jnt_bodyid[0])


def horizontal_axes(model: mujoco.MjModel) -> tuple[int, int]:
    """The two axes of the trunk's frame most nearly horizontal at the reference pose (against
    gravity's direction), in increasing order: (0, 1) for the ostrich."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    frame = data.xmat[trunk_body(model)].reshape(3, 3)
    vertical = int(np.argmax(np.abs(frame.T @ up_direction(model))))
    return tuple(axis for axis in range(3) if axis != vertical)


def shifted_model(model: mujoco.MjModel, shift_m) -> mujoco.MjModel:
    """A copy of ``model`` whose trunk's centre of mass is moved by ``shift_m`` (3,), m, in
    the trunk's frame; its mass and its inertia about its centre of mass are kept."""
    moved = copy.deepcopy(model)
    moved.body_ipos[trunk_body(model)] += np.asarray(shift_m, float)
    return moved


def root_rows_by_shift(model: mujoco.MjModel, qpos, qvel, qacc, scale, axes,
                       step: float = 1e-4) -> np.ndarray:
    """(frames, 6, len(axes)) derivative of the scaled root rows of inverse dynamics (``model``
    as static optimisation uses it) by the trunk's centre-of-mass shift along ``axes``."""
    columns = []
    for axis in axes:
        rows = []
        for sign in (1.0, -1.0):
            shift = np.zeros(3)
            shift[axis] = sign * step
            moved = shifted_model(model, shift)
            data = mujoco.MjData(moved)
            values = []
            for pose, velocity, acceleration in zip(qpos, qvel, qacc):
                data.qpos[:], data.qvel[:], data.qacc[:] = pose, velocity, acceleration
                mujoco.mj_inverse(moved, data)
                values.append(data.qfrc_inverse[:ROOT_DOFS] * scale)
            rows.append(np.array(values))
        columns.append((rows[0] - rows[1]) / (2 * step))
    return np.stack(columns, axis=-1)


def com_shift(bias: np.ndarray, contact: list[np.ndarray], by_shift: np.ndarray, axes,
              bound_m: float = MAX_COM_SHIFT_M) -> np.ndarray:
    """(3,) the trunk's centre-of-mass shift (m, trunk frame) that minimises the module
    docstring's objective over the frames given: ``bias`` (frames, 6) and ``contact`` the
    scaled root rows and pyramid columns (``root_problem.root_problem``), ``by_shift``
    their derivative along ``axes`` (:func:`root_rows_by_shift`); each shifted coordinate within
    ``bound_m``."""
    from scipy.optimize import minimize

    slopes = by_shift * bound_m

    def objective(unit):
        residuals = cone_residuals(bias + slopes @ unit, contact)
        return 0.5 * float((residuals ** 2).sum()), np.einsum("tik,ti->k", slopes, residuals)

    solution = minimize(objective, np.zeros(len(axes)), jac=True, method="L-BFGS-B",
                        bounds=[(-1.0, 1.0)] * len(axes))
    shift = np.zeros(3)
    shift[list(axes)] = solution.x * bound_m
    return shift


def with_com_shift(model, clip, problem, bound_m: float,
                   model_damping: bool, given=None):
    """The trunk's centre-of-mass shift over the interior frames (:func:`com_shift`; or
    ``given``) and ``problem`` (a ``root_problem.RootProblem`` of ``clip``) with its
    root rows moved by it."""
    axes, by_shift, inside = _shift_slopes(model, clip, problem, model_damping)
    com = np.asarray(given, float) if given is not None else com_shift(
        problem.bias[inside], [problem.contact[i] for i in inside], by_shift[inside], axes,
        bound_m)
    moved = problem.bias + by_shift @ com[list(axes)]
    return dataclasses.replace(problem, bias=moved), com


def _shift_slopes(model, clip, problem, model_damping: bool):
    """(horizontal axes, root rows' derivative by the shift, interior frame indices)."""
    qpos, qvel, qacc = smoothed_derivatives(clip.qpos, clip.timestep_s)
    axes = horizontal_axes(model)
    by_shift = root_rows_by_shift(inverse_model(model, model_damping), qpos, qvel, qacc,
                                  problem.scale, axes)
    return axes, by_shift, np.flatnonzero(interior_frames(len(qpos)))


def shared_com_shift(model: mujoco.MjModel, clips: list, stances: list[np.ndarray],
                     bound_m: float = MAX_COM_SHIFT_M, **contact) -> np.ndarray:
    """(3,) one trunk centre-of-mass shift (m, trunk frame) for several clips of one bird: the
    ``com_adjustment`` objective summed over all their interior frames, each clip's root
    balance at its pose as given with its stance (e.g. a first static optimisation's);
    ``contact`` as ``root_problem.root_problem`` takes it."""
    biases, contacts, slopes = [], [], []
    for clip, stance in zip(clips, stances):
        problem = root_problem(model, clip, stance, linearise=False, **contact)
        axes, by_shift, inside = _shift_slopes(model, clip, problem,
                                               contact.get("model_damping", False))
        biases.append(problem.bias[inside])
        contacts += [problem.contact[i] for i in inside]
        slopes.append(by_shift[inside])
    return com_shift(np.concatenate(biases), contacts, np.concatenate(slopes),
                     horizontal_axes(model), bound_m)

"""Static optimisation: muscle activations and excitations from a motion clip.

Per frame, with joint velocities and accelerations from Savitzky–Golay
smoothed positions and MuJoCo's inverse dynamics (contacts off, passive joint
forces included), solve the QP

    minimise   sum_i w_i a_i^2 + W_r |r|^2 + eps |beta|^2
    subject to sum_i a_i G_i m_i + P + J_c^T D beta + S r = tau,
               0 <= a_i <= 1,  beta >= 0 (stance feet; 0 in swing)

with G_i the active force-length-velocity force of muscle i (N, negative:
pulling), m_i its moment arms (tendon Jacobian, m), P the passive muscle
forces, beta the weights of a 4-sided friction pyramid (mu = 0.7) at each
foot's centre of mass (forces in N, world frame), and r residual forces on
the six root joints. Activations become excitations by inverting MuJoCo's
activation dynamics (tau_act (0.5 + 1.5 a), tau_deact / (0.5 + 1.5 a)).

Options, both chosen on mechanical grounds (never on the EMG they are compared
with): ``weighting="volume"`` weights each squared activation by the muscle's
volume, w_i = V_i / mean(V), V_i ∝ F_max,i L0_i (PCSA × optimal fibre length at
one specific tension), so that big muscles are not spared; and
``activation_dynamics=True`` bounds each frame's activations by what the
activation dynamics can reach from the previous frame's in one clip step
(full excitation up, none down; MuJoCo's dynamics, integrated in sub-steps),
so that the excitations that produce them exist within [0, 1]; they are found
by inverting the same step.
Solver: exact bounded least squares (``workbench.inverse.qp``). Frames it cannot solve are
flagged (``infeasible``), not hidden.
"""

from __future__ import annotations

import io
import time as clock
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from workbench.clips import Clip, check_clip_joints
from workbench.errors import WorkbenchError
from workbench.gait import contact_from_kinematics
from workbench.inverse.activation import (
    activation_bounds,
    excitations_from_activations,
    excitations_through_steps,
    volume_weights,
)
from workbench.inverse.foot_contact import Points
from workbench.inverse.foot_contact import toe_stance as foot_stance_on_toes
from workbench.inverse.frame_balance import (
    FEET,
    FrameBalance,
    GivenLoads,
    PerFrame,
    clip_stance_thresholds,
    inverse_model,
)
from workbench.inverse.qp import solve_frame
from workbench.inverse.smoothing import smoothed_derivatives
from workbench.outputs import write_files_atomically


@dataclass
class StaticOptimizationResult:
    """Per-frame results (arrays with frames first); see :func:`result_arrays`."""

    time_s: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    activations: np.ndarray
    excitations: np.ndarray
    contact_forces: np.ndarray
    """(frames, feet, 3) N, world frame, force of the ground on each foot."""
    residuals: np.ndarray
    """(frames, 6) root residual generalised forces (N for slides, N m for hinges)."""
    reserves: np.ndarray
    """(frames, nv - 6) reserve torques on the other joints, N m."""
    stance: np.ndarray
    infeasible: np.ndarray
    muscle_names: list[str]
    joint_names: list[str]
    seconds: float = 0.0
    feet: tuple[str, ...] = field(default=FEET)
    qacc: np.ndarray | None = None
    """(frames, nv) the smoothed accelerations the balance used."""
    contact_points: np.ndarray | None = None
    """(frames, feet, 3) m, world frame: each foot's centre of pressure (the foot's COM when
    ``contact_points="com"`` or the forces were measured)."""
    root_shift: np.ndarray | None = None
    """(frames, 6) how residual reduction moved the root (m, rad); None: not reduced."""
    reduction_passes: object = None
    """The residual reduction's table per pass (a DataFrame; None: not reduced)."""
    contact_moments: np.ndarray | None = None
    """(frames, feet, 3) N m, world frame: the moment of each foot's contact forces about its
    centre of pressure (a free moment; zero for one contact point)."""
    joint_damping: np.ndarray | None = None
    """(nv,) the joint damping the balance included, N m s/rad for hinges, N s/m for slides
    (zeros: none, static optimisation's default; see ``inverse_model``)."""
    com_shift: np.ndarray | None = None
    """(3,) m, trunk frame: how residual reduction moved the trunk's centre of mass (the model
    solved on is ``com_adjustment.shifted_model(model, com_shift)``); None: not reduced."""


def static_optimization(model: mujoco.MjModel, clip: Clip, residual_weight: float = 1e3,
                        reserve_weight: float = 1e2, muscle_weights: np.ndarray | None = None,
                        epsilon: float = 1e-8, stance_height_m: float = 0.07,
                        stance_speed_m_s: float = 2.0, measured_forces: np.ndarray | None = None,
                        progress=None, feet: tuple[str, ...] = FEET,
                        stance_from_clip: bool = False, weighting: str = "uniform",
                        activation_dynamics: bool = False, contact_points: Points = "geoms",
                        stance: np.ndarray | None = None, toe_stance: bool = True,
                        model_damping: bool = False, measured_points: np.ndarray | None = None,
                        measured_moments: np.ndarray | None = None) -> StaticOptimizationResult:
    """Activations, excitations, foot forces, root residuals and joint reserves per clip frame.

    Weights are per squared unit: activations (muscle_weights, default 1),
    root residuals (N or N m, ``residual_weight``) and the reserve torques on
    every other joint (N m, ``reserve_weight``) that cover what the muscles
    cannot, e.g. a joint crossed by muscles pulling one way only. A foot is in
    stance while its centre of mass is below ``stance_height_m`` and slower
    than ``stance_speed_m_s`` (on the cyclic running clip: duty factor ~0.37).
    ``measured_forces`` (frames, feet, 3; N, world frame), where a force plate gave them,
    are applied instead of solved: at ``measured_points`` (frames, feet, 3; m, world frame;
    the centres of pressure), else at each foot's centre of mass, with the free moments
    ``measured_moments`` (frames, feet, 3; N m, world frame) where given
    (:func:`workbench.opensim.ground_contact.measured_ground_loads` reads them from OpenSim's
    ExternalLoads).
    ``feet``: the bodies the ground may push (heights measured against gravity).
    ``stance_from_clip``: per-foot thresholds from the clip's own foot trajectories
    (:func:`workbench.gait.stance_thresholds`) replace the two constants.
    ``weighting`` ('uniform' or 'volume', used when ``muscle_weights`` is not given) and
    ``activation_dynamics``: see the module docstring. ``contact_points``: where the
    ground pushes each foot (``workbench.inverse.foot_contact``). ``stance`` (frames, feet;
    bool), where given, says which feet are down instead of the thresholds.
    ``toe_stance`` (default): a foot also stands while its lowest contact point is on the
    floor and planted (:func:`workbench.inverse.foot_contact.toe_stance`), as through
    toe-off; False: the thresholds alone. ``model_damping``: keep the model's joint damping
    in the inverse dynamics (:func:`inverse_model`; default: none).
    """
    start = clock.perf_counter()
    inverse = inverse_model(model, model_damping)
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    weights = _muscle_weights(model, muscles, muscle_weights, weighting)
    check_clip_joints(model, clip)
    qpos, qvel, qacc = smoothed_derivatives(clip.qpos, clip.timestep_s)
    frame = FrameBalance(inverse, muscles, weights, tuple(feet), contact_points)
    out = PerFrame.empty(len(qpos), len(muscles), len(feet), model.nv)
    measured = GivenLoads.checked(measured_forces, measured_points, measured_moments,
                                 out.forces.shape)
    if stance is not None and np.shape(stance) != out.stance.shape:
        raise WorkbenchError(f"stance must have shape {out.stance.shape}, got {np.shape(stance)}")
    if stance_from_clip:
        stance_height_m, stance_speed_m_s = clip_stance_thresholds(inverse, qpos, feet,
                                                                   clip.timestep_s)
    if stance is None:
        on_toes = foot_stance_on_toes(inverse, frame.contacts, qpos, clip.timestep_s) \
            if toe_stance else np.zeros_like(out.stance)
        stance = _StanceRule(on_toes, stance_height_m, stance_speed_m_s, clip.timestep_s)
    dynamics = model.actuator_dynprm[muscles, :2] if activation_dynamics else None
    penalties = (residual_weight, reserve_weight, epsilon)
    for index in range(len(qpos)):
        _solve_one_frame(frame, out, index, (qpos, qvel, qacc), stance, measured, dynamics,
                         penalties, clip.timestep_s)
        if progress:
            progress(1)
    return _result(model, clip, muscles, out, qpos, qvel, qacc, inverse, activation_dynamics,
                   tuple(feet), clock.perf_counter() - start)


@dataclass
class _StanceRule:
    """Which feet are down from the kinematics: on their toes, or low and slow enough."""

    on_toes: np.ndarray
    height_m: float
    speed_m_s: float
    timestep_s: float
    previous: np.ndarray | None = None

    def at(self, index: int, positions: np.ndarray, up: np.ndarray) -> np.ndarray:
        """Stance of each foot at frame ``index`` (called in frame order)."""
        speed = np.zeros(len(positions)) if self.previous is None else \
            np.linalg.norm(positions - self.previous, axis=1) / self.timestep_s
        self.previous = positions
        return self.on_toes[index] | contact_from_kinematics(positions @ up, speed,
                                                             self.height_m, self.speed_m_s)


def _solve_one_frame(frame: FrameBalance, out: PerFrame, index: int, kinematics, stance,
                     measured: GivenLoads, dynamics, penalties: tuple, timestep_s: float) -> None:
    """Solve frame ``index``'s balance and store it in ``out``; ``stance`` is given per frame
    (frames, feet) or a :class:`_StanceRule`; ``dynamics`` (muscles, 2) the activation and
    deactivation time constants (s) when activation dynamics bound the activations."""
    qpos, qvel, qacc = (values[index] for values in kinematics)
    muscle, contact, rhs, positions = frame.matrices(qpos, qvel, qacc)
    rhs = measured.less(frame, rhs, index)
    out.stance[index] = stance.at(index, positions, frame.up) \
        if isinstance(stance, _StanceRule) else stance[index]
    bounds = activation_bounds(out.activations[index - 1], timestep_s, dynamics[:, 0],
                               dynamics[:, 1]) if dynamics is not None and index else None
    open_columns = frame.contacts.open_columns(out.stance[index] & (measured.forces is None))
    residual_weight, reserve_weight, epsilon = penalties
    x, out.infeasible[index] = solve_frame(muscle, contact, rhs, open_columns, frame.weights,
                                           residual_weight, reserve_weight, epsilon, bounds)
    out.store(index, x, bounds, open_columns, frame, measured, positions)


def _result(model, clip: Clip, muscles, out: PerFrame, qpos, qvel, qacc, inverse,
            activation_dynamics: bool, feet: tuple[str, ...], seconds: float
            ) -> StaticOptimizationResult:
    """The result of the solved frames, with excitations from the activations."""
    dyn = model.actuator_dynprm[muscles]
    invert = excitations_through_steps if activation_dynamics else excitations_from_activations
    excitations = invert(out.activations, clip.timestep_s, dyn[:, 0], dyn[:, 1])
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in muscles]
    joints = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    return StaticOptimizationResult(
        np.arange(len(qpos)) * clip.timestep_s, qpos, qvel, out.activations, excitations,
        out.forces, out.residuals, out.reserves, out.stance, out.infeasible, names, joints,
        seconds, feet, qacc, contact_points=out.points,
        contact_moments=out.moments, joint_damping=inverse.dof_damping.copy())


def _muscle_weights(model, muscles: np.ndarray, muscle_weights, weighting: str) -> np.ndarray:
    """Each muscle's weight in the activation cost (``static_optimization``'s options)."""
    if weighting not in ("uniform", "volume"):
        raise WorkbenchError(f"unknown weighting {weighting!r}; use uniform or volume")
    weights = np.asarray(muscle_weights, float) if muscle_weights is not None else (
        volume_weights(model, muscles) if weighting == "volume" else np.ones(len(muscles)))
    if weights.shape != (len(muscles),) or not (np.isfinite(weights) & (weights >= 0)).all():
        raise WorkbenchError(f"muscle_weights must be {len(muscles)} numbers >= 0, one per muscle")
    return weights


def result_arrays(result: StaticOptimizationResult) -> dict[str, np.ndarray]:
    """The per-frame file's arrays (the keys rollouts write, plus the solver's own)."""
    return {"time_s": result.time_s, "qpos": result.qpos, "qvel": result.qvel,
            "activations": result.activations, "excitations": result.excitations,
            "contact_forces": result.contact_forces, "residuals": result.residuals,
            "reserves": result.reserves,
            "stance": result.stance, "infeasible": result.infeasible,
            "actuator_names": np.array(result.muscle_names),
            "joint_names": np.array(result.joint_names), "feet": np.array(result.feet),
            # enough to recompute the balance from the file alone:
            "qacc": result.qacc, "contact_bodies": np.array(result.feet),
            "contact_points": result.contact_points, "contact_moments": result.contact_moments,
            **({"joint_damping": result.joint_damping}
               if result.joint_damping is not None else {}),
            **({"root_shift": result.root_shift} if result.root_shift is not None else {}),
            **({"com_shift": result.com_shift} if result.com_shift is not None else {})}


def write_result(result: StaticOptimizationResult, path: Path | str) -> Path:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **result_arrays(result))
    write_files_atomically({Path(path): buffer.getvalue()})
    return Path(path)

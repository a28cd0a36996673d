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
Solver: exact bounded least squares (``workbench.control.qp``). Frames it cannot solve are
flagged (``infeasible``), not hidden.
"""

from __future__ import annotations

import dataclasses
import time as clock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from workbench.control.activation import (activation_bounds, excitations_from_activations,
                                          excitations_through_steps, volume_weights)
from workbench.control.foot_contact import (PYRAMID_MU, Points, ground_frame,  # noqa: F401
                                            toe_stance as foot_stance_on_toes)
from workbench.control.frame_balance import (FEET, FrameBalance, GivenLoads, PerFrame,  # noqa: F401
                                             clip_stance_thresholds, inverse_model)
from workbench.control.qp import ROOT_DOFS, solve_frame
from workbench.control.smoothing import (SMOOTHING_WINDOW, interior_frames,  # noqa: F401
                                         smoothed_derivatives)
from workbench.config import option, path_field
from workbench.gait import contact_from_kinematics
from workbench.mocap.clips import Clip, check_clip_joints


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
    (:func:`workbench.build.ground_contact.measured_ground_loads` reads them from OpenSim's
    ExternalLoads).
    ``feet``: the bodies the ground may push (heights measured against gravity).
    ``stance_from_clip``: per-foot thresholds from the clip's own foot trajectories
    (:func:`workbench.gait.stance_thresholds`) replace the two constants.
    ``weighting`` ('uniform' or 'volume', used when ``muscle_weights`` is not given) and
    ``activation_dynamics``: see the module docstring. ``contact_points``: where the
    ground pushes each foot (``workbench.control.foot_contact``). ``stance`` (frames, feet;
    bool), where given, says which feet are down instead of the thresholds.
    ``toe_stance`` (default): a foot also stands while its lowest contact point is on the
    floor and planted (:func:`workbench.control.foot_contact.toe_stance`), as through
    toe-off; False: the thresholds alone. ``model_damping``: keep the model's joint damping
    in the inverse dynamics (:func:`inverse_model`; default: none).
    """
    start = clock.perf_counter()
    inverse = inverse_model(model, model_damping)
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    weights = _muscle_weights(model, muscles, muscle_weights, weighting)
    dyn = model.actuator_dynprm[muscles]
    check_clip_joints(model, clip)
    qpos, qvel, qacc = smoothed_derivatives(clip.qpos, clip.timestep_s)
    frame = FrameBalance(inverse, muscles, weights, tuple(feet), contact_points)
    out = PerFrame.empty(len(qpos), len(muscles), len(feet), model.nv)
    measured = GivenLoads.checked(measured_forces, measured_points, measured_moments,
                                 out.forces.shape)
    if stance is not None and np.shape(stance) != out.stance.shape:
        raise ValueError(f"stance must have shape {out.stance.shape}, got {np.shape(stance)}")
    if stance_from_clip:
        stance_height_m, stance_speed_m_s = clip_stance_thresholds(inverse, qpos, feet,
                                                                   clip.timestep_s)
    on_toes = foot_stance_on_toes(inverse, frame.contacts, qpos, clip.timestep_s) \
        if toe_stance and stance is None else np.zeros_like(out.stance)
    previous = None
    for index in range(len(qpos)):
        muscle, contact, rhs, positions = frame.matrices(qpos[index], qvel[index], qacc[index])
        rhs = measured.less(frame, rhs, index)
        speed = np.zeros(len(feet)) if previous is None else \
            np.linalg.norm(positions - previous, axis=1) / clip.timestep_s
        previous = positions
        out.stance[index] = stance[index] if stance is not None else on_toes[index] | \
            contact_from_kinematics(positions @ frame.up, speed, stance_height_m, stance_speed_m_s)
        bounds = activation_bounds(out.activations[index - 1], clip.timestep_s, dyn[:, 0],
                                   dyn[:, 1]) if activation_dynamics and index else None
        open_columns = frame.contacts.open_columns(out.stance[index] & (measured.forces is None))
        x, out.infeasible[index] = solve_frame(muscle, contact, rhs, open_columns, weights,
                                               residual_weight, reserve_weight, epsilon, bounds)
        out.store(index, x, bounds, open_columns, frame, measured, positions)
        if progress:
            progress(1)
    invert = excitations_through_steps if activation_dynamics else excitations_from_activations
    excitations = invert(out.activations, clip.timestep_s, dyn[:, 0], dyn[:, 1])
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in muscles]
    joints = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    return StaticOptimizationResult(
        np.arange(len(qpos)) * clip.timestep_s, qpos, qvel, out.activations, excitations,
        out.forces, out.residuals, out.reserves, out.stance, out.infeasible, names, joints,
        clock.perf_counter() - start, tuple(feet), qacc, contact_points=out.points,
        contact_moments=out.moments)


def _muscle_weights(model, muscles: np.ndarray, muscle_weights, weighting: str) -> np.ndarray:
    """Each muscle's weight in the activation cost (``static_optimization``'s options)."""
    if weighting not in ("uniform", "volume"):
        raise ValueError(f"unknown weighting {weighting!r}; use uniform or volume")
    weights = np.asarray(muscle_weights, float) if muscle_weights is not None else (
        volume_weights(model, muscles) if weighting == "volume" else np.ones(len(muscles)))
    if weights.shape != (len(muscles),) or not (np.isfinite(weights) & (weights >= 0)).all():
        raise ValueError(f"muscle_weights must be {len(muscles)} numbers >= 0, one per muscle")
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
            **({"root_shift": result.root_shift} if result.root_shift is not None else {}),
            **({"com_shift": result.com_shift} if result.com_shift is not None else {})}


def write_result(result: StaticOptimizationResult, path: Path | str) -> Path:
    import io

    from workbench.outputs import write_files_atomically

    buffer = io.BytesIO()
    np.savez_compressed(buffer, **result_arrays(result))
    write_files_atomically({Path(path): buffer.getvalue()})
    return Path(path)


@dataclass
class StaticOptimizationConfig:
    """What ``ostrich-static-opt`` solves and writes."""

    clip: str = option("motion clip (see workbench.mocap.list_clips())", "cyclic")
    variant: str = option(
        "model variant, a name in the tables' model.yaml: for the project's, full (wrapping "
        "repaired by ostrich-repair-paths), published (the published OstrichRL wrapping, for "
        "comparison) or flexion-first (full with the hips' hinges flexion first; a clip of full "
        "is converted to it)", "full")
    out_file: Path | None = path_field("per-frame result file to write (.npz)", old_flags=("--out",))
    residual_weight: float = option("weight of squared root residuals (N, N m)", 1e3)
    reserve_weight: float = option("weight of squared joint reserve torques (N m)", 1e2)
    stance_height_m: float = option("a foot below this (centre of mass) and slow is in stance", 0.07)
    stance_speed_m_s: float = option("a foot slower than this and low is in stance", 2.0)
    toe_stance: bool = option("a foot also stands while its lowest contact point is on the floor "
                              "(within 5 cm of the clip's lowest) and slower than 1 m/s, as "
                              "through toe-off when the rest of the foot has risen; "
                              "--no-toe-stance: the thresholds alone", True)
    stance_from_clip: bool = option("derive each foot's stance height and speed thresholds from "
                                    "its own trajectory in the clip (Otsu's split) instead of "
                                    "--stance-height-m / --stance-speed-m-s", False)
    tables: Path | None = path_field("muscle tables of another model (default: the project's "
                                     "ostrich); its clips are clips/<model name>/")
    specs: Path | None = path_field("skeleton specs of that model")
    feet: list[str] = option("a body the ground may push (repeatable)", list(FEET))
    weighting: Literal["uniform", "volume"] = option(
        "activation weights of the cost: uniform (sum a_i^2) or volume (sum V_i a_i^2, V_i "
        "from F_max and optimal fibre length)", "uniform")
    activation_dynamics: bool = option("bound each frame's activations by what activation "
                                       "dynamics reach from the previous frame's", False)
    residual_passes: int = option("passes of residual reduction (RRA-like: the root's "
                                  "trajectory changed, within bounds, until the ground can carry "
                                  "it; 2 suffice; 0: none)", 0)
    max_root_shift_m: float = option("residual reduction moves no root translation further "
                                     "than this from the clip's, m (Hicks et al. 2015 accept "
                                     "about 0.02)", 0.02)
    max_root_turn_deg: float = option("residual reduction turns no root rotation further than "
                                      "this from the clip's, degrees (the same guidelines' 2; "
                                      "0: rotations as measured)", 2.0)
    max_com_shift_m: float = option("residual reduction's first pass moves the trunk's centre "
                                    "of mass, fore-aft and sideways, by at most this, m (its "
                                    "CT estimate lies 0.032 from the published one; 0: as "
                                    "tabulated)", 0.03)
    contact_points: Literal["geoms", "com"] = option(
        "where the ground may push each foot: the centres of its collision geoms (a moving "
        "centre of pressure and a free moment) or its centre of mass", "geoms")
    model_damping: bool = option("keep the model's joint damping in the inverse dynamics (the "
                                 "published ostrich's 5 N m s/rad on every joint, a simulation "
                                 "aid); default: none", False)
    ground_forces: Path | None = path_field(
        "measured ground forces: an OpenSim ExternalLoads file (.xml) and the data file it "
        "names, forces, centres of pressure and free torques in ground, applied instead of "
        "solved (residual reduction then moves the root against them, as RRA does); a foot "
        "stands while it carries over 5 %% of body weight")
    ground_forces_start_s: float | None = option(
        "time in the force record of the clip's first frame, s (default: the record's first)",
        None)
    ground_forces_up: Literal["", "y", "z"] = option(
        "the force record's vertical axis: y (OpenSim's) for a z-up model turns every vector "
        "a quarter turn about x, as ostrich-mocap ik --up y turns markers; default: as "
        "recorded", "")
    progress: bool = option("show a progress bar", False)


LOADED_STANCE_FRACTION = 0.05
"""With measured ground forces, a foot stands while it carries more than this fraction of body
weight (a force plate's usual event threshold, about 40 N for an ostrich)."""


def measured_ground_options(model: mujoco.MjModel, path: Path, feet: tuple[str, ...], clip: Clip,
                            start_s: float | None = None, up: str = "") -> dict:
    """:func:`static_optimization`'s keyword arguments for the measured loads of ``path``
    (an OpenSim ExternalLoads file; ``start_s``, ``up``: see
    :func:`workbench.build.ground_contact.measured_ground_loads`) at ``clip``'s frames
    (:func:`loads_options`)."""
    from workbench.build.ground_contact import measured_ground_loads

    return loads_options(model, measured_ground_loads(path, feet, clip.frames, clip.timestep_s,
                                                      start_s, up))


def loads_options(model: mujoco.MjModel, loads) -> dict:
    """:func:`static_optimization`'s keyword arguments for measured ``loads`` (a
    ``ground_contact.MeasuredLoads``): applied as given, stance where a foot carries more than
    ``LOADED_STANCE_FRACTION`` of body weight."""
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    stance = loads.forces @ ground_frame(model)[0] > LOADED_STANCE_FRACTION * weight
    return dict(measured_forces=loads.forces, measured_points=loads.points,
                measured_moments=loads.moments, stance=stance, toe_stance=False)


def run(config: StaticOptimizationConfig) -> StaticOptimizationResult:
    """Static optimisation of ``config.clip`` on the built model (``config.variant``)."""
    from tqdm.auto import tqdm

    from workbench.build import build_model, load_source
    from workbench.mocap.clips import clip_for_model, load_clip
    from workbench.outputs import check_output

    check_output(config.out_file, option="--out-file")
    if config.residual_passes < 0:
        raise ValueError(f"--residual-passes must be at least 0, got {config.residual_passes}")
    if not (np.isfinite(config.max_root_shift_m) and config.max_root_shift_m > 0):
        raise ValueError(f"--max-root-shift-m must be a positive number, got "
                         f"{config.max_root_shift_m}")
    for name in ("max_root_turn_deg", "max_com_shift_m"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"--{name.replace('_', '-')} must be 0 or more, got {value}")
    for name in ("residual_weight", "reserve_weight", "stance_height_m", "stance_speed_m_s"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"--{name.replace('_', '-')} must be a positive number, got {value}")
    if (config.tables is None) != (config.specs is None):
        raise ValueError("give --tables and --specs together (another model), or neither")
    source = load_source(config.tables, config.specs)
    if config.variant not in source.variants:
        raise ValueError(f"--variant {config.variant}: the model's tables have no such variant "
                         f"({', '.join(source.variants)})")
    model = build_model(config.variant, source)
    entry = source.settings["variants"][config.variant] or {}
    base = build_model(entry["base"], source) if "base" in entry else None
    clip = clip_for_model(model, load_clip(config.clip, entry.get("model_name", "ostrich")), base)
    if clip.qpos.shape[1] != model.nq:
        raise ValueError(f"clip {clip.name} has {clip.qpos.shape[1]} joint positions per frame, "
                         f"variant {config.variant} {model.nq}: a clip of another model")
    options = dict(feet=tuple(config.feet), stance_from_clip=config.stance_from_clip,
                   toe_stance=config.toe_stance,
                   residual_weight=config.residual_weight, reserve_weight=config.reserve_weight,
                   stance_height_m=config.stance_height_m, stance_speed_m_s=config.stance_speed_m_s,
                   weighting=config.weighting, activation_dynamics=config.activation_dynamics,
                   contact_points=config.contact_points, model_damping=config.model_damping)
    if config.ground_forces is not None:
        options.update(measured_ground_options(model, config.ground_forces, tuple(config.feet),
                                               clip, config.ground_forces_start_s,
                                               config.ground_forces_up))
    with tqdm(total=clip.frames * (1 + config.residual_passes),
              desc=f"static optimisation {clip.name}", disable=not config.progress) as bar:
        if config.residual_passes:
            from workbench.control.residual_reduction import reduce_residuals

            reduced = reduce_residuals(model, clip, config.residual_passes, progress=bar.update,
                                       max_root_shift_m=config.max_root_shift_m,
                                       max_root_turn_rad=np.deg2rad(config.max_root_turn_deg),
                                       max_com_shift_m=config.max_com_shift_m, **options)
            result = dataclasses.replace(reduced.result, root_shift=reduced.root_shift,
                                         reduction_passes=reduced.passes,
                                         com_shift=reduced.com_shift_m)
        else:
            result = static_optimization(model, clip, progress=bar.update, **options)
    if config.out_file:
        write_result(result, config.out_file)
    return result

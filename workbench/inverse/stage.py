"""The static optimisation stage (``ostrich-static-opt``): a clip on a built model, optionally
with residual reduction and measured ground forces, as ``run(config) -> result``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
from tqdm.auto import tqdm

from workbench.build import build_model, load_source
from workbench.clips import Clip, clip_for_model, load_clip
from workbench.config import ModelOptions, option, path_field
from workbench.errors import WorkbenchError
from workbench.inverse.foot_contact import ground_frame
from workbench.inverse.frame_balance import FEET
from workbench.inverse.residual_reduction import reduce_residuals
from workbench.inverse.static_optimization import StaticOptimizationResult, static_optimization, write_result
from workbench.opensim.ground_contact import measured_ground_loads
from workbench.outputs import FORCE_HELP, check_new_output


@dataclass
class StaticOptimizationConfig(ModelOptions):
    """What ``ostrich-static-opt`` solves and writes."""

    clip: str = option("motion clip (see workbench.mocap.list_clips())", "cyclic")
    variant: str = option(
        "model variant, a name in the tables' model.yaml: for the project's, full (wrapping "
        "repaired by ostrich-repair-paths), published (the published OstrichRL wrapping, for "
        "comparison) or flexion-first (full with the hips' hinges flexion first; a clip of full "
        "is converted to it)", "full")
    out_file: Path | None = path_field("per-frame result file to write (.npz)")
    force: bool = option(FORCE_HELP, False)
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
    :func:`workbench.opensim.ground_contact.measured_ground_loads`) at ``clip``'s frames
    (:func:`loads_options`)."""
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
    check_new_output(config.out_file, option="--out-file", force=config.force)
    _check_numbers(config)
    model, clip = _model_and_clip(config)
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
        result = _solve(model, clip, options, config, bar.update)
    if config.out_file:
        write_result(result, config.out_file)
    return result


def _check_numbers(config: StaticOptimizationConfig) -> None:
    """A WorkbenchError naming the first option outside its range."""
    if config.residual_passes < 0:
        raise WorkbenchError(f"--residual-passes must be at least 0, got {config.residual_passes}")
    if not (np.isfinite(config.max_root_shift_m) and config.max_root_shift_m > 0):
        raise WorkbenchError(f"--max-root-shift-m must be a positive number, got "
                             f"{config.max_root_shift_m}")
    for name in ("max_root_turn_deg", "max_com_shift_m"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value >= 0):
            raise WorkbenchError(f"--{name.replace('_', '-')} must be 0 or more, got {value}")
    for name in ("residual_weight", "reserve_weight", "stance_height_m", "stance_speed_m_s"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value > 0):
            raise WorkbenchError(f"--{name.replace('_', '-')} must be a positive number, got {value}")


def _model_and_clip(config: StaticOptimizationConfig):
    """The built model of ``config.variant`` and ``config.clip`` on it."""
    if (config.tables is None) != (config.specs is None):
        raise WorkbenchError("give --tables and --specs together (another model), or neither")
    source = load_source(config.tables, config.specs)
    if config.variant not in source.variants:
        raise WorkbenchError(f"--variant {config.variant}: the model's tables have no such variant "
                             f"({', '.join(source.variants)})")
    model = build_model(config.variant, source)
    entry = source.settings["variants"][config.variant] or {}
    base = build_model(entry["base"], source) if "base" in entry else None
    clip = clip_for_model(model, load_clip(config.clip, entry.get("model_name", "ostrich")), base)
    if clip.qpos.shape[1] != model.nq:
        raise WorkbenchError(f"clip {clip.name} has {clip.qpos.shape[1]} joint positions per frame, "
                             f"variant {config.variant} {model.nq}: a clip of another model")
    return model, clip


def _solve(model, clip, options: dict, config: StaticOptimizationConfig, progress):
    """Static optimisation, after ``config.residual_passes`` of residual reduction if any."""
    if not config.residual_passes:
        return static_optimization(model, clip, progress=progress, **options)
    reduced = reduce_residuals(model, clip, config.residual_passes, progress=progress,
                               max_root_shift_m=config.max_root_shift_m,
                               max_root_turn_rad=np.deg2rad(config.max_root_turn_deg),
                               max_com_shift_m=config.max_com_shift_m, **options)
    return dataclasses.replace(reduced.result, root_shift=reduced.root_shift,
                               reduction_passes=reduced.passes, com_shift=reduced.com_shift_m)

"""The calibration stage: ``run(CalibrateConfig) -> CalibrationResult``."""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import pandas as pd
from tqdm.auto import tqdm

from workbench.build import build_model, load_source
from workbench.calibrate.anatomy import MuscleJoints, joint_names, muscle_joints, parse_pose, pose_text
from workbench.calibrate.architecture import range_from_architecture
from workbench.calibrate.builtin import builtin_length_range
from workbench.calibrate.jumps import dedupe, jumps_at, scan_jumps, swept_joints
from workbench.calibrate.lengths import Extreme, LengthModel, diverse_starts, refine, sample_extremes
from workbench.calibrate.moment_arms import moment_arm_curves
from workbench.config import ModelOptions, option, path_field
from workbench.errors import WorkbenchError, check_names
from workbench.outputs import FORCE_HELP, check_output

CANDIDATES = 40
"""Best samples kept per extreme, from which diverse refinement starts are chosen."""
RESOLUTION_M = 1e-6
"""Calibrated ranges are rounded outwards to this (1 µm), so tables stay readable."""


@dataclass
class CalibrateConfig(ModelOptions):
    """What ``ostrich-calibrate`` computes and writes."""

    out: Path | None = path_field("folder for length_ranges.csv, the report and its figures")
    samples: int = option("random joint poses sampled within the joint limits", 4000)
    starts: int = option("best samples each extreme is refined from (0: no refinement)", 3)
    max_iterations: int = option("L-BFGS-B iterations per refinement", 60)
    threads: int = option("threads that sample poses in parallel (default: one per core)",
                          os.cpu_count() or 1)
    seed: int = option("random seed of the pose sampling", 0)
    builtin: bool = option("also run MuJoCo's mj_setLengthRange on each muscle (slow)", False)
    builtin_muscles: list[str] = option("limit --builtin to these muscles", [])
    moment_arm_points: int = option("joint positions per moment-arm curve", 41)
    jump_poses: int = option("random base poses from which every crossed joint is swept for "
                             "muscle-length jumps (0: no path-jump scan)", 10)
    jump_steps: int = option("steps of each path-jump sweep over a joint's range", 100)
    figures: bool = option("draw the report's figures", True)
    write_tables: bool = option("write the calibrated lengthrange (and range) into muscles.csv", False)
    progress: bool = option("show progress bars", False)
    force: bool = option(FORCE_HELP, False)


@dataclass
class CalibrationResult:
    """Calibrated length ranges and everything measured on the way.

    ``ranges`` has one row per muscle (lengths in metres); ``moment_arms`` is
    the long table of :func:`moment_arm_curves`; ``builtin`` the
    ``mj_setLengthRange`` comparison (None unless asked for).
    """

    ranges: pd.DataFrame
    moment_arms: pd.DataFrame
    builtin: pd.DataFrame | None
    jumps: pd.DataFrame | None
    """Every muscle-length jump found (``workbench.calibrate.jumps``); None: not scanned."""
    problems: list[str]
    seconds: dict[str, float]
    evaluations: int
    model: mujoco.MjModel = field(repr=False)
    muscles: list[MuscleJoints] = field(repr=False)


def _refine_all(lengths: LengthModel, muscles: list[MuscleJoints], sampled, config,
                bar) -> list[tuple[Extreme, Extreme] | None]:
    def job(muscle: MuscleJoints):
        if muscle.unlimited:
            bar.update(1)
            return None
        joints = list(muscle.joints) if config.starts > 0 else []
        count = max(1, config.starts)
        low = refine(lengths, muscle.tendon, joints, diverse_starts(
            sampled.shortest_pose[:, muscle.tendon], lengths.model, joints, count), +1,
            config.max_iterations)
        high = refine(lengths, muscle.tendon, joints, diverse_starts(
            sampled.longest_pose[:, muscle.tendon], lengths.model, joints, count), -1,
            config.max_iterations)
        bar.update(1)
        return low, high

    with ThreadPoolExecutor(max_workers=max(1, config.threads)) as pool:
        return list(pool.map(job, muscles))


def _muscle_row(model, muscle: MuscleJoints, extremes, samples: int) -> tuple[dict, list[str]]:
    table_low, table_high = (float(v) for v in model.actuator_lengthrange[muscle.actuator])
    row = {"muscle": muscle.muscle, "min_length_m": math.nan, "max_length_m": math.nan,
           "table_min_m": table_low, "table_max_m": table_high, "samples": samples,
           "min_refined_by_m": math.nan, "max_refined_by_m": math.nan, "refinement_moved": False,
           "min_pose": "", "max_pose": "", "joints": " ".join(joint_names(model, muscle.joints)),
           "status": "ok"}
    problems = []
    if extremes is None:
        row["status"] = "skipped"
        problems.append(f"{muscle.muscle}: crosses joint(s) without limits "
                        f"({', '.join(muscle.unlimited)}); its length range cannot be sampled")
        return row, problems
    low, high = extremes
    row.update(min_length_m=math.floor(low.length_m / RESOLUTION_M) * RESOLUTION_M,
               max_length_m=math.ceil(high.length_m / RESOLUTION_M) * RESOLUTION_M,
               min_refined_by_m=low.moved_m, max_refined_by_m=high.moved_m,
               refinement_moved=bool(max(low.moved_m, high.moved_m) > RESOLUTION_M),
               min_pose=pose_text(model, muscle.joints, low.pose),
               max_pose=pose_text(model, muscle.joints, high.pose))
    if high.length_m - low.length_m < RESOLUTION_M:
        row["status"] = "empty"
        problems.append(f"{muscle.muscle}: empty length range ({low.length_m:.6f} m at every pose"
                        f"{'; it crosses no joint' if not muscle.joints else ''})")
    if low.length_m < RESOLUTION_M:
        row["status"] = "degenerate"
        problems.append(f"{muscle.muscle}: path length degenerates to zero ({low.length_m:.2e} m)")
    return row, problems


def _architecture(ranges: pd.DataFrame, muscles_table: pd.DataFrame, problems: list[str]) -> None:
    """Add MuJoCo ``range`` columns computed from OpenSim architecture, where given."""
    table = muscles_table.drop_duplicates("name").set_index("name")
    low, high, plausible = [], [], []
    for row in ranges.itertuples():
        entry = table.loc[row.muscle] if row.muscle in table.index else None
        computed = None if entry is None or row.status != "ok" else range_from_architecture(
            row.muscle, row.min_length_m, row.max_length_m, entry["optimal_fiber_length_m"],
            entry["tendon_slack_length_m"], entry["pennation_angle_rad"])
        low.append(computed.range_lo if computed else math.nan)
        high.append(computed.range_hi if computed else math.nan)
        plausible.append(bool(computed) and not computed.problems)
        problems += computed.problems if computed else []
    ranges["range_lo"], ranges["range_hi"] = low, high
    ranges["range_plausible"] = plausible  # --write-tables writes only plausible ranges


def _builtin(model, muscles: list[MuscleJoints], names: list[str], bar) -> pd.DataFrame:
    chosen = [m for m in muscles if not names or m.muscle in names]
    rows = []
    for muscle in chosen:
        rows.append(vars(builtin_length_range(model, muscle.actuator)))
        bar.update(1)
    return pd.DataFrame(rows)


def check_config(config: CalibrateConfig) -> None:
    """A WorkbenchError naming the option for a value that cannot work."""
    for name, least in (("samples", 1), ("starts", 0), ("max_iterations", 1), ("threads", 1),
                        ("moment_arm_points", 2), ("jump_poses", 0), ("jump_steps", 2)):
        if getattr(config, name) < least:
            raise WorkbenchError(f"--{name.replace('_', '-')} must be at least {least}, got "
                                 f"{getattr(config, name)}")
    if config.write_tables and config.tables is None:
        raise WorkbenchError("--write-tables edits muscles.csv: name its folder with --tables "
                             "(the project's own is muscle_tables/)")

    check_output(config.out, directory=True)


def run(config: CalibrateConfig) -> CalibrationResult:
    """Calibrate every muscle's length range (see ``workbench.calibrate``)."""
    check_config(config)
    source = load_source(config.tables, config.specs)
    model, muscles = _model_and_muscles(config, source)
    lengths, seconds = LengthModel(model), {}
    start = time.perf_counter()
    with tqdm(total=config.samples, desc="sampling poses", disable=not config.progress) as bar:
        sampled = sample_extremes(lengths, config.samples, config.seed, CANDIDATES,
                                  threads=config.threads, progress=bar.update)
    seconds["sampling"] = time.perf_counter() - start
    start = time.perf_counter()
    with tqdm(total=len(muscles), desc="refining extremes", disable=not config.progress) as bar:
        extremes = _refine_all(lengths, muscles, sampled, config, bar)
    seconds["refinement"] = time.perf_counter() - start
    ranges, problems = _range_table(model, muscles, extremes, source, config.samples)
    builtin = None
    if config.builtin:
        start = time.perf_counter()
        total = len(config.builtin_muscles) or len(muscles)
        with tqdm(total=total, desc="mj_setLengthRange", disable=not config.progress) as bar:
            builtin = _builtin(model, muscles, config.builtin_muscles, bar)
        seconds["builtin"] = time.perf_counter() - start
    curves = moment_arm_curves(model, muscles, config.moment_arm_points)
    jumps = _scan(model, muscles, ranges, config, seconds, problems)
    return CalibrationResult(ranges, curves, builtin, jumps, problems, seconds,
                             lengths.evaluations, model, muscles)


def _model_and_muscles(config: CalibrateConfig, source):
    """The built model of ``config.variant`` and its muscles, with the options checked
    against it."""
    base = (source.settings["variants"].get(config.variant) or {}).get("base")
    if config.write_tables and base:
        raise WorkbenchError(f"--write-tables: variant {config.variant} is derived from {base} in "
                             f"model.yaml and has no muscle rows of its own; writing would change "
                             f"{base}'s")
    model = build_model(config.variant, source)
    muscles = muscle_joints(model)
    if not muscles:
        raise WorkbenchError(f"variant {config.variant!r} has no muscles to calibrate")
    check_names(config.builtin_muscles, [m.muscle for m in muscles], "muscle of the model",
                "--builtin-muscles")
    return model, muscles


def _range_table(model, muscles, extremes, source, samples: int):
    """The length-range table (one row per muscle, with its group and architecture) and the
    problems found on the way."""
    rows, problems = [], []
    for muscle, found in zip(muscles, extremes):
        row, found_problems = _muscle_row(model, muscle, found, samples)
        rows.append(row)
        problems += found_problems
    ranges = pd.DataFrame(rows)
    groups = source.tables["muscles"].drop_duplicates("name").set_index("name")["group"]
    ranges.insert(1, "group", [groups.get(name, "") for name in ranges.muscle])
    _architecture(ranges, source.tables["muscles"], problems)
    return ranges, problems


def _scan(model, muscles: list[MuscleJoints], ranges: pd.DataFrame, config, seconds: dict,
          problems: list[str]) -> pd.DataFrame | None:
    """Path-jump scan, and the extremes that sit on a jump (columns min/max_on_jump)."""
    start = time.perf_counter()
    for side in ("min", "max"):
        flags = []
        for muscle, row in zip(muscles, ranges.itertuples()):
            pose = parse_pose(model, getattr(row, f"{side}_pose"))
            flags.append(" ".join(jumps_at(model, muscle.tendon, muscle.joints, pose))
                         if pose is not None else "")
        ranges[f"{side}_on_jump"] = flags
    for row in ranges[(ranges.min_on_jump != "") | (ranges.max_on_jump != "")].itertuples():
        where = [f"{s} on a jump along {getattr(row, f'{s}_on_jump')}" for s in ("min", "max")
                 if getattr(row, f"{s}_on_jump")]
        problems.append(f"{row.muscle}: calibrated {' and '.join(where)}")
    if not config.jump_poses:
        return None
    with tqdm(total=config.jump_poses * len(swept_joints(model, muscles)), desc="path-jump scan",
              disable=not config.progress) as bar:
        jumps = dedupe(scan_jumps(model, muscles, config.jump_poses, config.jump_steps,
                                  config.seed, bar))
    seconds["jump scan"] = time.perf_counter() - start
    if len(jumps):
        problems.append(f"{jumps.muscle.nunique()} muscles' lengths jump within the joint "
                        f"limits ({len(jumps)} jumps, up to {jumps.jump_m.abs().max() * 1000:.0f} "
                        "mm): see path_jumps.csv")
    return jumps

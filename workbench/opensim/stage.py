"""The OpenSim bridge's stages: ``ostrich-import osim|mot|architecture`` and ``ostrich-export osim``."""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
import pandas as pd

from workbench.build.builder import build_model
from workbench.build.importer import ImportedModel, import_specs
from workbench.build.source import load_source
from workbench.build.stage import name_pairs, refuse_existing_tables
from workbench.build.writer import write_import
from workbench.clips import clip_bytes, load_clip, motion_clip
from workbench.config import GivenModel, ModelOptions, option, path_field
from workbench.errors import WorkbenchError
from workbench.opensim.export import export_osim
from workbench.opensim.importer import osim_to_spec, set_length_ranges
from workbench.opensim.stand_in_choice import choose_stand_ins
from workbench.opensim.validation import random_poses, validation_report
from workbench.osim_files import load_osim, read_mot
from workbench.outputs import (
    FORCE_HELP,
    check_new_output,
    check_output,
    replace_directory,
    write_files_atomically,
)


@dataclass
class OsimImportConfig:
    """What ``ostrich-import osim`` reads and where it writes tables and specs."""

    path: Path = path_field("OpenSim 4 model (.osim) to import", positional=True)
    name: str = option("variant name of the imported model", "full")
    group: list[str] = option("muscle group of a body subtree, as BODY=GROUP", [])
    out_tables: Path | None = path_field("folder to write the muscle tables into", required=True)
    out_specs: Path | None = path_field("folder to write the skeleton specs into", required=True)
    moving_points: Literal["fixed", "slides"] = option(
        "moving path points: fixed (where the default pose puts them) or slides (carried by "
        "slide joints coupled to their coordinates, fitted over the --motion frames' range when "
        "given; adds joints, so clips of the model need them)", "fixed")
    torus_via_points: bool = option("replace each wrap torus by a via point at its centre "
                                    "(default: leave tori out, the path runs straight)", False)
    stand_ins: Literal["rule", "chosen"] = option(
        "what MuJoCo wraps over in place of OpenSim's ellipsoids and tori: rule (an elongated "
        "ellipsoid a cylinder along its long axis, else a sphere; tori as --torus-via-points "
        "says) or chosen (per object the sphere, cylinder, via point or nothing whose muscle "
        "lengths are closest to OpenSim's over the --motion frames, else over --random-poses "
        "poses; each muscle's error printed)", "rule")
    length_samples: int = option("random poses that set each muscle's MuJoCo lengthrange", 2000)
    report: Path | None = path_field("also check lengths and moment arms against OpenSim and "
                                     "write validation.csv and validation.png here")
    motion: list[Path] = option("an OpenSim motion (.mot) whose frames the --report checks "
                                "(repeatable)", [])
    random_poses: int = option("random poses the --report checks, within the coordinate ranges",
                               100)
    force: bool = option("overwrite tables and specs already in --out-tables / --out-specs", False)


def run_osim_import(config: OsimImportConfig,
                    progress=None) -> tuple[ImportedModel, list[Path]]:
    """Import an OpenSim model into tables and specs (see ``workbench.opensim.importer``);
    ``progress`` is called with a line per step of ``--stand-ins chosen``."""
    refuse_existing_tables(config.out_tables, config.out_specs, config.force)
    check_output(config.report, directory=True, option="--report")
    if config.length_samples < 2:  # one pose gives every range zero width
        raise WorkbenchError(f"--length-samples must be at least 2 (the poses that span each "
                             f"muscle's length range), got {config.length_samples}")
    if config.stand_ins == "chosen" and config.torus_via_points:
        raise WorkbenchError("--torus-via-points fixes what --stand-ins chosen chooses: give one")
    motions = _motions(config)
    fit_ranges = _motion_ranges(motions)
    stand_ins = _chosen_stand_ins(config, motions, fit_ranges, progress) \
        if config.stand_ins == "chosen" else {}
    converted = osim_to_spec(config.path, config.torus_via_points, config.moving_points, stand_ins,
                             fit_ranges)
    set_length_ranges(converted.spec, config.length_samples)
    imported = import_specs({config.name: (converted.spec, Path(config.path).parent)},
                            name_pairs(config.group, "--group"))
    for row in imported.rows["muscles"]:
        for column, value in converted.architecture[row["name"]].items():
            if column in row and column != "fmax_n":
                row[column] = value
    imported.notes = converted.notes + imported.notes
    report = _osim_report(config, converted, motions) if config.report else {}
    header = f"Imported by ostrich-import osim from {Path(config.path).name}"
    written = write_import(imported, config.out_tables, config.out_specs, header)
    if report:
        replace_directory(config.report, report, marker="validation.csv")
        written += list(report)
    return imported, written


def _motions(config: OsimImportConfig) -> dict[str, pd.DataFrame]:
    """The --motion files by name, each with a column per coordinate of the model."""
    osim_model = load_osim(config.path)
    coordinates = [c.getName() for c in osim_model.getCoordinateSet() if not c.get_locked()]
    translational = {c.getName() for c in osim_model.getCoordinateSet() if c.getMotionType() == 2}
    motions = {Path(m).stem: read_mot(m, translational) for m in config.motion}
    for name, frame in motions.items():
        missing = [c for c in coordinates if c not in frame.columns]
        if missing:
            raise WorkbenchError(f"--motion {name}: no column for coordinate {missing[0]!r}")
    return motions


def _motion_ranges(motions: dict[str, pd.DataFrame]) -> dict[str, tuple[float, float]] | None:
    """Each coordinate's lowest and highest value over all the motions (None without any)."""
    if not motions:
        return None
    shared = set.intersection(*(set(frame.columns) for frame in motions.values()))
    return {c: (float(min(f[c].min() for f in motions.values())),
                float(max(f[c].max() for f in motions.values()))) for c in sorted(shared)}


STAND_IN_FRAMES = 100
"""Most frames of one motion over which --stand-ins chosen compares (evenly spaced)."""


def _chosen_stand_ins(config: OsimImportConfig, motions: dict[str, pd.DataFrame],
                      fit_ranges, progress) -> dict:
    """The ellipsoids' and tori's stand-ins chosen over the motions (thinned), or random poses
    (seed 1: not the --report's own random poses) when there is no motion."""
    coordinates = list(osim_to_spec(config.path, moving_points=config.moving_points).coordinates)
    if motions:
        poses = pd.concat([frame[coordinates].iloc[np.unique(np.linspace(
            0, len(frame) - 1, STAND_IN_FRAMES).round().astype(int))] for frame in motions.values()])
        label = f"{len(poses)} frames of {', '.join(motions)}"
    elif config.random_poses > 0:
        poses = random_poses(load_osim(config.path), coordinates, config.random_poses, seed=1)
        label = f"{len(poses)} random poses within the coordinate ranges"
    else:
        raise WorkbenchError("--stand-ins chosen compares over --motion frames or --random-poses "
                             "poses: give a motion or a positive --random-poses")
    return choose_stand_ins(config.path, poses, label, config.moving_points, fit_ranges,
                            progress)


def _osim_report(config: OsimImportConfig, converted, motions) -> dict[Path, bytes | str]:
    coordinates = list(converted.coordinates)
    table, figure = validation_report(config.path, converted.spec.compile(), coordinates,
                                      motions, config.random_poses, notes=converted.notes)
    return {config.report / "validation.csv": table.to_csv(index=False, float_format="%.6g"),
            config.report / "validation.png": figure}


@dataclass
class MotionImportConfig(GivenModel):
    """What ``ostrich-import mot`` reads and where it writes the clip."""

    path: Path = path_field("OpenSim motion (.mot or .sto; degrees or radians as its header "
                            "says)", positional=True)
    variant: str = option("model variant", "full")
    out_file: Path | None = path_field("clip file to write (.npz)", required=True)
    force: bool = option(FORCE_HELP, False)
    name: str = option("clip name (default: the motion file's name)", "")
    timestep_s: float = option("seconds between clip frames (the tasks use 0.025)", 0.025)


def run_motion_import(config: MotionImportConfig):
    """Resample an OpenSim motion into a clip of the model built from ``tables``/``specs``."""
    if config.tables is None or config.specs is None or config.out_file is None:
        raise WorkbenchError("give --tables, --specs (the model) and --out-file (the clip file)")
    check_new_output(config.out_file, option="--out-file", force=config.force)
    if not config.timestep_s > 0:
        raise WorkbenchError(f"--timestep-s must be positive, got {config.timestep_s}")
    model = build_model(config.variant, load_source(config.tables, config.specs))
    slides = {model.joint(i).name for i in range(model.njnt)
              if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE}
    motion = read_mot(config.path, slides)
    clip = motion_clip(model, motion, config.name or Path(config.path).stem, config.timestep_s)
    write_files_atomically({Path(config.out_file): clip_bytes(clip)})
    return clip


@dataclass
class ArchitectureImportConfig:
    """What ``ostrich-import architecture`` reads and which muscle table it edits."""

    path: Path = path_field("OpenSim model (.osim) whose muscles' architecture is merged",
                            positional=True)
    tables: Path | None = path_field("muscle tables folder whose muscles.csv is edited in place",
                                     required=True)
    map: Path = path_field("name map CSV (opensim_muscle, mujoco_muscle); default: Rankin 2016 "
                           "onto the ostrich, both legs",
                           default=Path(__file__).resolve().parents[2] / "reference_data"
                           / "rankin2016" / "muscle_map.csv")


@dataclass
class ExportConfig(ModelOptions):
    """What ``ostrich-export osim`` exports and where."""

    out_file: Path | None = path_field("the .osim file to write", required=True)
    force: bool = option(FORCE_HELP, False)
    report: Path | None = path_field("also check the exported model's lengths and moment arms "
                                     "in OpenSim against MuJoCo and write validation.csv/png here")
    random_poses: int = option("random poses the --report checks, within the joint limits", 20)
    clip: list[str] = option("a clip (name or .npz path) whose frames the --report also checks, "
                             "thinned to at most 50 evenly spaced (repeatable)", [])


REPORT_CLIP_FRAMES = 50
"""Most frames of one clip that the export's report compares (the --clip help says it)."""


def _clip_poses(model, clips: list[str]) -> dict:
    """Each clip's frames as poses (joint name columns), thinned to ``REPORT_CLIP_FRAMES``."""
    joints = {model.joint(i).name for i in range(model.njnt)}
    poses = {}
    for name in clips:
        clip = load_clip(name, "ostrich")
        unknown = [j for j in clip.joint_names if j not in joints]
        if unknown or len(clip.joint_names) != len(joints):
            raise WorkbenchError(f"--clip {name}: its joints are not the exported model's "
                                 f"({len(clip.joint_names)} against {len(joints)}"
                                 + (f"; {unknown[0]!r} unknown)" if unknown else ")"))
        rows = np.unique(np.linspace(0, clip.frames - 1, REPORT_CLIP_FRAMES).round().astype(int))
        poses[f"clip {clip.name}"] = pd.DataFrame(clip.qpos[rows], columns=list(clip.joint_names))
    return poses


def run_export(config: ExportConfig) -> tuple[Path, list[str]]:
    """Export the built model as an .osim file (see ``workbench.opensim.export``)."""
    if config.out_file is None:
        raise WorkbenchError("give --out-file: the .osim file to write")
    check_new_output(config.out_file, option="--out-file", force=config.force)
    check_output(config.report, directory=True, option="--report")
    for name in ("validation.csv", "validation.png") if config.report else ():
        check_new_output(Path(config.report) / name, option="--report", force=config.force)
    if config.clip and not config.report:
        raise WorkbenchError("--clip names poses for the --report to check: give --report too")
    source = load_source(config.tables, config.specs)
    model = build_model(config.variant, source)
    clip_poses = _clip_poses(model, config.clip)
    muscles = source.tables["muscles"]
    architecture = {r.name: (r.optimal_fiber_length_m, r.tendon_slack_length_m, r.pennation_angle_rad)
                    for r in muscles.itertuples() if not math.isnan(r.optimal_fiber_length_m)}
    with tempfile.TemporaryDirectory() as folder:
        staged = Path(folder) / Path(config.out_file).name
        notes = export_osim(model, staged, architecture)
        files = {Path(config.out_file): staged.read_bytes()}
        if config.report:
            joints = [model.joint(i).name for i in range(model.njnt)]
            table, figure = validation_report(staged, model, joints, clip_poses,
                                              config.random_poses)
            files[Path(config.report) / "validation.csv"] = table.to_csv(index=False,
                                                                          float_format="%.6g")
            files[Path(config.report) / "validation.png"] = figure
    write_files_atomically(files)
    return Path(config.out_file), notes

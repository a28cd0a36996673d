"""The build stage as ``run(config) -> result``, and the import stage."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from workbench.build.builder import build_spec
from workbench.build.importer import ImportedModel, import_mjcf
from workbench.build.render import render_image, write_png
from workbench.build.source import load_source
from workbench.build.writer import model_files, write_import
from workbench.config import option, path_field
from workbench.outputs import FORCE_HELP

@dataclass
class BuildConfig:
    """What ``ostrich-build`` builds and where it writes it."""

    variant: str = option("model variant, a name in the tables' model.yaml; the project's: full "
                          "(legs and neck, 120 muscles), neck (rib cage fixed, 52 neck muscles), "
                          "legs-torque (motors, no muscles), or published / published-neck (full "
                          "and neck with the published OstrichRL wrapping, before "
                          "ostrich-repair-paths), flexion-first (full with the hips' hinges "
                          "flexion first)", "full")
    out: Path | None = path_field("folder for the self-contained ostrich.xml and its meshes")
    tables: Path | None = path_field("muscle tables folder (default: the project's muscle_tables/)")
    specs: Path | None = path_field("skeleton specs folder (default: the project's specs/)")
    inertia: Literal["tabulated", "computed"] = option(
        "segment inertia: tabulated (the bodies table, the published values) or computed "
        "(flesh envelopes around the bone meshes for the bodies specs/inertia.csv lists)",
        "tabulated")
    render: Path | None = path_field("also draw the model offscreen into this PNG file")
    camera: str = option("camera for --render: a camera name of the model, or 'free' for a free view from the side", "free")
    width: int = option("picture width in pixels", 960)
    height: int = option("picture height in pixels", 720)
    force: bool = option(FORCE_HELP, False)


@dataclass
class BuildResult:
    """A built model and what was written."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    build_seconds: float
    xml_path: Path | None = None
    render_path: Path | None = None
    notes: list[str] = field(default_factory=list)


def run(config: BuildConfig) -> BuildResult:
    """Build ``config.variant`` from the tables; write XML and picture if asked.

    Nothing is written unless the whole build (and render) succeeds.
    """
    from workbench.outputs import check_output

    check_output(config.out, directory=True)
    check_output(config.render, option="--render")
    if config.render and min(config.width, config.height) < 1:
        raise ValueError(f"--width and --height must be at least 1, got {config.width} x "
                         f"{config.height}")
    start = time.perf_counter()
    notes: list[str] = []
    spec = build_spec(config.variant, load_source(config.tables, config.specs), config.inertia,
                      notes)
    model = spec.compile()
    seconds = time.perf_counter() - start
    files = model_files(spec, config.out) if config.out else {}
    picture = None
    if config.render:
        camera = -1 if config.camera == "free" else config.camera
        picture = render_image(model, camera, config.width, config.height)
    if files:
        from workbench.outputs import replace_directory

        replace_directory(config.out, files, marker="ostrich.xml", force=config.force)
    result = BuildResult(model, spec, seconds, config.out / "ostrich.xml" if config.out else None,
                         notes=notes)
    if picture is not None:
        result.render_path = write_png(picture, config.render)
    return result


@dataclass
class ImportConfig:
    """What ``ostrich-import mjcf`` reads and where it writes tables and specs."""

    path: Path = path_field("MJCF model to import (the base variant)", positional=True)
    name: str = option("variant name of the base model", "full")
    variant: list[str] = option("another variant of the same model, as NAME=PATH", [])
    group: list[str] = option("muscle group of a body subtree, as BODY=GROUP "
                              "(a muscle whose path touches BODY's subtree gets GROUP)", [])
    tables: Path | None = path_field("folder for the muscle tables (required)")
    specs: Path | None = path_field("folder for the skeleton specs and meshes (required)")
    header: str = option("comment written at the top of model.yaml (provenance)", "")
    force: bool = option("overwrite tables and specs already in --tables / --specs", False)


def _pairs(items: list[str], what: str) -> dict[str, str]:
    pairs = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise ValueError(f"{what} must look like NAME=VALUE, got {item!r}")
        pairs[key] = value
    return pairs


def run_import(config: ImportConfig) -> tuple[ImportedModel, list[Path]]:
    """Import the base model and its variants; write tables, specs and meshes."""
    _refuse_existing(config.tables, config.specs, config.force)
    paths = {config.name: config.path, **_pairs(config.variant, "--variant")}
    for name, path in paths.items():
        if not Path(path).is_file():
            raise FileNotFoundError(f"variant {name!r}: no such model file {path}")
    imported = import_mjcf(paths, _pairs(config.group, "--group"))
    header = config.header or f"Imported by ostrich-import from {Path(config.path).name}"
    written = write_import(imported, config.tables, config.specs, header)
    return imported, written


@dataclass
class OsimImportConfig:
    """What ``ostrich-import osim`` reads and where it writes tables and specs."""

    path: Path = path_field("OpenSim 4 model (.osim) to import", positional=True)
    name: str = option("variant name of the imported model", "full")
    group: list[str] = option("muscle group of a body subtree, as BODY=GROUP", [])
    tables: Path | None = path_field("folder for the muscle tables (required)")
    specs: Path | None = path_field("folder for the skeleton specs (required)")
    torus_via_points: bool = option("replace each wrap torus by a via point at its centre "
                                    "(default: leave tori out, the path runs straight)", False)
    length_samples: int = option("random poses that set each muscle's MuJoCo lengthrange", 2000)
    report: Path | None = path_field("also check lengths and moment arms against OpenSim and "
                                     "write validation.csv and validation.png here")
    motion: list[Path] = option("an OpenSim motion (.mot) whose frames the --report checks "
                                "(repeatable)", [])
    random_poses: int = option("random poses the --report checks, within the coordinate ranges",
                               100)
    force: bool = option("overwrite tables and specs already in --tables / --specs", False)


def _refuse_existing(tables: Path | None, specs: Path | None, force: bool) -> None:
    if tables is None or specs is None:
        raise ValueError("give --tables and --specs: the folders the imported tables are written "
                         "to (nothing is written into the project's own unless you name them)")
    existing = [p for p in (Path(tables), Path(specs)) if p.is_dir() and any(p.glob("*.csv"))]
    if existing and not force:
        raise ValueError(f"{existing[0]} already holds tables; add --force to overwrite them")


def run_osim_import(config: OsimImportConfig) -> tuple[ImportedModel, list[Path]]:
    """Import an OpenSim model into tables and specs (see ``workbench.build.osim_import``)."""
    from workbench.build.importer import import_specs
    from workbench.build.osim_import import osim_to_spec, set_length_ranges

    _refuse_existing(config.tables, config.specs, config.force)
    converted = osim_to_spec(config.path, config.torus_via_points)
    set_length_ranges(converted.spec, config.length_samples)
    imported = import_specs({config.name: (converted.spec, Path(config.path).parent)},
                            _pairs(config.group, "--group"))
    for row in imported.rows["muscles"]:
        for column, value in converted.architecture[row["name"]].items():
            if column in row and column != "fmax_n":
                row[column] = value
    imported.notes = converted.notes + imported.notes
    report = _osim_report(config, converted) if config.report else {}
    header = f"Imported by ostrich-import osim from {Path(config.path).name}"
    written = write_import(imported, config.tables, config.specs, header)
    if report:
        from workbench.outputs import replace_directory

        replace_directory(config.report, report, marker="validation.csv")
        written += list(report)
    return imported, written


def _osim_report(config: OsimImportConfig, converted) -> dict[Path, bytes | str]:
    from workbench.build.osim import load_osim, read_mot
    from workbench.build.osim_validation import validation_report
    from workbench.outputs import check_output

    check_output(config.report, directory=True, option="--report")
    osim_model = load_osim(config.path)
    translational = {c.getName() for c in osim_model.getCoordinateSet() if c.getMotionType() == 2}
    motions = {Path(m).stem: read_mot(m, translational) for m in config.motion}
    coordinates = list(converted.coordinates)
    for name, frame in motions.items():
        missing = [c for c in coordinates if c not in frame.columns]
        if missing:
            raise ValueError(f"--motion {name}: no column for coordinate {missing[0]!r}")
    table, figure = validation_report(config.path, converted.spec.compile(), coordinates,
                                      motions, config.random_poses)
    return {config.report / "validation.csv": table.to_csv(index=False, float_format="%.6g"),
            config.report / "validation.png": figure}


@dataclass
class MotionImportConfig:
    """What ``ostrich-import mot`` reads and where it writes the clip."""

    path: Path = path_field("OpenSim motion (.mot or .sto; degrees or radians as its header "
                            "says)", positional=True)
    tables: Path | None = path_field("muscle tables of the model the motion drives (required)")
    specs: Path | None = path_field("skeleton specs of that model (required)")
    variant: str = option("model variant", "full")
    out_file: Path | None = path_field("clip file to write (.npz, required; not overwritten)",
                                       old_flags=("--out",))
    name: str = option("clip name (default: the motion file's name)", "")
    timestep_s: float = option("seconds between clip frames (the tasks use 0.025)", 0.025)


def run_motion_import(config: MotionImportConfig):
    """Resample an OpenSim motion into a clip of the model built from ``tables``/``specs``."""
    from workbench.build.builder import build_model
    from workbench.build.osim import read_mot
    from workbench.mocap.clips import clip_bytes, motion_clip
    from workbench.outputs import check_output, refuse_existing, write_files_atomically

    if config.tables is None or config.specs is None or config.out_file is None:
        raise ValueError("give --tables, --specs (the model) and --out-file (the clip file)")
    check_output(config.out_file, option="--out-file")
    refuse_existing(config.out_file, option="--out-file")
    if not config.timestep_s > 0:
        raise ValueError(f"--timestep-s must be positive, got {config.timestep_s}")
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
    tables: Path | None = path_field("muscle tables folder whose muscles.csv is edited in place "
                                     "(required)")
    map: Path = path_field("name map CSV (opensim_muscle, mujoco_muscle); default: Rankin 2016 "
                           "onto the ostrich, both legs",
                           default=Path(__file__).resolve().parents[2] / "reference_data"
                           / "rankin2016" / "muscle_map.csv")


@dataclass
class ExportConfig:
    """What ``ostrich-export osim`` exports and where."""

    out_file: Path | None = path_field("the .osim file to write (required; not overwritten)",
                                       old_flags=("--out",))
    variant: str = option("model variant to export, a name in the tables' model.yaml", "full")
    tables: Path | None = path_field("muscle tables folder (default: the project's muscle_tables/)")
    specs: Path | None = path_field("skeleton specs folder (default: the project's specs/)")
    report: Path | None = path_field("also check the exported model's lengths and moment arms "
                                     "in OpenSim against MuJoCo and write validation.csv/png here")
    random_poses: int = option("random poses the --report checks, within the joint limits", 20)
    clip: list[str] = option("a clip (name or .npz path) whose frames the --report also checks, "
                             "thinned to at most 50 evenly spaced (repeatable)", [])


REPORT_CLIP_FRAMES = 50
"""Most frames of one clip that the export's report compares (the --clip help says it)."""


def _clip_poses(model, clips: list[str]) -> dict:
    """Each clip's frames as poses (joint name columns), thinned to ``REPORT_CLIP_FRAMES``."""
    import pandas as pd

    from workbench.mocap.clips import load_clip

    joints = {model.joint(i).name for i in range(model.njnt)}
    poses = {}
    for name in clips:
        clip = load_clip(name, "ostrich")
        unknown = [j for j in clip.joint_names if j not in joints]
        if unknown or len(clip.joint_names) != len(joints):
            raise ValueError(f"--clip {name}: its joints are not the exported model's "
                             f"({len(clip.joint_names)} against {len(joints)}"
                             + (f"; {unknown[0]!r} unknown)" if unknown else ")"))
        rows = np.unique(np.linspace(0, clip.frames - 1, REPORT_CLIP_FRAMES).round().astype(int))
        poses[f"clip {clip.name}"] = pd.DataFrame(clip.qpos[rows], columns=list(clip.joint_names))
    return poses


def run_export(config: ExportConfig) -> tuple[Path, list[str]]:
    """Export the built model as an .osim file (see ``workbench.build.osim_export``)."""
    import math
    import tempfile

    from workbench.build.builder import build_model
    from workbench.build.osim_export import export_osim
    from workbench.outputs import check_output, refuse_existing, write_files_atomically

    if config.out_file is None:
        raise ValueError("give --out-file: the .osim file to write")
    check_output(config.out_file, option="--out-file")
    refuse_existing(config.out_file, option="--out-file")
    check_output(config.report, directory=True, option="--report")
    if config.clip and not config.report:
        raise ValueError("--clip names poses for the --report to check: give --report too")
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
            from workbench.build.osim_validation import validation_report

            joints = [model.joint(i).name for i in range(model.njnt)]
            table, figure = validation_report(staged, model, joints, clip_poses,
                                              config.random_poses)
            files[Path(config.report) / "validation.csv"] = table.to_csv(index=False,
                                                                          float_format="%.6g")
            files[Path(config.report) / "validation.png"] = figure
    write_files_atomically(files)
    return Path(config.out_file), notes

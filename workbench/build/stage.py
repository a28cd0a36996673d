"""The build stage as ``run(config) -> result``, and the MJCF import stage (``ostrich-import mjcf``)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco

from workbench.build.builder import build_spec
from workbench.build.importer import ImportedModel, import_mjcf
from workbench.build.render import render_image, write_png
from workbench.build.source import load_source
from workbench.build.writer import model_files, write_import
from workbench.config import ModelOptions, option, path_field
from workbench.errors import WorkbenchError
from workbench.outputs import FORCE_HELP, check_new_output, check_output, replace_directory


@dataclass
class BuildConfig(ModelOptions):
    """What ``ostrich-build`` builds and where it writes it."""

    out: Path | None = path_field("folder for the self-contained ostrich.xml and its meshes")
    inertia: Literal["tabulated", "computed"] = option(
        "segment inertia: tabulated (the bodies table, the published values) or computed "
        "(flesh envelopes around the bone meshes for the bodies specs/inertia.csv lists)",
        "tabulated")
    render: Path | None = path_field("also draw the model offscreen into this PNG file")
    camera: str = option("camera for --render: a camera name of the model, or 'free' for a free "
                         "view from the side", "free")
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
    check_output(config.out, directory=True)
    check_new_output(config.render, option="--render", force=config.force)
    if config.render and min(config.width, config.height) < 1:
        raise WorkbenchError(f"--width and --height must be at least 1, got {config.width} x "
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
    out_tables: Path | None = path_field("folder to write the muscle tables into", required=True)
    out_specs: Path | None = path_field("folder to write the skeleton specs and meshes into",
                                        required=True)
    header: str = option("comment written at the top of model.yaml (provenance)", "")
    force: bool = option("overwrite tables and specs already in --out-tables / --out-specs", False)


def name_pairs(items: list[str], what: str) -> dict[str, str]:
    """``NAME=VALUE`` items as a dict; ``what`` (the option) names a malformed one."""
    pairs = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise WorkbenchError(f"{what} must look like NAME=VALUE, got {item!r}")
        pairs[key] = value
    return pairs


def refuse_existing_tables(tables: Path | None, specs: Path | None, force: bool) -> None:
    """Refuse a missing ``--tables``/``--specs`` or ones that already hold tables (unless ``force``)."""
    if tables is None or specs is None:
        raise WorkbenchError("give --out-tables and --out-specs: the folders the imported tables are written "
                             "to (nothing is written into the project's own unless you name them)")
    existing = [p for p in (Path(tables), Path(specs)) if p.is_dir() and any(p.glob("*.csv"))]
    if existing and not force:
        raise WorkbenchError(f"{existing[0]} already holds tables; add --force to overwrite them")


def run_import(config: ImportConfig) -> tuple[ImportedModel, list[Path]]:
    """Import the base model and its variants; write tables, specs and meshes."""
    refuse_existing_tables(config.out_tables, config.out_specs, config.force)
    paths = {config.name: config.path, **name_pairs(config.variant, "--variant")}
    for name, path in paths.items():
        if not Path(path).is_file():
            raise FileNotFoundError(f"variant {name!r}: no such model file {path}")
    imported = import_mjcf(paths, name_pairs(config.group, "--group"))
    header = config.header or f"Imported by ostrich-import from {Path(config.path).name}"
    written = write_import(imported, config.out_tables, config.out_specs, header)
    return imported, written

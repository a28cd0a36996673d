"""Writers: imported tables and specs, and self-contained built models.

Everything is prepared in memory first and then written file by file through
atomic renames, so an error never leaves a half-written output.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
import warnings
from pathlib import Path

import mujoco
import mujoco as _mujoco
import yaml

from workbench.build.importer import ImportedModel
from workbench.build.schema import MUSCLE_TABLES, SPEC_TABLES
from workbench.build.source import SETTINGS_FILE, ModelSource
from workbench.build.tables import csv_text
from workbench.outputs import write_files_atomically

MODEL_FILE = "ostrich.xml"


def import_files(imported: ImportedModel, tables_dir: Path, specs_dir: Path,
                 header: str = "") -> dict[Path, bytes | str]:
    """The files an import writes: CSV tables, ``model.yaml`` and the meshes."""
    files: dict[Path, bytes | str] = {}
    for name, columns in SPEC_TABLES.items():
        files[specs_dir / f"{name}.csv"] = csv_text(imported.rows[name], columns)
    for name, columns in MUSCLE_TABLES.items():
        files[tables_dir / f"{name}.csv"] = csv_text(imported.rows[name], columns)
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    files[specs_dir / SETTINGS_FILE] = comment + yaml.safe_dump(
        imported.settings, sort_keys=False, default_flow_style=None, width=100)
    for name, source in imported.mesh_files.items():
        files[specs_dir / "meshes" / name] = source.read_bytes()
    return files


def source_files(source: ModelSource, tables_dir: Path, specs_dir: Path,
                 header: str = "") -> dict[Path, bytes | str]:
    """Every table, ``model.yaml`` (after ``header`` as comment lines), the meshes and the
    specs folder's other files (marker set, provenance notes)."""
    files: dict[Path, bytes | str] = {}
    for tables, folder in ((SPEC_TABLES, specs_dir), (MUSCLE_TABLES, tables_dir)):
        for name, columns in tables.items():
            files[folder / f"{name}.csv"] = csv_text(source.tables[name].to_dict("records"),
                                                     columns)
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    files[specs_dir / SETTINGS_FILE] = comment + yaml.safe_dump(
        source.settings, sort_keys=False, default_flow_style=None, width=100)
    for mesh in sorted(Path(source.mesh_dir).glob("*")):
        if mesh.is_file():
            files[specs_dir / "meshes" / mesh.name] = mesh.read_bytes()
    for other in sorted(Path(source.mesh_dir).parent.glob("*")):  # markers, provenance, ...
        if other.is_file() and specs_dir / other.name not in files:
            files[specs_dir / other.name] = other.read_bytes()
    return files


def write_import(imported: ImportedModel, tables_dir: Path | str, specs_dir: Path | str,
                 header: str = "") -> list[Path]:
    """Write an import; return the paths written."""
    files = import_files(imported, Path(tables_dir), Path(specs_dir), header)
    write_files_atomically(files)
    return list(files)


@contextlib.contextmanager
def _full_xml_precision():
    """Write floats with 17 significant digits instead of MuJoCo's 6.

    MuJoCo exposes this switch only in its C library (it uses it for its own
    round-trip tests); without it a written model would differ from the built
    one by rounding (masses by ~1e-6 kg).
    """
    library = None
    try:
        found = glob.glob(os.path.join(os.path.dirname(_mujoco.__file__), "libmujoco*.so*")) + \
            glob.glob(os.path.join(os.path.dirname(_mujoco.__file__), "libmujoco*.dylib"))
        library = ctypes.CDLL(found[0])
        setter, getter = library._mjPRIVATE__set_xml_precision, library._mjPRIVATE__get_xml_precision
    except (IndexError, OSError, AttributeError):
        warnings.warn("this MuJoCo build cannot write full-precision XML; the written model "
                      "is rounded to 6 significant digits", RuntimeWarning, stacklevel=3)
        yield
        return
    previous = getter()
    setter(17)
    try:
        yield
    finally:
        setter(previous)


def model_files(spec: mujoco.MjSpec, out_dir: Path) -> dict[Path, bytes | str]:
    """A compiled spec as ``ostrich.xml`` plus the meshes it uses, under ``out_dir``."""
    mesh_dir = Path(spec.meshdir)
    files: dict[Path, bytes | str] = {}
    for mesh in spec.meshes:
        files[out_dir / "meshes" / mesh.file] = (mesh_dir / mesh.file).read_bytes()
    # to_xml recompiles, so the meshes must stay findable; point the written
    # file at its own copies afterwards.
    with _full_xml_precision():
        xml = spec.to_xml()
    absolute = f'meshdir="{mesh_dir}"'
    if absolute not in xml:
        raise RuntimeError("MuJoCo's XML writer did not write the mesh folder as expected")
    files[out_dir / MODEL_FILE] = xml.replace(absolute, 'meshdir="meshes"', 1)
    return files


def write_model(spec: mujoco.MjSpec, out_dir: Path | str) -> Path:
    """Write a compiled spec as a self-contained folder; return the XML path."""
    out_dir = Path(out_dir)
    write_files_atomically(model_files(spec, out_dir))
    return out_dir / MODEL_FILE

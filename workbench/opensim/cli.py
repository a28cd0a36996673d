"""``ostrich-import`` and ``ostrich-export``: parse, call the stage, report."""

from __future__ import annotations

import sys

import numpy as np

from workbench.build.stage import ImportConfig, run_import
from workbench.config import parse_config, run_cli, subcommand_usage
from workbench.errors import first_of
from workbench.opensim.architecture import import_architecture
from workbench.opensim.ground_contact import ContactImportConfig, run_contact_import
from workbench.opensim.stage import (
    ArchitectureImportConfig,
    ExportConfig,
    MotionImportConfig,
    OsimImportConfig,
    run_export,
    run_motion_import,
    run_osim_import,
)


def import_main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in IMPORTS:
        return IMPORTS[argv[0]](argv[1:])
    return subcommand_usage(argv, "usage: ostrich-import mjcf|osim|mot|architecture|contact "
                                  "PATH [options]  (see ostrich-import KIND --help)")


def _report_import(imported, written, config) -> None:
    """What an import into tables and specs says: counts, notes, files written."""
    counts = ", ".join(f"{len(rows)} {name}" for name, rows in imported.rows.items() if rows)
    print(f"imported {counts}")
    for note in imported.notes:
        print(f"note: {note}")
    print(f"wrote {len(written)} files under {config.out_tables} and {config.out_specs}")


def _import_mjcf(argv: list[str]) -> int:
    config = parse_config(ImportConfig, argv, "ostrich-import mjcf",
                          "Import a MuJoCo musculoskeletal model into tables and specs.")
    return run_cli(lambda: _report_import(*run_import(config), config))


def _import_osim(argv: list[str]) -> int:
    config = parse_config(OsimImportConfig, argv, "ostrich-import osim",
                          "Import an OpenSim 4 model into tables and specs (through OpenSim).")
    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    return run_cli(lambda: _report_import(*run_osim_import(config, progress), config))


def _import_motion(argv: list[str]) -> int:
    config = parse_config(MotionImportConfig, argv, "ostrich-import mot",
                          "Turn an OpenSim motion into a clip of an imported model.")

    def main():
        clip = run_motion_import(config)
        print(f"clip {clip.name}: {clip.frames} frames at {1 / clip.timestep_s:g} Hz "
              f"({clip.duration_s:.2f} s) of {len(clip.joint_names)} joints; wrote {config.out_file}")

    return run_cli(main)


def _import_contact(argv: list[str]) -> int:
    config = parse_config(ContactImportConfig, argv, "ostrich-import contact",
                          "Add a floor and heel/toe contact spheres, placed from measured "
                          "ground forces, to a copy of a model's specs.")

    def main():
        for foot in run_contact_import(config):
            travel = "" if foot.cop_travel_m != foot.cop_travel_m else \
                f"; centre of pressure travels {foot.cop_travel_m * 1000:.0f} mm over stance"
            print(f"{foot.body}: heel at {np.round(foot.heel_m, 3).tolist()} m, toe at "
                  f"{np.round(foot.toe_m, 3).tolist()} m (foot frame; {foot.events} events)"
                  f"{travel}")
        print(f"wrote {config.out} (a copy of {config.specs} with floor and foot spheres)")

    return run_cli(main)


def _import_architecture(argv: list[str]) -> int:
    config = parse_config(ArchitectureImportConfig, argv, "ostrich-import architecture",
                          "Fill muscles.csv's architecture columns from an OpenSim model.")

    def main():
        result = import_architecture(config.path, config.tables, config.map)
        print(f"architecture of {len(result.merged)} muscles written into "
              f"{config.tables}/muscles.csv")
        if result.unmapped_table:
            print(f"{len(result.unmapped_table)} muscles not in the map (left as they were): "
                  f"{first_of(result.unmapped_table, 6)}")
        if result.unused_opensim:
            print(f"OpenSim muscles no row maps: {', '.join(result.unused_opensim)}")

    return run_cli(main)


IMPORTS = {"mjcf": _import_mjcf, "osim": _import_osim, "mot": _import_motion,
           "architecture": _import_architecture, "contact": _import_contact}


def export_main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "osim":
        return subcommand_usage(argv, "usage: ostrich-export osim --out-file FILE.osim [options]  "
                                      "(see ostrich-export osim --help)")

    config = parse_config(ExportConfig, argv[1:], "ostrich-export osim",
                          "Write the built model as an OpenSim 4 model.")

    def main():
        path, notes = run_export(config)
        for note in notes:
            print(f"note: {note}")
        print(f"wrote {path}" + (f" and {config.report}/validation.csv" if config.report else ""))

    return run_cli(main)

"""ostrich-calibrate: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest
from conftest import exit_status

from tests.conftest import assert_writes_nothing
from workbench.calibrate.cli import main as calibrate_main

CASES = {
    "no samples": (["--samples", "0", "--out", "{tmp}/c"], "--samples must be at least 1"),
    "one moment-arm point": (["--moment-arm-points", "1", "--out", "{tmp}/c"],
                             "--moment-arm-points must be at least 2"),
    "no threads": (["--threads", "0", "--out", "{tmp}/c"], "--threads must be at least 1"),
    "unknown builtin muscle": (["--variant", "neck", "--builtin", "--builtin-muscles", "nosuch",
                                "--out", "{tmp}/c"],
                               "--builtin-muscles nosuch: no such muscle of the model; the valid "
                               "ones: longus_colli_dorsali"),
    "write-tables without tables": (["--write-tables"], "name its folder with --tables"),
    "out is a file": (["--out", "{keep}"], "exists and is not a directory"),
    "missing tables": (["--tables", "{tmp}/none", "--out", "{tmp}/c"], "file not found"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(calibrate_main, argv, tmp_path, refused, message)


def test_write_tables_of_a_derived_variant_is_refused(tmp_path, refused):
    """flexion-first has no muscle rows of its own (model.yaml derives it from full): writing
    its calibration would change full's; the copy of the tables stays as it was."""
    import shutil

    from workbench.build.source import DEFAULT_TABLES

    tables = tmp_path / "tables"
    shutil.copytree(DEFAULT_TABLES, tables)
    before = (tables / "muscles.csv").read_bytes()
    refused(exit_status(calibrate_main, ["--variant", "flexion-first", "--write-tables", "--tables",
                            str(tables), "--samples", "10", "--jump-poses", "0"]),
            "is derived from full in model.yaml and has no muscle rows of its own")
    assert (tables / "muscles.csv").read_bytes() == before

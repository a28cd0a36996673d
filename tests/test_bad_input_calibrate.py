"""ostrich-calibrate: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.calibrate.cli import main as calibrate_main

CASES = {
    "no samples": (["--samples", "0", "--out", "{tmp}/c"], "--samples must be at least 1"),
    "one moment-arm point": (["--moment-arm-points", "1", "--out", "{tmp}/c"],
                             "--moment-arm-points must be at least 2"),
    "no workers": (["--workers", "0", "--out", "{tmp}/c"], "--workers must be at least 1"),
    "write-tables without tables": (["--write-tables"], "name its folder with --tables"),
    "out is a file": (["--out", "{keep}"], "exists and is not a directory"),
    "missing tables": (["--tables", "{tmp}/none", "--out", "{tmp}/c"], "file not found"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(calibrate_main, argv, tmp_path, refused, message)

"""ostrich-import: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import assert_writes_nothing
from workbench.opensim.cli import import_main

ARM = Path(__file__).parent / "data" / "arm.xml"

CASES = {
    "no target folders": (["mjcf", str(ARM)], "give --out-tables and --out-specs"),
    "missing model": (["mjcf", "{tmp}/none.xml", "--out-tables", "{tmp}/t", "--out-specs", "{tmp}/s"],
                      "no such model file"),
    "bad variant pair": (["mjcf", str(ARM), "--variant", "neck", "--out-tables", "{tmp}/t",
                          "--out-specs", "{tmp}/s"], "--variant must look like NAME=VALUE"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(import_main, argv, tmp_path, refused, message)

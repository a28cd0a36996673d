"""ostrich-import: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import assert_writes_nothing
from workbench.opensim.cli import import_main

ARM = Path(__file__).parent / "data" / "arm.xml"
RANKIN = Path(__file__).parents[1] / "reference_data" / "rankin2016" / "Rankin2016_Ostrich.osim"

CASES = {
    "no target folders": (["mjcf", str(ARM)], "required: --out-tables, --out-specs"),
    "missing model": (["mjcf", "{tmp}/none.xml", "--out-tables", "{tmp}/t", "--out-specs", "{tmp}/s"],
                      "no such model file"),
    "bad variant pair": (["mjcf", str(ARM), "--variant", "neck", "--out-tables", "{tmp}/t",
                          "--out-specs", "{tmp}/s"], "--variant must look like NAME=VALUE"),
    "group of a body the model lacks": (["osim", str(RANKIN), "--out-tables", "{tmp}/t",
                                         "--out-specs", "{tmp}/s", "--group", "R_femr=leg"],
                                        "--group R_femr: no such body of the model; the valid "
                                        "ones: pelvis, R_femur"),
    "one length sample": (["osim", str(RANKIN), "--out-tables", "{tmp}/t", "--out-specs",
                           "{tmp}/s", "--length-samples", "1"], "--length-samples must be at least 2"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(import_main, argv, tmp_path, refused, message)

"""ostrich-sweep: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.control.cli import sweep_main

CASES = {
    "no seeds": (["--tasks", "ostrich/neck_reach", "--out", "{tmp}/s"], "at least one --tasks"),
    "seed not a number": (["--tasks", "ostrich/neck_reach", "--seeds", "x", "--out", "{tmp}/s"],
                          "--seeds must be integers"),
    "unknown grid option": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--grid",
                             "wings=2", "--out", "{tmp}/s"], "no option --wings"),
    "grid without values": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--grid",
                             "discount", "--out", "{tmp}/s"], "use NAME=V1,V2"),
    "grid value not a number": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--grid",
                                 "discount=nan", "--steps", "100", "--out", "{tmp}/s"],
                                "--discount must be a finite number"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(sweep_main, argv, tmp_path, refused, message)

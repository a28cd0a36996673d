"""ostrich-static-opt: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import assert_writes_nothing
from workbench.inverse.cli import static_opt_main

RANKIN = Path(__file__).resolve().parents[1] / "models" / "rankin2016"
CASES = {
    "nan residual weight": (["--residual-weight", "nan", "--out-file", "{tmp}/s.npz"],
                            "--residual-weight must be a positive number"),
    "negative reserve weight": (["--reserve-weight", "-1", "--out-file", "{tmp}/s.npz"],
                                "--reserve-weight must be a positive number"),
    "zero root shift bound": (["--max-root-shift-m", "0", "--out-file", "{tmp}/s.npz"],
                              "--max-root-shift-m must be a positive number"),
    "negative root turn bound": (["--max-root-turn-deg", "-1", "--out-file", "{tmp}/s.npz"],
                                 "--max-root-turn-deg must be 0 or more"),
    "unknown clip": (["--clip", "none", "--out-file", "{tmp}/s.npz"], "no clip 'none'"),
    "clip in another folder": (["--clip", "../cassie/0001"], "must be a plain name"),
    "out is a folder": (["--out-file", "{tmp}"], "is a directory"),
    "a foot the model lacks": (["--clip", "0080", "--feet", "r_hoof", "--out-file", "{tmp}/s.npz"],
                               "--feet r_hoof: no such body in the model; the valid ones: ostrich"),
    "existing out file": (["--clip", "0080", "--out-file", "{keep}"], "exists"),
    "variant the tables lack": (["--tables", str(RANKIN / "tables"), "--specs",
                                 str(RANKIN / "specs"), "--variant", "published",
                                 "--out-file", "{tmp}/s.npz"], "no such variant"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(static_opt_main, argv, tmp_path, refused, message)

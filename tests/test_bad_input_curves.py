"""ostrich-curves: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.control.cli import curves_main

CASES = {
    "no runs": (["--out-file", "{tmp}/c.png"], "give at least one --runs"),
    "run without log": (["--runs", "{tmp}", "--out-file", "{tmp}/c.png"], "holds no log.csv"),
    "labels do not match": (["--runs", "{tmp}", "--label", "a", "--label", "b", "--out-file",
                             "{tmp}/c.png"], "2 --label for 1 --runs"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(curves_main, argv, tmp_path, refused, message)

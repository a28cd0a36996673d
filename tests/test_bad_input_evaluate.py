"""ostrich-evaluate: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.control.cli import evaluate_main

CASES = {
    "no policy": (["--out-file", "{tmp}/e.csv"], "--policy is required"),
    "folder without a policy": (["--policy", "{tmp}", "--out-file", "{tmp}/e.csv"],
                                "holds no policy.pt"),
    "zero episodes": (["--policy", "{tmp}", "--episodes", "0"], "--episodes must be positive"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(evaluate_main, argv, tmp_path, refused, message)

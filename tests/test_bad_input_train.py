"""ostrich-train: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.control.cli import train_main

CASES = {
    "no out": (["--task", "ostrich/neck_reach"], "required: --out"),
    "unknown task": (["--task", "ostrich/fly", "--out", "{tmp}/r"], "unknown task ostrich/fly"),
    "task without domain": (["--task", "neck_reach", "--out", "{tmp}/r"], "DOMAIN/TASK"),
    "zero budget": (["--steps", "0", "--out", "{tmp}/r"], "--steps must be positive"),
    "negative workers": (["--workers", "-1", "--out", "{tmp}/r"], "--workers must be >= 0"),
    "bad hidden sizes": (["--hidden-sizes", "big", "--out", "{tmp}/r"], "--hidden-sizes"),
    "resume nothing": (["--resume", "--out", "{tmp}/none"], "no run to resume"),
    "out is a file": (["--out", "{keep}"], "exists and is not a directory"),
    "option of no task": (["--task", "ostrich/neck_reach", "--clip", "cyclic", "--out",
                           "{tmp}/r"], "takes no 'clip'"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(train_main, argv, tmp_path, refused, message)

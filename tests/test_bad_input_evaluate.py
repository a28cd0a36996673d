"""ostrich-evaluate: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import exit_status

from tests.conftest import assert_writes_nothing
from workbench.control.cli import evaluate_main

CASES = {
    "no policy": (["--out-file", "{tmp}/e.csv"], "required: --policy"),
    "folder without a policy": (["--policy", "{tmp}", "--out-file", "{tmp}/e.csv"],
                                "holds no policy.pt"),
    "zero episodes": (["--policy", "{tmp}", "--episodes", "0"], "--episodes must be positive"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(evaluate_main, argv, tmp_path, refused, message)


SHIPPED = Path(__file__).parents[1] / "policies" / "neck_reach"


def _random_bytes(path: Path) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(4096))


def _truncated(path: Path) -> None:
    path.write_bytes((SHIPPED / "policy.pt").read_bytes()[:5000])


def _nan_weight(path: Path) -> None:
    import torch

    saved = torch.load(SHIPPED / "policy.pt", weights_only=False)
    name = next(k for k, v in saved["actor"].items() if v.is_floating_point() and v.numel() > 1)
    saved["actor"][name].view(-1)[3] = float("nan")
    torch.save(saved, path)


def _not_a_dict(path: Path) -> None:
    import torch

    torch.save([1, 2, 3], path)


@pytest.mark.parametrize("corrupt,message", [
    (_random_bytes, "cannot be read as a policy"),
    (_truncated, "cannot be read as a policy"),
    (_not_a_dict, "is not a policy written by ostrich-train"),
    (_nan_weight, "1 of "),
])
def test_a_damaged_policy_file_is_named_in_one_line(corrupt, message, tmp_path, refused):
    folder = tmp_path / "policy"
    folder.mkdir()
    corrupt(folder / "policy.pt")
    refused(exit_status(evaluate_main, ["--policy", str(folder), "--episodes", "1", "--out-file",
                           str(tmp_path / "e.csv")]), f"{folder / 'policy.pt'}", message)
    assert not (tmp_path / "e.csv").exists()

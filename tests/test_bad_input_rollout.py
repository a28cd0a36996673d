"""ostrich-rollout: every bad input exits 2 with one line naming the option or file, writing nothing."""

from __future__ import annotations

import pytest

from tests.conftest import assert_writes_nothing
from workbench.control.cli import rollout_main

CASES = {
    "zero steps": (["--steps", "0", "--strip", "{tmp}/s.png"], "--steps must be at least 1"),
    "negative steps": (["--steps", "-3", "--record", "{tmp}/r.npz"], "at least 1"),
    "zero width": (["--width", "0", "--strip", "{tmp}/s.png"], "--width must be at least 1"),
    "zero strip frames": (["--strip-frames", "0", "--strip", "{tmp}/s.png"],
                          "--strip-frames must be at least 1"),
    "unknown task": (["--task", "ostrich/fly"], "unknown task ostrich/fly"),
    "unknown policy": (["--policy", "clever"], "unknown policy 'clever'"),
    "clip for the neck": (["--task", "ostrich/neck_reach", "--clip", "cyclic"],
                          "takes no 'clip'"),
    "clip in another folder": (["--task", "ostrich/mocap_tracking", "--clip", "../cassie/0001"],
                               "must be a plain name"),
    "unknown mode": (["--task", "ostrich/mocap_tracking", "--mode", "dance"],
                     "unknown mode 'dance'"),
    "record is a folder": (["--record", "{tmp}"], "is a directory"),
    "video inside a file": (["--video", "{keep}/v.mp4"], "is not a directory"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    assert_writes_nothing(rollout_main, argv, tmp_path, refused, message)

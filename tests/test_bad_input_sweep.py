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
    "ray address nobody serves": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--steps",
                                   "100", "--ray", "127.0.0.1:{closed_port}", "--out", "{tmp}/s"],
                                  "nothing answers there within 10 s"),
    "ray address malformed": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--steps", "100",
                               "--ray", "headnode", "--out", "{tmp}/s"],
                              "give 'local', 'auto', HOST:PORT or ray://HOST:PORT"),
}


def _closed_port() -> int:
    """A port nothing listens on: bound and released, so connecting is refused at once."""
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, refused):
    argv, message = CASES[case]
    argv = [a.replace("{closed_port}", str(_closed_port())) for a in argv]
    assert_writes_nothing(sweep_main, argv, tmp_path, refused, message)

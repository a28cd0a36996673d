"""Bad input to ostrich-import, -calibrate, -rollout, -static-opt, -train, -evaluate, -curves and
-sweep: one table per command; each case exits 2 with one line naming the option or file, and
writes nothing (an existing file at the output path is left as it was)."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.build.cli import import_main
from workbench.calibrate.cli import main as calibrate_main
from workbench.control.cli import (curves_main, evaluate_main, rollout_main, static_opt_main,
                                   sweep_main, train_main)

ARM = Path(__file__).parent / "data" / "arm.xml"


def _run(command, argv, tmp_path, refused, message):
    keep = tmp_path / "keep.txt"
    keep.write_text("keep")
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = [a.format(tmp=tmp_path, keep=keep) for a in argv]
    refused(command(argv), message)
    assert sorted(p.name for p in tmp_path.iterdir()) == before and keep.read_text() == "keep"


IMPORT = {
    "no target folders": (["mjcf", str(ARM)], "give --tables and --specs"),
    "missing model": (["mjcf", "{tmp}/none.xml", "--tables", "{tmp}/t", "--specs", "{tmp}/s"],
                      "no such model file"),
    "bad variant pair": (["mjcf", str(ARM), "--variant", "neck", "--tables", "{tmp}/t",
                          "--specs", "{tmp}/s"], "--variant must look like NAME=VALUE"),
}

CALIBRATE = {
    "no samples": (["--samples", "0", "--out", "{tmp}/c"], "--samples must be at least 1"),
    "one moment-arm point": (["--moment-arm-points", "1", "--out", "{tmp}/c"],
                             "--moment-arm-points must be at least 2"),
    "no workers": (["--workers", "0", "--out", "{tmp}/c"], "--workers must be at least 1"),
    "write-tables without tables": (["--write-tables"], "name its folder with --tables"),
    "out is a file": (["--out", "{keep}"], "exists and is not a directory"),
    "missing tables": (["--tables", "{tmp}/none", "--out", "{tmp}/c"], "file not found"),
}

ROLLOUT = {
    "zero steps": (["--steps", "0", "--strip", "{tmp}/s.png"], "--steps must be at least 1"),
    "negative steps": (["--steps", "-3", "--excitations", "{tmp}/r.npz"], "at least 1"),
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
    "excitations is a folder": (["--excitations", "{tmp}"], "is a directory"),
    "video inside a file": (["--video", "{keep}/v.mp4"], "is not a directory"),
}

STATIC_OPT = {
    "nan residual weight": (["--residual-weight", "nan", "--out", "{tmp}/s.npz"],
                            "--residual-weight must be a positive number"),
    "negative reserve weight": (["--reserve-weight", "-1", "--out", "{tmp}/s.npz"],
                                "--reserve-weight must be a positive number"),
    "unknown clip": (["--clip", "none", "--out", "{tmp}/s.npz"], "no clip 'none'"),
    "clip in another folder": (["--clip", "../cassie/0001"], "must be a plain name"),
    "out is a folder": (["--out", "{tmp}"], "is a directory"),
}

TRAIN = {
    "no out": (["--task", "ostrich/neck_reach"], "--out is required"),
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

EVALUATE = {
    "no policy": (["--out", "{tmp}/e.csv"], "--policy is required"),
    "folder without a policy": (["--policy", "{tmp}", "--out", "{tmp}/e.csv"],
                                "holds no policy.pt"),
    "zero episodes": (["--policy", "{tmp}", "--episodes", "0"], "--episodes must be positive"),
}

CURVES = {
    "no runs": (["--out", "{tmp}/c.png"], "give at least one --runs"),
    "run without log": (["--runs", "{tmp}", "--out", "{tmp}/c.png"], "holds no log.csv"),
    "labels do not match": (["--runs", "{tmp}", "--label", "a", "--label", "b", "--out",
                             "{tmp}/c.png"], "2 --label for 1 --runs"),
}

SWEEP = {
    "no seeds": (["--tasks", "ostrich/neck_reach", "--out", "{tmp}/s"], "at least one --tasks"),
    "seed not a number": (["--tasks", "ostrich/neck_reach", "--seeds", "x", "--out", "{tmp}/s"],
                          "--seeds must be integers"),
    "unknown grid option": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--grid",
                             "wings=2", "--out", "{tmp}/s"], "no option --wings"),
    "grid without values": (["--tasks", "ostrich/neck_reach", "--seeds", "0", "--grid",
                             "discount", "--out", "{tmp}/s"], "use NAME=V1,V2"),
}

TABLES = {"import": (import_main, IMPORT), "calibrate": (calibrate_main, CALIBRATE),
          "rollout": (rollout_main, ROLLOUT), "static-opt": (static_opt_main, STATIC_OPT),
          "train": (train_main, TRAIN), "evaluate": (evaluate_main, EVALUATE),
          "curves": (curves_main, CURVES), "sweep": (sweep_main, SWEEP)}
CASES = [(command, case) for command, (_, table) in TABLES.items() for case in table]


@pytest.mark.parametrize("command, case", CASES, ids=[f"{c}: {k}" for c, k in CASES])
def test_bad_input_is_one_line_and_writes_nothing(command, case, tmp_path, refused):
    main, table = TABLES[command]
    argv, message = table[case]
    _run(main, argv, tmp_path, refused, message)

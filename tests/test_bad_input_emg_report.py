"""ostrich-emg-report: every bad input is one line, exit 2, and an earlier report stays intact."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest
from conftest import exit_status

from tests.conftest import snapshot
from tests.test_emg_report import FRAMES, _synthetic
from workbench.emg.cli import main as report_main


def _lab(tmp_path, emg=None, events=None):
    time = np.arange(4000) / 1000
    emg = emg if emg is not None else pd.DataFrame({"time_s": time, "GL": np.sin(time * 50)})
    emg.to_csv(tmp_path / "emg.csv", index=False)
    events = events or [("strike", t) for t in range(4)] + [("toe_off", t + 0.4) for t in range(4)]
    pd.DataFrame(events, columns=["event", "time_s"]).to_csv(tmp_path / "events.csv", index=False)
    return ["--excitations", str(_synthetic(tmp_path)), "--emg-csv", str(tmp_path / "emg.csv"),
            "--emg-events", str(tmp_path / "events.csv")]


def _excitations(**changes):
    return lambda tmp_path: ["--excitations", str(_synthetic(tmp_path, "bad.npz", **changes))]


def _bytes(content: bytes, name="bad.npz"):
    def make(tmp_path):
        (tmp_path / name).write_bytes(content)
        return ["--excitations", str(tmp_path / name)]
    return make


def _npy(tmp_path):
    np.save(tmp_path / "bad.npy", np.zeros(3))
    return ["--excitations", str(tmp_path / "bad.npy")]


def _truncated(tmp_path):
    (tmp_path / "bad.npz").write_bytes(_synthetic(tmp_path).read_bytes()[:200])
    return ["--excitations", str(tmp_path / "bad.npz")]


def _short(tmp_path):
    with np.load(_synthetic(tmp_path)) as data:
        arrays = {k: (data[k][:60] if k != "actuator_names" else data[k]) for k in data.files}
    np.savez(tmp_path / "short.npz", **arrays)
    return ["--excitations", str(tmp_path / "short.npz")]


def _text_cell(tmp_path):
    time = np.arange(4000) / 1000
    emg = pd.DataFrame({"time_s": time, "GL": np.sin(time * 50)}).astype(object)
    emg.loc[2, "GL"] = "loud"
    return _lab(tmp_path, emg)


def _unsorted(tmp_path):
    time = np.arange(4000) / 1000
    emg = pd.DataFrame({"time_s": time, "GL": np.sin(time * 50)})
    emg.loc[1, "time_s"] = 5.0
    return _lab(tmp_path, emg)


def _unmapped(tmp_path):
    time = np.arange(4000) / 1000
    return _lab(tmp_path, pd.DataFrame({"time_s": time, "WING": np.sin(time)}))


def _not_c3d(tmp_path):
    (tmp_path / "bird.c3d").write_text("not a c3d")
    return ["--excitations", str(_synthetic(tmp_path)), "--emg-c3d", str(tmp_path / "bird.c3d")]


def _twice(tmp_path):
    path = _synthetic(tmp_path)
    return ["--excitations", f"a={path}", "--excitations", f"a={path}"]


def _study(tmp_path, sources: str | None, timing_source="EMG_new",
           header="source,kind,label,colour,reference"):
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "new.csv").write_text("muscle,source,burst,onset_pct,offset_pct,touches_start,"
                                    f"touches_end\nGL,{timing_source},1,10,40,False,False\n")
    if sources is not None:
        (folder / "sources.csv").write_text(f"{header}\n" + sources)
    return ["--excitations", str(_synthetic(tmp_path)), "--reference-timing",
            str(folder / "new.csv")]


CASES = {
    "timing without sources.csv": (lambda tmp_path: _study(tmp_path, None),
                                   "sources.csv: not found: every reference timing table needs"),
    "source not described": (lambda tmp_path: _study(tmp_path, "EMG_other,emg,x,,y\n"),
                             "sources.csv, column 'source': no row for source 'EMG_new' of new.csv"),
    "bad source kind": (lambda tmp_path: _study(tmp_path, "EMG_new,measured,x,,y\n"),
                        "sources.csv, line 2, column 'kind': kind 'measured' is not one of emg, "
                        "simulation"),
    "source file missing": (lambda tmp_path: _study(
        tmp_path, "EMG_new,emg,x,,y,gone.csv\n", header="source,kind,label,colour,reference,file"),
        "sources.csv, line 2, column 'file': file 'gone.csv' is not in"),
    "source speed not a speed": (lambda tmp_path: _study(
        tmp_path, "EMG_new,emg,x,,y,fast\n", header="source,kind,label,colour,reference,speed_m_s"),
        "sources.csv, line 2, column 'speed_m_s': speed_m_s 'fast' is not a speed"),
    "missing timing file": (lambda tmp_path: ["--excitations", str(_synthetic(tmp_path)),
                                              "--reference-timing", str(tmp_path / "none.csv")],
                            "none.csv: reference timing file not found"),
    "no excitations": (lambda tmp_path: [], "required: --excitations"),
    "missing file": (lambda tmp_path: ["--excitations", str(tmp_path / "none.npz")],
                     "file not found"),
    "nan excitation": (_excitations(excitations=np.full((FRAMES, 2), np.nan)),
                       "not finite at frame 0"),
    "excitation above one": (_excitations(excitations=np.full((FRAMES, 2), 1.5)),
                             "is 1.5 at frame 0, outside [0, 1]"),
    "names do not match": (_excitations(excitations=np.zeros((FRAMES, 3))),
                           "expected (400 frames, 2 actuators)"),
    "nan time": (_excitations(time_s=np.where(np.arange(FRAMES) == 5, np.nan,
                                              np.arange(FRAMES) * 0.01)),
                 "time_s must hold at least two finite times"),
    "zero frames": (_excitations(time_s=np.zeros(0), excitations=np.zeros((0, 2)),
                                 stance=np.zeros((0, 2), bool)), "at least two finite times"),
    "time gap": (_excitations(time_s=np.r_[np.arange(200) * 0.01, 3.0 + np.arange(200) * 0.01]),
                 "time has a gap at frame 200"),
    "two episodes": (_excitations(time_s=np.r_[np.arange(150) * 0.01, np.arange(250) * 0.01]),
                     "time goes backwards at frame 150 (t = 0.000 s after 1.490 s)"),
    "flat stance": (_excitations(stance=np.ones(FRAMES, bool)), "stance has shape (400,)"),
    "never in stance": (_excitations(stance=np.zeros((FRAMES, 2), bool)), "no complete stride"),
    "shorter than a stride": (_short, "no complete stride"),
    "a .npy file": (_npy, "a single array (.npy)"),
    "truncated npz": (_truncated, "not a readable .npz file"),
    "text as npz": (_bytes(b"time_s,excitations\n"), "not a readable .npz file"),
    "missing array": (lambda tmp_path: (np.savez(tmp_path / "bare.npz", time_s=np.arange(3.0)),
                                        ["--excitations", str(tmp_path / "bare.npz")])[1],
                      "no 'excitations' array"),
    "label given twice": (_twice, "label 'a' given twice"),
    "emg fraction 3": (lambda tmp_path: [*_lab(tmp_path), "--emg-fraction", "3"],
                       "--emg-fraction must lie between 0 and 1"),
    "lab emg text cell": (_text_cell, "emg.csv, line 4, column 'GL': 'loud' is empty"),
    "lab emg unsorted": (_unsorted, "emg.csv, line 4, column 'time_s': time_s must increase"),
    "lab channel unmapped": (_unmapped, "EMG channel(s) WING name no muscle of the muscle map"),
    "lab events without stride": (lambda tmp_path: _lab(tmp_path, events=[("strike", 0.0),
                                                                         ("toe_off", 0.4)]),
                                  "events.csv: no complete stride"),
    "lab csv without events": (lambda tmp_path: _lab(tmp_path)[:4],
                               "--emg-csv and --emg-events go together"),
    "not a c3d": (_not_c3d, "not a readable C3D file"),
}


@pytest.fixture(scope="module")
def earlier_report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("earlier")
    assert report_main(["--excitations", str(_synthetic(folder)), "--out",
                        str(folder / "report")]) == 0
    return folder / "report"


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_refused_and_the_earlier_report_is_intact(case, tmp_path, refused,
                                                                earlier_report):
    make_argv, message = CASES[case]
    out = tmp_path / "report"
    shutil.copytree(earlier_report, out)
    before = snapshot(out)
    refused(exit_status(report_main, [*make_argv(tmp_path), "--out", str(out)]), message)
    assert snapshot(out) == before


def test_output_that_is_a_file_is_refused(tmp_path, refused):
    target = tmp_path / "report.txt"
    target.write_text("keep")
    refused(exit_status(report_main, ["--excitations", str(_synthetic(tmp_path)), "--out", str(target)]),
            "exists and is not a directory")
    assert target.read_text() == "keep"


def test_a_folder_of_other_files_is_not_replaced(tmp_path, refused):
    (tmp_path / "thesis").mkdir()
    (tmp_path / "thesis" / "chapter1.tex").write_text("precious")
    refused(exit_status(report_main, ["--excitations", str(_synthetic(tmp_path)), "--out",
                         str(tmp_path / "thesis")]), "did not write")
    assert (tmp_path / "thesis" / "chapter1.tex").read_text() == "precious"


def test_concurrent_reports_into_one_folder_leave_one_whole_report(tmp_path):
    import subprocess
    import sys

    path, out = _synthetic(tmp_path), tmp_path / "report"
    command = [sys.executable, "-c", "from workbench.emg.cli import main; raise SystemExit(main())",
               "--excitations", str(path), "--out", str(out)]
    runs = [subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            for _ in range(3)]
    codes = [run.wait(timeout=300) for run in runs]
    assert 0 in codes and set(codes) <= {0, 2}
    names = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert names == [".workbench-outputs", "figures/timing.pdf", "figures/timing.png",
                     "metrics.csv", "peer_metrics.csv", "report.html", "summary.csv", "timing.csv"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".report")]

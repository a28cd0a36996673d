"""Outputs: paths checked before any computation, directories swapped in whole, Ctrl-C."""

import hashlib
import os
import subprocess
import sys

import pytest
from conftest import snapshot

from workbench.emg.cli import main as report_main
from workbench.outputs import OutputError, check_output


def test_check_output_by_hand(tmp_path):
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    check_output(tmp_path / "new" / "deeper" / "out.npz")  # folders are made later
    with pytest.raises(OutputError, match="is a directory, expected a file"):
        check_output(tmp_path)
    with pytest.raises(OutputError, match="exists and is not a directory"):
        check_output(afile, directory=True)
    with pytest.raises(OutputError, match="is not a directory"):
        check_output(afile / "inside.npz")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # root may write anywhere; the check agrees with the OS
            check_output(locked / "out.npz")
        else:
            with pytest.raises(OutputError, match="is not writable"):
                check_output(locked / "out.npz")
    finally:
        locked.chmod(0o700)


def test_replace_directory_swaps_whole_outputs_and_spares_other_folders(tmp_path):
    from workbench.outputs import replace_directory

    out = tmp_path / "report"
    replace_directory(out, {out / "report.html": "old", out / "figures" / "old.pdf": b"%PDF"},
                      marker="report.html")
    replace_directory(out, {out / "report.html": "new", out / "metrics.csv": "a,b"},
                      marker="report.html")
    assert sorted(p.name for p in out.rglob("*")) == [".workbench-outputs", "metrics.csv",
                                                      "report.html"]
    assert (out / "report.html").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # no staging folder left
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError, match="did not write .thesis.tex"):
        replace_directory(mine, {mine / "report.html": "x"}, marker="report.html")
    assert (mine / "thesis.tex").read_text() == "precious"


def _failing_second_rename(monkeypatch, before_failing=lambda: None):
    """Make the swap's second rename (staging -> out) fail after ``before_failing`` ran."""
    import workbench.outputs as outputs

    calls, real = [], os.replace

    def replace(source, target):
        calls.append(target)
        if len(calls) == 2:
            before_failing()
            raise OSError(39, "Directory not empty")
        return real(source, target)

    monkeypatch.setattr(outputs.os, "replace", replace)


def test_a_failed_swap_puts_the_old_output_back_or_keeps_the_other_runs(tmp_path, monkeypatch):
    from workbench.outputs import replace_directory

    out = tmp_path / "report"
    replace_directory(out, {out / "report.html": "old"}, marker="report.html")
    _failing_second_rename(monkeypatch)
    with pytest.raises(OutputError, match="written by another run"):
        replace_directory(out, {out / "report.html": "new"}, marker="report.html")
    assert (out / "report.html").read_text() == "old"  # nothing took its place: it is back
    assert [p.name for p in tmp_path.iterdir()] == ["report"]

    def other_run_writes():
        out.mkdir()
        (out / "report.html").write_text("other")

    _failing_second_rename(monkeypatch, other_run_writes)
    with pytest.raises(OutputError, match="its output is kept"):
        replace_directory(out, {out / "report.html": "new"}, marker="report.html")
    assert (out / "report.html").read_text() == "other"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # no old or staging folder left


def test_a_users_file_in_an_earlier_output_is_refused_or_kept_with_force(tmp_path):
    from workbench.outputs import replace_directory

    out = tmp_path / "report"
    replace_directory(out, {out / "report.html": "old", out / "figures" / "a.png": b"1"},
                      marker="report.html")
    (out / "figures" / "my_sketch.png").write_bytes(b"mine")
    (out / "notes.md").write_text("my notes")
    with pytest.raises(OutputError, match="figures/my_sketch.png, notes.md"):
        replace_directory(out, {out / "report.html": "new"}, marker="report.html")
    assert (out / "report.html").read_text() == "old" and (out / "figures" / "a.png").exists()
    replace_directory(out, {out / "report.html": "new"}, marker="report.html", force=True)
    assert (out / "report.html").read_text() == "new"
    assert not (out / "figures" / "a.png").exists()  # the command's own earlier file: replaced
    assert (out / "notes.md").read_text() == "my notes"
    assert (out / "figures" / "my_sketch.png").read_bytes() == b"mine"
    # kept files stay the user's: the next run without --force is refused again
    with pytest.raises(OutputError, match="did not write"):
        replace_directory(out, {out / "report.html": "newer"}, marker="report.html")


def test_a_folder_written_before_manifests_is_the_commands_only_by_its_marker(tmp_path):
    from workbench.outputs import replace_directory

    out = tmp_path / "report"
    out.mkdir()
    (out / "report.html").write_text("old")
    replace_directory(out, {out / "report.html": "new"}, marker="report.html")
    assert (out / "report.html").read_text() == "new"
    (out / ".workbench-outputs").unlink()
    (out / "extra.csv").write_text("?")
    with pytest.raises(OutputError, match="extra.csv"):
        replace_directory(out, {out / "report.html": "x"}, marker="report.html")


def test_a_new_emg_report_leaves_no_file_of_the_old_one(tmp_path, capsys):
    from tests.test_emg_report import _synthetic

    out = tmp_path / "report"
    assert report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out)]) == 0
    (out / "figures" / "stale.pdf").write_bytes(b"old")  # as if an earlier version wrote it:
    with open(out / ".workbench-outputs", "a") as manifest:  # listed in its manifest
        manifest.write("figures/stale.pdf\n")
    assert report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out)]) == 0
    assert not (out / "figures" / "stale.pdf").exists() and (out / "report.html").exists()


def _wait_for_solved_frames(stream) -> str:
    """Read ``stream`` (text) until the progress bar shows a first solved frame ("| N/" with
    N >= 1), and return what was read: the command is then inside its per-frame solves.
    Returns early, with what was read, if the stream ends (the command exited)."""
    import re

    seen = ""
    while True:
        char = stream.read(1)
        if not char:
            return seen
        seen += char
        if re.search(r"\| *[1-9]\d*/\d+", seen):
            return seen


def test_ctrl_c_during_static_optimisation_stops_it_and_writes_nothing(tmp_path):
    import signal
    import subprocess
    import sys

    out = tmp_path / "so.npz"
    process = subprocess.Popen(
        [sys.executable, "-c", "from workbench.inverse.cli import static_opt_main; "
         "raise SystemExit(static_opt_main())", "--clip", "cyclic", "--out-file", str(out),
         "--progress"],
        stderr=subprocess.PIPE, text=True,  # Ctrl-C as in a terminal, also from a background job
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # The handshake: wait (however long a loaded machine takes) until the progress bar shows
    # a solved frame, so the signal arrives inside the per-frame solves, never before.
    started = _wait_for_solved_frames(process.stderr)
    assert process.poll() is None, f"static optimisation ended before it was interrupted: {started}"
    # press again, as a user would, if it goes on (a compiled solver may hold the signal)
    for _ in range(3):
        process.send_signal(signal.SIGINT)
        try:
            _, error = process.communicate(timeout=5.0)
            break
        except subprocess.TimeoutExpired:
            continue
    else:
        _, error = process.communicate(timeout=60)
    assert process.returncode == 130
    assert error.strip().splitlines()[-1] == "interrupted; nothing written"
    assert not out.exists() and not list(tmp_path.iterdir())


def test_build_checks_its_outputs_before_building(tmp_path, capsys):
    from workbench.build.cli import build_main

    afile = tmp_path / "file.txt"
    afile.write_text("keep")
    assert build_main(["--variant", "neck", "--out", str(afile)]) == 2
    assert "--out" in capsys.readouterr().err
    assert build_main(["--variant", "neck", "--render", str(tmp_path), "--width", "10"]) == 2
    assert "--render" in capsys.readouterr().err
    assert build_main(["--variant", "neck", "--render", str(tmp_path / "p.png"),
                       "--width", "0"]) == 2
    assert "--width and --height must be at least 1" in capsys.readouterr().err
    assert afile.read_text() == "keep" and not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("command", ["emg", "build"])
def test_commands_keep_a_users_file_in_their_output_folder(tmp_path, capsys, command):
    from tests.test_emg_report import _synthetic
    from workbench.build.cli import build_main

    out = tmp_path / "out"
    if command == "emg":
        argv, main = ["--excitations", str(_synthetic(tmp_path)), "--out", str(out)], report_main
    else:
        argv, main = ["--variant", "neck", "--out", str(out)], build_main
    assert main(argv) == 0
    (out / "my_notes.txt").write_text("keep me")
    before = snapshot(out)
    capsys.readouterr()
    assert main(argv) == 2
    assert "my_notes.txt" in capsys.readouterr().err and snapshot(out) == before
    assert main(argv + ["--force"]) == 0
    assert (out / "my_notes.txt").read_text() == "keep me"


def test_a_second_run_into_an_output_being_written_is_refused_naming_the_first(tmp_path):
    """Two processes: the first claims the output and waits (it says so); the second is
    refused at once with the first's process id; once the first exits its lock is gone."""
    from workbench.outputs import LOCKS, claim_output

    out = tmp_path / "run"
    first = subprocess.Popen(
        [sys.executable, "-c", "import sys; from workbench.outputs import check_output; "
         f"check_output({str(out)!r}, directory=True); print('claimed', flush=True); "
         "sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert first.stdout.readline().strip() == "claimed"
        with pytest.raises(OutputError, match=rf"is being written by another run \(process "
                                              rf"{first.pid}: -c\)"):
            check_output(out, directory=True)
    finally:
        first.communicate("")
    assert first.returncode == 0
    check_output(out, directory=True)  # released at the first's exit: this process takes it
    check_output(out, directory=True)  # and may claim it again
    stale = tmp_path / "stale"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True)
    lock = LOCKS / (hashlib.sha1(str(stale.resolve()).encode()).hexdigest() + ".lock")
    lock.write_text(f"{dead.stdout.strip()}\nold command\n{stale}\n")
    claim_output(stale)  # a lock whose process is gone is taken over
    assert lock.read_text().split("\n")[0] == str(os.getpid())


def test_training_into_a_folder_another_run_writes_is_refused(tmp_path, capsys):
    from workbench.control.cli import train_main

    out = tmp_path / "run"
    first = subprocess.Popen(
        [sys.executable, "-c", "import sys; from workbench.outputs import claim_output; "
         f"claim_output({str(out)!r}); print('claimed', flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert first.stdout.readline().strip() == "claimed"
        assert train_main(["--out", str(out), "--task", "ostrich/neck_reach", "--steps", "10"]) == 2
    finally:
        first.communicate("")
    assert f"is being written by another run (process {first.pid}" in capsys.readouterr().err
    assert not out.exists()


OUT_FILE_COMMANDS = {
    "ostrich-static-opt": ["--clip", "0080", "--out-file", "{out}"],
    "ostrich-evaluate": ["--policy", "policies/neck_reach", "--episodes", "1", "--out-file", "{out}"],
    "ostrich-curves": ["--runs", "policies/neck_reach", "--out-file", "{out}"],
    "ostrich-rollout": ["--task", "ostrich/neck_reach", "--steps", "2", "--record", "{out}"],
    "ostrich-view": ["--clip", "0080", "--out-file", "{out}"],
    "ostrich-mocap cyclic": ["--clip", "0080", "--frames", "0:20", "--out-file", "{out}"],
    "ostrich-mocap accelerations": ["--out-file", "{out}"],
    "ostrich-import mot": ["reference_data/rankin2016/Ostrich_Run.mot", "--tables",
                           "models/rankin2016/tables", "--specs", "models/rankin2016/specs",
                           "--out-file", "{out}"],
    "ostrich-export osim": ["--out-file", "{out}"],
}
"""A command line per command that writes a file, the file being {out}."""


@pytest.mark.parametrize("command", sorted(OUT_FILE_COMMANDS))
def test_an_existing_output_file_is_refused_the_same_in_every_command(command, tmp_path, refused):
    """The file exists: one line naming it, exit 2, the file as it was, before any work."""
    import importlib

    import tomllib
    from conftest import exit_status

    name, _, sub = command.partition(" ")
    scripts = tomllib.loads(open("pyproject.toml").read())["project"]["scripts"]
    module, function = scripts[name].split(":")
    main = getattr(importlib.import_module(module), function)
    out = tmp_path / "existing.out"
    out.write_text("mine")
    argv = ([sub] if sub else []) + [a.format(out=out) for a in OUT_FILE_COMMANDS[command]]
    refused(exit_status(main, argv), str(out), "exists")
    assert out.read_text() == "mine"

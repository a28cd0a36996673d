"""One error family below the stages: every stage's input/output error is a WorkbenchError, and
every command reports one in a single line with exit status 2."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from workbench.config import run_cli
from workbench.errors import TableError, WorkbenchError

PACKAGE = Path(__file__).resolve().parents[1] / "workbench"


def _error_classes():
    """Every class named ...Error defined in the package, with its module."""
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name.endswith("Error"):
                module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
                yield module, node.name


@pytest.mark.parametrize("module,name", list(_error_classes()))
def test_every_error_class_belongs_to_the_family(module, name):
    import importlib

    assert issubclass(getattr(importlib.import_module(module), name), WorkbenchError)


def test_a_family_error_is_one_line_and_exit_2(capsys):
    def main():
        raise TableError("t.csv", "must be positive", line=3, column="fmax_n", row_name="r_gl")

    assert run_cli(main) == 2
    assert capsys.readouterr().err == "error: t.csv, line 3 (r_gl), column 'fmax_n': must be positive\n"


def test_stages_take_shared_pieces_from_below_not_from_each_other():
    """The EMG and calibration stages import errors and CSV helpers from workbench.errors /
    workbench.tables, not from the build stage's package."""
    for stage in ("emg", "calibrate", "control", "mocap"):
        for path in (PACKAGE / stage).rglob("*.py"):
            text = path.read_text()
            assert "workbench.build.tables" not in text, path
            assert "workbench.emg.gait" not in text, path


def test_a_bug_shows_its_traceback_and_asks_for_a_report(capsys):
    def main():
        import numpy as np

        np.zeros(3).reshape(2, 2)  # numpy's own ValueError: not the user's input

    assert run_cli(main) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "reshape" in err
    assert err.strip().splitlines()[-1].startswith("error: this is a bug in the workbench")


def test_a_user_error_shows_its_traceback_only_when_debugging(capsys, monkeypatch):
    def main():
        raise WorkbenchError("--steps must be positive")

    monkeypatch.delenv("WORKBENCH_DEBUG", raising=False)
    assert run_cli(main) == 2
    assert capsys.readouterr().err == "error: --steps must be positive\n"
    monkeypatch.setenv("WORKBENCH_DEBUG", "1")
    assert run_cli(main) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.endswith("error: --steps must be positive\n")


def test_every_command_takes_debug(capsys, monkeypatch):
    from workbench.control.cli import curves_main

    monkeypatch.delenv("WORKBENCH_DEBUG", raising=False)
    assert curves_main(["--runs", "/nonexistent/run", "--out-file", "/tmp/x.png", "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("error: ")
    assert curves_main(["--runs", "/nonexistent/run", "--out-file", "/tmp/x.png"]) == 2
    assert "Traceback" not in capsys.readouterr().err

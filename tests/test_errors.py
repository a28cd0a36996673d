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

    assert run_cli(main, ()) == 2
    assert capsys.readouterr().err == "error: t.csv, line 3 (r_gl), column 'fmax_n': must be positive\n"


def test_stages_take_shared_pieces_from_below_not_from_each_other():
    """The EMG and calibration stages import errors and CSV helpers from workbench.errors /
    workbench.tables, not from the build stage's package."""
    for stage in ("emg", "calibrate", "control", "mocap"):
        for path in (PACKAGE / stage).rglob("*.py"):
            text = path.read_text()
            assert "workbench.build.tables" not in text, path
            assert "workbench.emg.gait" not in text, path

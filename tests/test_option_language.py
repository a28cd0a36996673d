"""One option language across every command and subcommand (README, "A first session"): ``--out``
is a folder, ``--out-file`` a file, an importer's outputs are ``--out-tables``/``--out-specs``
(``--tables``/``--specs`` are always the model read), no former spellings and no abbreviations
are accepted, and every parser takes ``--debug``. Checked on the parsers' own help texts."""

from __future__ import annotations

import contextlib
import importlib
import io
import re
from pathlib import Path

import pytest
import tomllib

from workbench.studies.cli import STUDIES

SCRIPTS = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"][
    "scripts"]
SUBCOMMANDS = {"ostrich-import": ["mjcf", "osim", "mot", "architecture", "contact"],
               "ostrich-export": ["osim"],
               "ostrich-mocap": ["ik", "fill", "train-filler", "cyclic", "virtual-markers",
                                 "accelerations", "pose-prior"],
               "ostrich-study": sorted(STUDIES)}
RESUMING = ("ostrich-train", "ostrich-sweep")
"""Commands whose existing --out is their own run, continued with --resume (no --force)."""
PARSERS = [(name, sub) for name in sorted(SCRIPTS) for sub in SUBCOMMANDS.get(name, [None])]


def command(name: str):
    module, function = SCRIPTS[name].split(":")
    return getattr(importlib.import_module(module), function)


def help_options(name: str, sub: str | None) -> dict[str, str]:
    """Each option of the parser and its help text, from ``--help``."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as done:
        command(name)(([sub] if sub else []) + ["--help"])
    assert done.value.code == 0
    options, current = {}, None
    for line in out.getvalue().splitlines():
        found = re.match(r"^  (--[a-z0-9-]+)(?:[ ,]|$)(.*)", line)
        if found:
            current = found.group(1)
            options[current] = found.group(2)
        elif current and line.startswith("   "):
            options[current] += " " + line.strip()
        else:
            current = None
    return {flag: " ".join(text.split()) for flag, text in options.items()}


def test_the_mocap_subcommands_listed_here_are_the_commands():
    from workbench.mocap.cli import COMMANDS

    assert sorted(COMMANDS) == sorted(SUBCOMMANDS["ostrich-mocap"])


@pytest.mark.parametrize("name,sub", PARSERS)
def test_options_mean_one_thing(name, sub):
    options = help_options(name, sub)
    assert "--debug" in options
    if "--out" in options:
        assert re.search(r"folder|directory", options["--out"]), options["--out"]
    if "--out-file" in options:
        assert not re.search(r"folder|directory", options["--out-file"]), options["--out-file"]
    if "--out-tables" in options or "--out-specs" in options:
        assert "--tables" not in options and "--specs" not in options
    for flag in options:
        assert flag == flag.lower() and "_" not in flag
    if any(flag in options for flag in ("--out", "--out-file", "--record", "--render", "--video",
                                        "--strip")) and name not in RESUMING:
        assert "--force" in options, "an existing output is refused unless --force says so"


@pytest.mark.parametrize("argv,unknown", [
    (["--policy", "x", "--out", "y.csv"], "--out"),            # --out-file's former spelling
    (["--policy", "x", "--episode", "3"], "--episode"),         # an abbreviation of --episodes
])
def test_former_spellings_and_abbreviations_are_refused(argv, unknown, capsys):
    with pytest.raises(SystemExit) as done:
        command("ostrich-evaluate")(argv)
    assert done.value.code == 2
    assert f"unrecognized arguments: {unknown}" in capsys.readouterr().err


def refusal(name: str, sub: str | None, argv: list[str], capsys) -> str:
    """The one-line error of a command line the parser refuses (exit 2)."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as done:
        command(name)(([sub] if sub else []) + argv)
    assert done.value.code == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("error: ") and len(error.splitlines()) == 1, error
    return error


def test_required_options_are_required_by_the_parser_in_one_line(capsys):
    """Every option whose help says "(required)" is one argparse requires: given nothing, the
    parser names them all on one line; an unknown option is one line too."""
    requiring = 0
    for name, sub in PARSERS:
        options = help_options(name, sub)
        required = [flag for flag, text in options.items() if "(required)" in text]
        if required:
            requiring += 1
            error = refusal(name, sub, [], capsys)
            assert all(flag in error for flag in required), (name, sub, error)
        refusal(name, sub, ["--nosuch"], capsys)  # unknown (or a required one missing): one line
    assert requiring >= 15  # the importers, exporters, mocap tools, train, evaluate, the report


def test_the_model_options_mean_the_same_everywhere():
    """A command that reads a model by --tables, --specs and --variant takes them from one shared
    set (``workbench.config.ModelOptions``), or, where the model must be given, from
    ``GivenModel``: the same words in every help text."""
    import dataclasses

    from workbench.config import GivenModel, ModelOptions

    def words(config, name):
        field = {f.name: f for f in dataclasses.fields(config)}[name]
        return " ".join(field.metadata["help"].split())

    shared = {(words(c, "tables"), words(c, "specs")) for c in (ModelOptions, GivenModel)}
    using = 0
    for name, sub in PARSERS:
        options = help_options(name, sub)
        if "--tables" in options and "--specs" in options and "--variant" in options:
            using += 1
            pair = tuple(options[f].split(" ", 1)[1] for f in ("--tables", "--specs"))  # no metavar
            assert any(all(text.startswith(words) for text, words in zip(pair, known))
                       for known in shared), (name, sub, pair)
    assert using >= 6  # build, inertia report, calibrate, static-opt, export, mot, cyclic

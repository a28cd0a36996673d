"""Command lines generated from typed config dataclasses.

Each field of a stage's config needs ``metadata={"help": ...}``; the field
becomes ``--field-name``. Supported types: str, int, float, bool (a flag),
Path, ``X | None``, ``Literal[...]`` (choices) and ``list[X]`` of those (repeatable).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import traceback
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, TypeVar

from workbench.errors import WorkbenchError

C = TypeVar("C")
_DEBUG = False
"""Set by a command's ``--debug`` (see :func:`debugging`)."""


def unwrap_optional(kind: Any) -> Any:
    args = [a for a in typing.get_args(kind) if a is not type(None)]
    if typing.get_origin(kind) in (typing.Union, getattr(__import__("types"), "UnionType", None)) \
            and len(args) == 1:
        return args[0]
    return kind


def _argument(field: dataclasses.Field, kind: Any) -> tuple[list[str], dict]:
    flag = "--" + field.name.replace("_", "-")
    help_text = field.metadata.get("help")
    if not help_text:
        raise TypeError(f"config field {field.name!r} has no help text")
    default = field.default if field.default is not dataclasses.MISSING else (
        field.default_factory() if field.default_factory is not dataclasses.MISSING else None)
    # One "(default: ...)" per option: none added where the text says the default itself.
    said = "(default" in help_text or "(required" in help_text
    required = bool(field.metadata.get("required"))
    suffix = " (required)" if required else f" (default: {default})"
    options: dict[str, Any] = {"help": help_text if said else help_text + suffix,
                               "default": default}
    if required:
        options["required"] = True
    kind = unwrap_optional(kind)
    if kind is bool:
        options["action"] = argparse.BooleanOptionalAction
    elif typing.get_origin(kind) is Literal:
        options["choices"] = list(typing.get_args(kind))
    elif typing.get_origin(kind) is list:
        item = (typing.get_args(kind) or (str,))[0]
        options.update(action="append", default=None, type=item)
        options["help"] = help_text if help_text.endswith("(repeatable)") else \
            f"{help_text}{' (required)' if required else ''} (repeatable)"
    else:
        options["type"] = kind
    if field.metadata.get("positional"):
        return [field.name], {k: v for k, v in options.items() if k != "default"}
    return [flag], options


class OneLineParser(argparse.ArgumentParser):
    """``argparse`` whose errors (a missing required option, an unknown one, a bad value) are one
    line on stderr, as the commands' other user errors are, and exit status 2."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def arg_parser(config: type, prog: str, description: str) -> argparse.ArgumentParser:
    """An ``argparse`` parser with one option per field of ``config``."""
    parser = OneLineParser(prog=prog, description=description, allow_abbrev=False)
    hints = typing.get_type_hints(config)
    for field in dataclasses.fields(config):
        names, options = _argument(field, hints[field.name])
        parser.add_argument(*names, **options)
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of a user error too (or set WORKBENCH_DEBUG=1)")
    return parser


def parse_config(config: type[C], argv: list[str] | None, prog: str, description: str) -> C:
    """Parse ``argv`` into an instance of ``config``.

    A config with a ``progress`` field gets progress bars when run from a
    terminal (``argv`` None and stderr a TTY) unless the flag says otherwise.
    """
    global _DEBUG
    namespace = arg_parser(config, prog, description).parse_args(argv)
    _DEBUG = namespace.debug
    values = {}
    for field in dataclasses.fields(config):
        value = getattr(namespace, field.name)
        if value is None and field.default_factory is not dataclasses.MISSING:
            value = field.default_factory()
        values[field.name] = value
    parsed = config(**values)
    if argv is None and hasattr(parsed, "progress") and sys.stderr.isatty() \
            and "--no-progress" not in sys.argv:
        parsed.progress = True
    return parsed


def explicit_options(config: type, argv: list[str] | None) -> set[str]:
    """Names of the fields of ``config`` given on the command line ``argv``."""
    parser = arg_parser(config, "explicit", "")
    for action in parser._actions:
        action.default = argparse.SUPPRESS
    parser.exit_on_error = False
    return set(vars(parser.parse_known_args(argv)[0]))


REPORT_BUG = ("this is a bug in the workbench, not in your input: please report it with the "
              "command line and the traceback above")


def debugging() -> bool:
    """Whether user errors show their traceback too (``--debug`` or ``WORKBENCH_DEBUG=1``)."""
    return _DEBUG or os.environ.get("WORKBENCH_DEBUG", "") not in ("", "0")


def run_cli(main: Callable[[], Any]) -> int:
    """Run ``main``. A user error (the ``WorkbenchError`` family, a missing file) is one line
    on stderr and exit status 2; Ctrl-C says so and returns 130 (outputs are written whole or
    not at all, so nothing is left); anything else is a bug:
    its traceback, a line asking to report it, exit status 1. With :func:`debugging`, user
    errors show their traceback as well."""
    expected = (WorkbenchError, FileNotFoundError, NotADirectoryError)
    try:
        main()
    except expected as error:
        if debugging():
            traceback.print_exc()
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as interrupt:  # a stage may say what it kept (e.g. a checkpoint)
        print(str(interrupt) or "interrupted; nothing written", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        print(f"error: {REPORT_BUG}", file=sys.stderr)
        return 1
    return 0


def path_field(help_text: str, default: Path | None = None, positional: bool = False,
               required: bool = False) -> Any:
    """A path option (``positional``: an argument without a flag; ``required``: the command
    line must give it, though Python callers may leave it None and have the stage say so)."""
    return dataclasses.field(default=default, metadata={"help": help_text, "positional": positional,
                                                        "required": required})


def option(help_text: str, default: Any, required: bool = False) -> Any:
    """An option with its help text (``required``: as for :func:`path_field`)."""
    metadata = {"help": help_text, "required": required}
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


VARIANT_HELP = ("model variant, a name in the specs' model.yaml; the project's: full (legs and "
                "neck, 120 muscles), neck (rib cage fixed, 52 neck muscles), legs (neck welded, 68 "
                "leg muscles), legs-torque (motors, no muscles), published / published-neck (full "
                "and neck with the published OstrichRL wrapping, before ostrich-repair-paths), "
                "flexion-first (full with the hips' hinges flexion first)")


@dataclasses.dataclass
class ModelOptions:
    """The model a command reads, by the same three options in every command: ``--tables`` and
    ``--specs`` (the project's ``muscle_tables/`` and ``specs/`` when not given; another
    model's clips live in ``clips/<its model name>/``) and ``--variant``."""

    tables: Path | None = path_field("muscle tables folder (default: the project's muscle_tables/)")
    specs: Path | None = path_field("skeleton specs folder (default: the project's specs/)")
    variant: str = option(VARIANT_HELP, "full")


@dataclasses.dataclass
class GivenModel:
    """A model the command must be told (an imported one, say): ``--tables`` and ``--specs``,
    both required."""

    tables: Path | None = path_field("muscle tables of the model", required=True)
    specs: Path | None = path_field("skeleton specs of the model (read, not changed)",
                                    required=True)


def subcommand_usage(argv: list[str], usage: str) -> int:
    """For a command with subcommands given none it knows: ``usage`` on stdout and exit 0 when
    asked for (``--help``/``-h``), else on stderr and exit 2."""
    asked = bool(argv) and argv[0] in ("-h", "--help")
    print(usage, file=sys.stdout if asked else sys.stderr)
    return 0 if asked else 2

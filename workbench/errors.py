"""The workbench's error family: every problem with a user's input or output that a command
reports in one line (``error: ...``, exit status 2) derives from :class:`WorkbenchError`.

The stages raise the specific subclasses (``TableError``, ``OutputError``, ``OsimError``,
``MeshError``, ``NoStrideError`` ...); the command-line wrappers catch the family. It lives
below the stages, so no stage imports another's package for it.
"""

from __future__ import annotations


class WorkbenchError(ValueError):
    """A bad input, a refused output or a fault the user can act on (says what and where)."""


class TableError(WorkbenchError):
    """A table cell, row or file that cannot be used: names the file, the line, the row's name
    and the column."""

    def __init__(self, source: str, message: str, line: int | None = None,
                 column: str | None = None, row_name: str | None = None):
        self.source, self.line, self.column, self.row_name = source, line, column, row_name
        where = source
        if line is not None:
            where += f", line {line}"
            if row_name:
                where += f" ({row_name})"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {message}")


def said(failure: BaseException, limit: int = 160) -> str:
    """A library's exception in one short line (its type and message, whitespace folded), for
    a user error that names what went wrong reading a file."""
    text = " ".join(str(failure).split())
    return f"{type(failure).__name__}: {text[:limit]}{'...' if len(text) > limit else ''}"


def first_of(names, limit: int) -> str:
    """``names`` joined by commas, the first ``limit`` of them and "and N more" for the rest."""
    names = list(names)
    return ", ".join(names[:limit]) + (f" and {len(names) - limit} more"
                                       if len(names) > limit else "")


def check_names(given, known, what: str, option: str) -> None:
    """Refuse the first of ``given`` that is not in ``known`` (e.g. muscles of the model):
    a ``WorkbenchError`` naming ``option`` and listing the valid ``what`` (the first 20)."""
    known = list(known)
    for name in given:
        if name not in known:
            raise WorkbenchError(f"{option} {name}: no such {what}; the valid ones: "
                                 f"{first_of(known, 20) or 'none'}")

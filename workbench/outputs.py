"""Checks that an output path can be written, made before any long computation.

``check_output(path)`` for a file, ``check_output(path, directory=True)`` for a
folder: raises :class:`OutputError` (one line naming the path) when the path
is of the wrong kind or its nearest existing folder is not writable. Every
stage uses it, so it lives below them.
"""

from __future__ import annotations

import os
from pathlib import Path


class OutputError(ValueError):
    """An output path that cannot be written."""


def check_output(path: Path | str | None, directory: bool = False, option: str = "--out") -> None:
    """Raise OutputError if ``path`` cannot be written as a file (or ``directory``)."""
    if path is None:
        return
    path = Path(path)
    if path.exists():
        if directory and not path.is_dir():
            raise OutputError(f"{option} {path} exists and is not a directory")
        if not directory and path.is_dir():
            raise OutputError(f"{option} {path} is a directory, expected a file")
    parent = path if directory and path.exists() else path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{option} {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: {parent} is not writable")

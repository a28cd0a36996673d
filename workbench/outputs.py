"""Checks that an output path can be written, made before any long computation.

``check_output(path)`` for a file, ``check_output(path, directory=True)`` for a
folder: raises :class:`OutputError` (one line naming the path) when the path
is of the wrong kind or its nearest existing folder is not writable. Every
stage uses it, so it lives below them, with ``write_files_atomically`` (single
files) and ``replace_directory`` (whole folders).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from workbench.errors import WorkbenchError


class OutputError(WorkbenchError):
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


def refuse_existing(path: Path | str, option: str = "--out") -> None:
    """Raise OutputError if ``path`` exists (a folder only when it is not empty): a command
    that makes a new file or folder never replaces one."""
    path = Path(path)
    if path.exists() and not (path.is_dir() and not any(path.iterdir())):
        raise OutputError(f"{option} {path} exists; choose a new "
                          f"{'folder' if path.is_dir() else 'file'} name")


def check_new_output(path: Path | str, directory: bool = False, option: str = "--out") -> None:
    """``check_output`` and ``refuse_existing`` together: a new file or folder that can be
    written, checked before any long computation."""
    check_output(path, directory=directory, option=option)
    refuse_existing(path, option=option)


def replace_directory(out: Path | str, files: dict[Path, bytes | str], marker: str) -> None:
    """Make ``out`` hold exactly ``files`` (paths under ``out``), all at once.

    ``out`` is replaced only if it is missing, empty, or an earlier output of
    the same command (it holds ``marker``, e.g. ``report.html``); a folder of
    other files is refused with OutputError, so no user file is removed.

    The files are written into a staging folder beside ``out``, which then
    takes ``out``'s place by two renames; the old contents are removed after.
    An interruption leaves either the old folder or the new one whole (or,
    between the two renames, the old one under ``.NAME.old-*`` beside it),
    never a mixture of old and new files.
    """
    import shutil

    out = Path(out)
    if out.is_dir() and any(out.iterdir()) and not (out / marker).exists():
        raise OutputError(f"--out {out} holds other files (no {marker}); choose an empty or "
                          "new folder")
    for path in files:
        if out not in Path(path).parents:
            raise ValueError(f"{path} is not inside {out}")
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.new-"))
    try:
        for path, content in files.items():
            target = staging / Path(path).relative_to(out)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(content.encode() if isinstance(content, str) else content)
        os.chmod(staging, 0o777 & ~_umask())
        old = None
        try:
            if out.exists():
                old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
                os.rmdir(old)
                os.replace(out, old)
            os.replace(staging, out)
        except OSError as error:  # another run put its output there in the meantime
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
            raise OutputError(f"--out {out} was written by another run at the same time "
                              f"({error.strerror}); its output is kept") from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files_atomically(files: dict[Path, bytes | str]) -> None:
    """Write every file, each through a temporary file and a rename.

    All contents are prepared by the caller before this is called, so a
    failure while preparing leaves nothing behind.
    """
    for path, content in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        data = content.encode() if isinstance(content, str) else content
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.chmod(temporary, 0o666 & ~_umask())
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise

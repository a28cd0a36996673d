"""Checks that an output path can be written, made before any long computation.

``check_output(path)`` for a file, ``check_output(path, directory=True)`` for a
folder: raises :class:`OutputError` (one line naming the path) when the path
is of the wrong kind or its nearest existing folder is not writable. Every
stage uses it, so it lives below them, with ``write_files_atomically`` (single
files) and ``replace_directory`` (whole folders). Each checked output is also locked for the
checking process (:func:`claim_output`), so that a second run into the same output is refused
at once instead of one silently replacing the other's files.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

from workbench.errors import WorkbenchError, first_of


class OutputError(WorkbenchError):
    """An output path that cannot be written."""


LOCKS = Path(tempfile.gettempdir()) / "workbench-output-locks"
"""Where output locks live (never beside the user's files): one file per locked path."""
_CLAIMED: dict[Path, Path] = {}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _release_claims() -> None:
    for lock in _CLAIMED.values():
        try:
            if lock.read_text().split("\n", 1)[0] == str(os.getpid()):
                lock.unlink()
        except OSError:
            pass
    _CLAIMED.clear()


atexit.register(_release_claims)


def claim_output(path: Path | str, option: str = "--out") -> None:
    """Lock ``path`` for this process until it exits. A path another running process has
    claimed is refused (OutputError naming that process and its command line); a lock left
    by a process that no longer runs is taken over; claiming again in the same process is a
    no-op (a notebook may retry)."""
    path = Path(path).resolve()
    if path in _CLAIMED:
        return
    LOCKS.mkdir(exist_ok=True)
    lock = LOCKS / (hashlib.sha1(str(path).encode()).hexdigest() + ".lock")
    stamp = f"{os.getpid()}\n{' '.join(sys.argv)}\n{path}\n"
    for _ in range(2):
        try:
            descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid, command = (lock.read_text().split("\n") + [""])[:2]
                pid = int(pid)
            except (OSError, ValueError):
                pid, command = -1, ""
            if pid == os.getpid():
                _CLAIMED[path] = lock
                return
            if pid > 0 and _alive(pid):
                raise OutputError(f"{option} {path} is being written by another run (process "
                                  f"{pid}: {command}); wait for it or choose another name") from None
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(descriptor, "w") as handle:
            handle.write(stamp)
        _CLAIMED[path] = lock
        return
    raise OutputError(f"{option} {path}: another run took its lock at the same moment")


def check_output(path: Path | str | None, directory: bool = False, option: str = "--out",
                 claim: bool = True) -> None:
    """Raise OutputError if ``path`` cannot be written as a file (or ``directory``). With
    ``claim`` (the default) this process also takes the path's lock, refused if another
    running process holds it (:func:`claim_output`); a check made on behalf of other processes
    (a sweep validating the runs its workers will write) passes ``claim=False``."""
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
    if claim:
        claim_output(path, option)


def refuse_existing(path: Path | str, option: str = "--out") -> None:
    """Raise OutputError if ``path`` exists (a folder only when it is not empty): a command
    that makes a new file or folder never replaces one."""
    path = Path(path)
    if path.exists() and not (path.is_dir() and not any(path.iterdir())):
        raise OutputError(f"{option} {path} exists; choose a new "
                          f"{'folder' if path.is_dir() else 'file'} name")


def check_new_output(path: Path | str | None, directory: bool = False, option: str = "--out",
                     force: bool = False) -> None:
    """``check_output`` and ``refuse_existing`` together: a new file or folder that can be
    written, checked before any long computation; with ``force`` an existing one may be
    replaced (the user said so). None (the output not asked for) passes."""
    if path is None:
        return
    check_output(path, directory=directory, option=option)
    if not force:
        refuse_existing(path, option=option)


FORCE_HELP = ("replace existing outputs: a file this command would write (an --out-file ...) that "
              "exists; in an --out folder holding files this command did not write, only the "
              "command's own earlier files (the others are kept)")
"""The help text of every command's ``--force`` (see :func:`replace_directory`)."""
MANIFEST = ".workbench-outputs"
"""The list of files a command wrote into its output folder (one relative path a line)."""


def _files_under(folder: Path) -> set[str]:
    return {str(path.relative_to(folder)) for path in folder.rglob("*")
            if path.is_file() or path.is_symlink()} - {MANIFEST}


def _own_files(out: Path, marker: str) -> set[str]:
    """The files of ``out`` that an earlier run of the same command wrote: those its manifest
    lists; for a folder written before manifests, none but the marker (so nothing else of it
    is taken for the command's)."""
    manifest = out / MANIFEST
    if manifest.is_file():
        return set(manifest.read_text().splitlines())
    return {marker} if (out / marker).exists() else set()


def replace_directory(out: Path | str, files: dict[Path, bytes | str], marker: str,
                      force: bool = False) -> None:
    """Make ``out`` hold ``files`` (paths under ``out``), all at once, never deleting a file
    the command did not write.

    ``out`` may be missing, empty, or an earlier output of the same command (its
    ``.workbench-outputs`` manifest lists what that run wrote). A folder holding any other file
    (the user's notes, another command's output) is refused with OutputError naming a few of
    them, unless ``force``: then those files are kept as they are and only the command's own
    earlier files are replaced.

    The files are written into a staging folder beside ``out`` (with the kept files copied
    there), which then takes ``out``'s place by two renames; the old contents are removed
    after. An interruption leaves either the old folder or the new one whole (or, between the
    two renames, the old one under ``.NAME.old-*`` beside it), never a mixture.
    """
    out = Path(out)
    for path in files:
        if out not in Path(path).parents:
            raise WorkbenchError(f"{path} is not inside {out}")
    foreign = sorted(_files_under(out) - _own_files(out, marker)) if out.is_dir() else []
    if foreign and not force:
        raise OutputError(f"--out {out} holds files this command did not write "
                          f"({first_of(foreign, 3)}); "
                          "choose an empty or new folder, or give --force to replace only the "
                          "command's own files and keep these")
    written = {str(Path(path).relative_to(out)) for path in files}
    kept = [name for name in foreign if name not in written]
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.new-"))
    try:
        _stage(staging, out, files, kept, written)
        old = _swap_in(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _stage(staging: Path, out: Path, files: dict[Path, bytes | str], kept: list[str],
           written: set[str]) -> None:
    """Fill ``staging`` with the user's ``kept`` files from ``out``, ``files`` and a manifest."""
    for name in kept:  # the user's files, as they were
        (staging / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(out / name, staging / name, follow_symlinks=False)
    for path, content in files.items():
        target = staging / Path(path).relative_to(out)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(content.encode() if isinstance(content, str) else content)
    (staging / MANIFEST).write_text("".join(f"{name}\n" for name in sorted(written)))
    os.chmod(staging, 0o777 & ~_umask())


def _swap_in(staging: Path, out: Path) -> Path | None:
    """Rename ``out`` aside and ``staging`` to ``out``; the old folder's new name (or None).

    If ``staging`` cannot take the place (another run wrote ``out`` in between), the old
    folder goes back where it was when that place is still free, else it is dropped."""
    old = None
    try:
        if out.exists():
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
            os.rmdir(old)
            os.replace(out, old)
        os.replace(staging, out)
    except OSError as error:
        if old is not None and old.exists():
            if out.exists():  # another run put its output there in the meantime
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(old, out)
        raise OutputError(f"--out {out} was written by another run at the same time "
                          f"({error.strerror}); its output is kept") from None
    return old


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

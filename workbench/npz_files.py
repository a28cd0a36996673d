"""Reading ``.npz`` files (clips, excitations, rollout records): whatever goes wrong reading
one — truncation, damaged bytes, a single ``.npy`` array, a missing array — is the file's, and
is a one-line ``WorkbenchError`` naming it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.errors import WorkbenchError, said


def read_npz(path: Path | str, keys=(), what: str = "an .npz file",
             error: type[WorkbenchError] = WorkbenchError) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``path`` (``keys``: the arrays it must hold; ``what``:
    what the file should be, for the message; ``error``: the WorkbenchError raised)."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: file not found")
    try:
        loaded = np.load(path, allow_pickle=False)
    except Exception as failure:  # numpy and zipfile raise many kinds on damaged bytes
        raise error(f"{path}: not a readable .npz file ({said(failure)})") from None
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise error(f"{path}: a single array (.npy), expected {what}")
    try:
        with loaded as data:
            arrays = {name: np.asarray(data[name]) for name in data.files}
    except Exception as failure:  # a damaged member: truncated, bad CRC, bad header
        raise error(f"{path}: truncated or damaged .npz ({said(failure)})") from None
    missing = [key for key in keys if key not in arrays]
    if missing:
        raise error(f"{path}: not {what}: no {', '.join(missing)} array")
    return arrays

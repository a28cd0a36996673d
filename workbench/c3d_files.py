"""Reading C3D files with ezc3d in a child process: ezc3d is C++ and a damaged file can crash it
(a segmentation fault ends the whole interpreter, which no ``except`` catches), so the file is
parsed in a separate Python process and only its numbers come back. Whatever goes wrong — the
reader failing or crashing, a missing parameter — is the file's, a one-line ``WorkbenchError``
naming it.

:func:`read_c3d_contents` returns plain arrays and strings: the POINT labels, units, rate,
FRAMES parameter, positions (frames, points, 3) in the file's unit and residuals (frames,
points); the ANALOG labels, rate and samples (channels, samples); and the EVENT labels,
contexts and times (s).
"""

from __future__ import annotations

import io
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np

from workbench.errors import WorkbenchError, said

CHILD_TIMEOUT_S = 120.0
"""How long the child may take to parse one file (a 100 MB C3D takes seconds)."""

MIN_MEMORY_BYTES = 4 * 2**30
"""The child's address space at least (Python, NumPy and ezc3d need under 1 GiB for a small
file): a damaged header that claims millions of frames makes ezc3d allocate until the machine
swaps or the kernel ends it, so the child gets this or ``MEMORY_PER_FILE_BYTE`` times the file's
size, whichever is larger, and a larger claim fails at once."""

MEMORY_PER_FILE_BYTE = 64
"""The child's address space per byte of the file (ezc3d keeps each sample as a C++ object)."""


def read_c3d_contents(path: Path | str) -> dict[str, np.ndarray]:
    """The contents of the C3D file ``path`` (module docstring), parsed in a child process."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        limit = max(MIN_MEMORY_BYTES, MEMORY_PER_FILE_BYTE * path.stat().st_size)
        done = subprocess.run([sys.executable, "-m", "workbench.c3d_files", str(path), str(limit)],
                              capture_output=True, timeout=CHILD_TIMEOUT_S,
                              env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    except subprocess.TimeoutExpired:
        raise WorkbenchError(f"{path}: not a readable C3D file (the reader took over "
                             f"{CHILD_TIMEOUT_S:.0f} s)") from None
    if done.returncode:
        why = done.stderr.decode(errors="replace").strip().splitlines()
        reason = why[-1] if done.returncode > 0 and why else \
            f"the C3D reader crashed on it (signal {-done.returncode})"
        raise WorkbenchError(f"{path}: not a readable C3D file ({' '.join(reason.split())[:160]})")
    try:
        loaded = np.load(io.BytesIO(done.stdout), allow_pickle=False)
        return {name: loaded[name] for name in loaded.files}
    except Exception as failure:  # noqa: BLE001 - the child's output, not the user's file
        raise WorkbenchError(f"{path}: not a readable C3D file ({said(failure)})") from None


def _strings(values) -> np.ndarray:
    return np.array([str(v).strip() for v in values], dtype=str)


def _contents(path: str) -> dict[str, np.ndarray]:
    """What the child reads (module docstring)."""
    import ezc3d

    c3d = ezc3d.c3d(path)
    parameters, data = c3d["parameters"], c3d["data"]
    point = parameters["POINT"]
    analog = parameters.get("ANALOG", {})
    events = parameters.get("EVENT", {})
    frames = point["FRAMES"]["value"] if "FRAMES" in point else []
    times = np.asarray(events["TIMES"]["value"], float) if "TIMES" in events else np.zeros((2, 0))
    return {"point_labels": _strings(point["LABELS"]["value"]),
            "point_units": _strings(point["UNITS"]["value"] if "UNITS" in point else ["mm"]),
            "point_rate": np.asarray(point["RATE"]["value"], float)[:1],
            "point_frames": np.asarray(frames, float)[:1],
            "positions": np.asarray(data["points"][:3], float).transpose(2, 1, 0),
            "residuals": np.asarray(data["meta_points"]["residuals"][0], float).T,
            "analog_labels": _strings(analog["LABELS"]["value"] if "LABELS" in analog else []),
            "analog_rate": np.array([float(c3d["header"]["analogs"]["frame_rate"])]),
            "analogs": np.asarray(data["analogs"], float)[0] if np.size(data["analogs"]) else
            np.zeros((0, 0)),
            "event_labels": _strings(events["LABELS"]["value"] if "LABELS" in events else []),
            "event_contexts": _strings(events["CONTEXTS"]["value"] if "CONTEXTS" in events else []),
            "event_times_s": times[0] * 60.0 + times[1] if times.size else np.zeros(0)}


def _child(path: str, memory_bytes: int) -> int:
    try:
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    except (ValueError, OSError):
        pass  # no such limit on this platform: the timeout still ends the child
    try:
        contents = _contents(path)
    except Exception as failure:  # noqa: BLE001 - reported to the parent in one line
        out_of_memory = isinstance(failure, MemoryError) or "bad_alloc" in str(failure)
        print(f"its header asks for more than {memory_bytes / 2**30:.1f} GiB of memory"
              if out_of_memory else said(failure), file=sys.stderr)
        return 1
    buffer = io.BytesIO()
    np.savez(buffer, **contents)
    sys.stdout.buffer.write(buffer.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1], int(sys.argv[2])))

"""Feedforward tracking actions: the policy's output as a residual around static optimisation's
excitations of the clip being tracked.

With ``action_space="feedforward"`` the tracking task reads a static-optimisation file of its
clip (``ostrich-static-opt --clip NAME --out-file FILE``: ``excitations`` per clip frame and
``actuator_names``) and gives muscle i at clip frame f the excitation

    e_i = clip(u_i(f + 1) + span * a_i, 0, 1),       a_i in [-1, 1] the action,

u(f + 1) the solution's excitation for the frame the step ends at (the frame the step's
reward is scored against), so action 0 plays the solution open-loop and the policy learns the
correction. The default span, 0.5, gives the same excitation change per unit action as the
default ``affine`` mapping (e = (a + 1) / 2), so exploration noise moves the muscles as much as
it does there. Muscles are matched by name, so a solution of the full bird serves the ``legs``
variant too (its 68 leg muscles); the file must have one row per clip frame.

A run trained with a feedforward keeps its own copy of the excitations in its folder
(``RUN_COPY``, written by ``ostrich-train`` beside ``policy.pt``), and evaluation and rollouts of
the policy read that copy (:func:`run_feedforward`), so a policy folder that is moved, shipped
or cloned carries what its actions mean.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from workbench.errors import WorkbenchError
from workbench.npz_files import read_npz

DEFAULT_SPAN = 0.5
RUN_COPY = "feedforward.npz"
"""The name of a run's own copy of its feedforward (excitations and actuator names)."""


class Feedforward:
    """The excitations of a static-optimisation file, per clip frame, for a model's muscles."""

    def __init__(self, path: Path | str, frames: int, span: float = DEFAULT_SPAN):
        if not (isinstance(span, (int, float)) and np.isfinite(span) and span > 0):
            raise WorkbenchError(f"feedforward span must be a positive number, got {span!r}")
        self.path, self.span = Path(path), float(span)
        data = read_npz(self.path, ["excitations", "actuator_names"], "a static-optimisation file")
        self.excitations, self.names = data["excitations"], [str(n) for n in data["actuator_names"]]
        if self.excitations.ndim != 2 or self.excitations.shape != (frames, len(self.names)):
            raise WorkbenchError(f"{self.path}: excitations have shape {self.excitations.shape}; "
                                 f"the clip has {frames} frames and the file "
                                 f"{len(self.names)} muscles: solve the clip being tracked")
        if not np.all(np.isfinite(self.excitations)):
            raise WorkbenchError(f"{self.path}: excitations hold NaN or infinite values")
        self._columns: np.ndarray | None = None

    def columns(self, muscle_names: list[str]) -> np.ndarray:
        """The file's column of each of the model's muscles (by name), computed once."""
        if self._columns is None:
            index = {name: column for column, name in enumerate(self.names)}
            missing = [name for name in muscle_names if name not in index]
            if missing:
                raise WorkbenchError(f"{self.path}: no excitations of the model's muscles "
                                     f"{', '.join(missing[:3])}" + (" ..." if len(missing) > 3 else ""))
            self._columns = np.array([index[name] for name in muscle_names], dtype=int)
        return self._columns

    def excitations_at(self, frame: int, action: np.ndarray, muscle_names: list[str]) -> np.ndarray:
        """Excitations (muscles,) in [0, 1] at clip ``frame`` for ``action`` in [-1, 1]."""
        following = min(frame + 1, len(self.excitations) - 1)
        base = self.excitations[following, self.columns(muscle_names)]
        return np.clip(base + self.span * np.clip(action, -1.0, 1.0), 0.0, 1.0)


def run_copy_bytes(path: Path | str) -> bytes:
    """The ``RUN_COPY`` of the static-optimisation file ``path``: its ``excitations`` and
    ``actuator_names`` alone, as they are (an .npz file's bytes)."""
    data = read_npz(path, ["excitations", "actuator_names"], "a static-optimisation file")
    buffer = io.BytesIO()
    np.savez_compressed(buffer, excitations=data["excitations"],
                        actuator_names=data["actuator_names"])
    return buffer.getvalue()


def run_feedforward(run_folder: Path | str, saved: str | None) -> str | None:
    """The feedforward file a policy in ``run_folder`` acts with: the run's own copy where it
    has one, else the file its config names (``saved``; runs trained before copies were kept)."""
    copy = Path(run_folder) / RUN_COPY
    return str(copy) if saved is not None and copy.is_file() else saved

"""A lab's own raw EMG: CSV of time plus channels, and gait events.

``emg.csv``: a ``time_s`` column and one column per muscle, named as in the
reference data (e.g. ``GL``, ``ILFBa``), raw EMG in any unit. ``events.csv``:
columns ``event`` (``strike`` or ``toe_off``, of the recorded leg) and
``time_s``. Each channel becomes a linear envelope, is normalised over the
strides (stance 0–50 %, swing 50–100 %) and timed at a fraction of its peak.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from workbench.c3d_files import read_c3d_contents
from workbench.emg.timing import emg_envelope, envelope_intervals
from workbench.errors import TableError, WorkbenchError
from workbench.gait import normalise, segment_strides


def load_emg_csv(path: Path | str) -> tuple[np.ndarray, pd.DataFrame]:
    """Time (s) and the raw channels of an EMG CSV; TableError on a bad file."""
    path = Path(path)
    frame = pd.read_csv(path)
    if "time_s" not in frame.columns or frame.shape[1] < 2:
        raise TableError(str(path), "needs a time_s column and at least one channel", column="time_s")
    numbers = frame.apply(pd.to_numeric, errors="coerce")
    bad = np.argwhere(~np.isfinite(numbers.to_numpy(dtype=float)))
    if len(bad):
        row, column = bad[0]
        raise TableError(str(path), f"{str(frame.iat[row, column])!r} is empty or not a finite "
                         "number",
                         line=int(row) + 2, column=str(frame.columns[column]))
    time = numbers["time_s"].to_numpy()
    backwards = np.flatnonzero(np.diff(time) <= 0)
    if backwards.size:
        raise TableError(str(path), "time_s must increase from row to row",
                         line=int(backwards[0]) + 3, column="time_s")
    return time, numbers.drop(columns="time_s")


def load_events_csv(path: Path | str) -> tuple[np.ndarray, np.ndarray]:
    """Foot strikes and toe-offs (s) of the recorded leg."""
    path = Path(path)
    frame = pd.read_csv(path)
    if not {"event", "time_s"} <= set(frame.columns):
        raise TableError(str(path), "needs columns event and time_s")
    unknown = set(frame.event) - {"strike", "toe_off"}
    if unknown:
        raise TableError(str(path), f"unknown event(s) {sorted(unknown)}; use strike or toe_off",
                         column="event")
    times = lambda kind: np.sort(frame.loc[frame.event == kind, "time_s"].to_numpy(float))
    return times("strike"), times("toe_off")


def emg_timing(time: np.ndarray, channels: pd.DataFrame, strikes: np.ndarray, toe_offs: np.ndarray,
               source: str, fraction: float = 0.2) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Timing rows (muscle, source, burst, onset_pct, offset_pct) and mean normalised
    envelopes (cycle % index, one column per channel) of raw EMG channels."""
    rate = 1.0 / float(np.median(np.diff(time)))
    envelopes = np.stack([emg_envelope(channels[c].to_numpy(float), rate) for c in channels], axis=1)
    strides = segment_strides(strikes, toe_offs)
    cycle, normalised = normalise(time, envelopes, strides)
    mean = pd.DataFrame(normalised.mean(axis=0), index=cycle, columns=list(channels))
    rows = []
    for muscle in mean:
        for burst, (onset, offset) in enumerate(envelope_intervals(cycle, mean[muscle], fraction), 1):
            rows.append({"muscle": muscle, "source": source, "burst": burst,
                         "onset_pct": onset, "offset_pct": offset})
    return pd.DataFrame(rows, columns=["muscle", "source", "burst", "onset_pct", "offset_pct"]), mean


def load_emg_c3d(path: Path | str, side: str = "Right") -> tuple[np.ndarray, pd.DataFrame,
                                                                 np.ndarray, np.ndarray]:
    """Raw analog channels (named by their C3D labels) and the ``side`` foot's
    ``Foot Strike`` / ``Foot Off`` events of a C3D file (read with ezc3d in a child process,
    ``workbench.c3d_files``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        contents = read_c3d_contents(path)
    except WorkbenchError as error:
        raise TableError(str(path), str(error).removeprefix(f"{path}: ")) from None
    rate = float(contents["analog_rate"][0])
    analogs = contents["analogs"]  # channels x samples
    labels = list(contents["analog_labels"])
    if not (np.isfinite(rate) and rate > 0) or not analogs.size or len(labels) != len(analogs):
        raise TableError(str(path), "has no analog (EMG) channels")
    time = np.arange(analogs.shape[1]) / rate
    if not len(contents["event_labels"]):
        raise TableError(str(path), "has no gait events (Foot Strike / Foot Off)")
    moments = contents["event_times_s"]
    kinds, sides = list(contents["event_labels"]), list(contents["event_contexts"])
    pick = lambda label: np.sort([t for t, k, s in zip(moments, kinds, sides)
                                  if k == label and s == side])
    return time, pd.DataFrame(analogs.T, columns=labels), pick("Foot Strike"), pick("Foot Off")

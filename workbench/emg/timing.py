"""Muscle on/off timing over a normalised gait cycle, and its comparison metrics.

The cycle is periodic, 0–100 % (0 = foot strike). An interval ``(onset,
offset)`` with ``offset < onset`` wraps through 100 % → 0 %.

- :func:`on_intervals`: on/off timing of an excitation by hysteresis: on
  above ``on`` (0.1), off below ``off`` (0.05), Rankin et al.'s thresholds.
- :func:`emg_envelope`: raw EMG to a linear envelope (band-pass,
  rectification, low-pass), whose threshold is a fraction of its peak.
- :func:`circular_difference`, :func:`timing_errors`, :func:`jaccard`,
  :func:`best_shift_correlation`: onset/offset errors (% of cycle), overlap of
  on-intervals, Pearson r at the best circular time shift.
"""

from __future__ import annotations

import numpy as np

from workbench.errors import WorkbenchError

PERIOD = 100.0


def on_intervals(cycle_pct: np.ndarray, signal: np.ndarray, on: float = 0.1,
                 off: float = 0.05) -> list[tuple[float, float]]:
    """On-intervals (% of cycle) of ``signal`` sampled at ``cycle_pct`` over one cycle.

    Hysteresis: a burst starts where the signal rises above ``on`` and lasts
    until it falls below ``off``. The cycle is treated as periodic, so a burst
    running through 100 % comes back as one wrapping interval.
    """
    signal, cycle_pct = np.asarray(signal, dtype=float), np.asarray(cycle_pct, dtype=float)
    if not 0 < off <= on:
        raise WorkbenchError(f"thresholds must satisfy 0 < off <= on, got on={on}, off={off}")
    state = _state_at_start(signal, on, off)
    intervals, start = [], cycle_pct[0] if state else None
    for x, value in zip(cycle_pct, signal):
        if not state and value > on:
            state, start = True, x
        elif state and value < off:
            intervals.append((start, x))
            state = False
    if state:  # still on at the end: joins the burst that was on at the start
        if intervals and intervals[0][0] == cycle_pct[0]:
            intervals[0] = (start, intervals[0][1])
        else:
            intervals.append((start, cycle_pct[-1]))
    return intervals


def _state_at_start(signal: np.ndarray, on: float, off: float) -> bool:
    """Whether the (periodic) signal is on at the cycle's start: the last crossing decides."""
    state = False
    for value in np.concatenate([signal, signal]):
        if not state and value > on:
            state = True
        elif state and value < off:
            state = False
    return state


def intervals_mask(intervals, bins: int = 1000) -> np.ndarray:
    """Boolean mask over ``bins`` equal parts of the cycle, True inside any interval."""
    centres = (np.arange(bins) + 0.5) * PERIOD / bins
    mask = np.zeros(bins, dtype=bool)
    for onset, offset in intervals:
        if offset >= onset:
            mask |= (centres >= onset) & (centres <= offset)
        else:
            mask |= (centres >= onset) | (centres <= offset)
    return mask


def jaccard(first, second, bins: int = 1000) -> float:
    """Overlap of two sets of on-intervals: |A ∩ B| / |A ∪ B| (1 when both are empty)."""
    a, b = intervals_mask(first, bins), intervals_mask(second, bins)
    union = np.logical_or(a, b).sum()
    return 1.0 if union == 0 else float(np.logical_and(a, b).sum() / union)


def circular_difference(a: float, b: float, period: float = PERIOD) -> float:
    """Signed shortest difference a - b on a circle of ``period`` (in [-period/2, period/2))."""
    return float((a - b + period / 2) % period - period / 2)


def timing_errors(predicted, reference) -> list[dict]:
    """For each reference burst, the predicted burst whose onset is closest, and the
    circular onset and offset errors (predicted - reference, % of cycle).

    A reference burst without any predicted burst gets NaN errors.
    """
    rows = []
    for number, (onset, offset) in enumerate(reference, start=1):
        if not predicted:
            rows.append({"burst": number, "onset_error_pct": np.nan, "offset_error_pct": np.nan})
            continue
        match = min(predicted, key=lambda p: abs(circular_difference(p[0], onset)))
        rows.append({"burst": number, "onset_error_pct": circular_difference(match[0], onset),
                     "offset_error_pct": circular_difference(match[1], offset)})
    return rows


def best_shift_correlation(first: np.ndarray, second: np.ndarray) -> tuple[float, float]:
    """Pearson r of two envelopes on the same cycle grid at the best circular shift.

    Returns (r, shift in % of cycle by which ``second`` is moved later to best match).
    """
    a = np.asarray(first, dtype=float) - np.mean(first)
    b = np.asarray(second, dtype=float) - np.mean(second)
    norm = np.linalg.norm(a) * np.linalg.norm(b)
    if norm == 0:
        return float("nan"), 0.0
    correlations = [np.dot(a, np.roll(b, shift)) / norm for shift in range(len(b))]
    best = int(np.argmax(correlations))
    shift = best if best <= len(b) // 2 else best - len(b)
    return float(correlations[best]), shift * PERIOD / len(b)


def emg_envelope(raw: np.ndarray, rate_hz: float, band_hz: tuple[float, float] = (20.0, 450.0),
                 lowpass_hz: float = 6.0) -> np.ndarray:
    """Linear envelope of raw EMG: zero-phase band-pass, full-wave rectification,
    zero-phase low-pass (4th-order Butterworth filters). Same length as ``raw``."""
    from scipy.signal import butter, sosfiltfilt

    nyquist = rate_hz / 2
    high = min(band_hz[1], 0.95 * nyquist)
    band = butter(4, [band_hz[0] / nyquist, high / nyquist], btype="band", output="sos")
    low = butter(4, lowpass_hz / nyquist, btype="low", output="sos")
    return sosfiltfilt(low, np.abs(sosfiltfilt(band, np.asarray(raw, dtype=float))))


def envelope_intervals(cycle_pct, envelope, fraction: float = 0.2) -> list[tuple[float, float]]:
    """On-intervals of an EMG envelope: on above ``fraction`` of its peak, off below
    half of that."""
    peak = float(np.max(envelope))
    if peak <= 0:
        return []
    return on_intervals(cycle_pct, np.asarray(envelope) / peak, fraction, fraction / 2)

"""Gait events, strides and stance/swing phase normalisation.

Times in seconds; cycles in per cent (0 = foot strike). Foot contact comes
from vertical foot force (rollouts) or from foot kinematics (clips: the foot
low and slow). Stance and swing are resampled separately, onto 0–50 % and
50–100 % as in the reference data, or onto the observed duty factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.errors import WorkbenchError


@dataclass
class Strides:
    """Strides of one foot: each runs from a strike to the next, with its toe-off."""

    strikes: np.ndarray
    toe_offs: np.ndarray
    ends: np.ndarray
    dropped: list[tuple[float, float]]
    """Strides (start, end) dropped for lasting beyond ±2 sd of the mean."""

    @property
    def duty_factor(self) -> float:
        """Mean fraction of the stride in stance."""
        return float(np.mean((self.toe_offs - self.strikes) / (self.ends - self.strikes)))


def contact_events(time: np.ndarray, contact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Foot strikes (contact begins) and toe-offs (contact ends), s."""
    contact = np.asarray(contact, dtype=bool)
    change = np.diff(contact.astype(int))
    return np.asarray(time)[1:][change == 1], np.asarray(time)[1:][change == -1]


FLOOR_PERCENTILE = 5.0
"""A clip's floor: this percentile over its frames of the lowest contact point's height."""


def clip_floor(lowest_m: np.ndarray) -> float:
    """A clip's floor height (m) from its frames' lowest contact-point heights (m): their
    ``FLOOR_PERCENTILE``-th percentile, so that a few frames sunk by marker error do not set it."""
    return float(np.percentile(lowest_m, FLOOR_PERCENTILE))


def contact_from_force(force_z: np.ndarray, threshold_n: float = 20.0) -> np.ndarray:
    """Contact where the vertical foot force exceeds ``threshold_n`` (N)."""
    return np.asarray(force_z) > threshold_n


def contact_from_kinematics(height_m: np.ndarray, speed_m_s: np.ndarray, max_height_m: float = 0.05,
                            max_speed_m_s: float = 0.5) -> np.ndarray:
    """Contact where the foot is lower than ``max_height_m`` and slower than ``max_speed_m_s``."""
    return (np.asarray(height_m) < max_height_m) & (np.asarray(speed_m_s) < max_speed_m_s)


def otsu_threshold(values: np.ndarray, bins: int = 64) -> float:
    """The value that splits ``values`` into two groups of least within-group variance
    (Otsu 1979): for a foot's height or speed over a clip, between stance and swing."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if values.size < 2 or np.ptp(values) == 0:
        return float(values.max()) if values.size else float("nan")
    counts, edges = np.histogram(values, bins)
    centres = (edges[:-1] + edges[1:]) / 2
    weight = np.cumsum(counts)
    mean = np.cumsum(counts * centres)
    total, total_mean = weight[-1], mean[-1]
    low, high = weight[:-1], total - weight[:-1]
    between = (total_mean * low / total - mean[:-1]) ** 2 / np.maximum(low * high, 1)
    return float(edges[1:][int(np.argmax(between))])


def stance_thresholds(height_m: np.ndarray, speed_m_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per foot (columns of ``height_m``/``speed_m_s``, frames x feet), the height and speed
    below which it is in stance, from its own trajectory in this clip: Otsu's split of each
    distribution (stance: low and slow; swing: high and fast). No constant tuned on a clip."""
    heights = np.array([otsu_threshold(column) for column in np.asarray(height_m).T])
    speeds = np.array([otsu_threshold(column) for column in np.asarray(speed_m_s).T])
    return heights, speeds


class NoStrideError(WorkbenchError):
    """A recording without one complete stride (strike, toe-off, next strike)."""


MIN_STRIDE_S = 0.25
"""Shortest plausible stride, s: a running ostrich strides at about 0.7–0.9 s and even guinea
fowl, the smallest bird of the reference EMG, take over 0.3 s; shorter "strides" are contact
flicker (a foot bouncing or dragging)."""


def segment_strides(strikes: np.ndarray, toe_offs: np.ndarray, max_sd: float = 2.0,
                    min_duration_s: float = MIN_STRIDE_S) -> Strides:
    """Strides between consecutive strikes that contain a toe-off and last at least
    ``min_duration_s``; those lasting beyond ``max_sd`` standard deviations of the mean
    duration are dropped. NoStrideError when no plausible stride remains."""
    starts, offs, ends = [], [], []
    for start, end in zip(strikes[:-1], strikes[1:]):
        inside = toe_offs[(toe_offs > start) & (toe_offs < end)]
        if inside.size and end - start >= min_duration_s:
            starts.append(start)
            offs.append(inside[0])
            ends.append(end)
    starts, offs, ends = map(np.array, (starts, offs, ends))
    if not starts.size:
        raise NoStrideError(f"no complete stride (strike, toe-off, next strike) of at least "
                            f"{min_duration_s} s was detected")
    durations = ends - starts
    keep = np.abs(durations - durations.mean()) <= max_sd * durations.std() if durations.size > 2 \
        else np.ones(durations.size, dtype=bool)
    dropped = [(float(a), float(b)) for a, b in zip(starts[~keep], ends[~keep])]
    return Strides(starts[keep], offs[keep], ends[keep], dropped)


def normalise(time: np.ndarray, values: np.ndarray, strides: Strides, stance_pct: float | None = 50.0,
              points: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """Each stride of ``values`` (n, ...) resampled onto a common cycle.

    Stance (strike to toe-off) maps onto 0–``stance_pct`` %, swing onto the
    rest; ``stance_pct=None`` uses the observed duty factor. Returns the cycle
    grid (points,) and the strides (strides, points, ...).
    """
    split = 100.0 * strides.duty_factor if stance_pct is None else stance_pct
    cycle = np.linspace(0.0, 100.0, points)
    time, values = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    flat = values.reshape(len(time), -1)
    out = []
    for start, off, end in zip(strides.strikes, strides.toe_offs, strides.ends):
        stance = cycle <= split
        moments = np.where(stance, start + cycle / split * (off - start),
                           off + (cycle - split) / (100.0 - split) * (end - off))
        out.append(np.stack([np.interp(moments, time, column) for column in flat.T], axis=1))
    return cycle, np.array(out).reshape((len(out), points) + values.shape[1:])

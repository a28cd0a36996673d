"""The clip's smoothed positions and their derivatives, as static optimisation uses them."""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

SMOOTHING_WINDOW = 9
"""Frames of the Savitzky–Golay window that smooths and differentiates a clip (0.225 s at 40 Hz)."""


def interior_frames(frames: int, window: int = SMOOTHING_WINDOW) -> np.ndarray:
    """(frames,) True where the smoothing window lies wholly inside the clip. In the first and
    last ``window // 2`` frames the derivatives come from a polynomial fitted off-centre (an
    extrapolation), so their accelerations, and the residuals they imply, are less reliable."""
    inside = np.zeros(frames, dtype=bool)
    inside[window // 2:frames - window // 2] = True
    return inside


SMOOTHING_ORDER = 3
"""Degree of the Savitzky–Golay polynomial."""


def _savgol(values: np.ndarray, timestep: float, deriv: int, window: int, order: int):
    """Savitzky–Golay along the first axis, as every smoothed quantity here is computed."""
    return savgol_filter(values, window, order, deriv=deriv, delta=timestep, axis=0,
                         mode="interp")


def derivative_operator(frames: int, timestep: float, deriv: int,
                        window: int = SMOOTHING_WINDOW, order: int = SMOOTHING_ORDER) -> np.ndarray:
    """(frames, frames) the linear map from a coordinate's positions over the clip to its
    smoothed ``deriv``-th derivative as :func:`smoothed_derivatives` computes it (1/s^deriv)."""
    return _savgol(np.eye(frames), timestep, deriv, window, order)


def smoothed_derivatives(qpos: np.ndarray, timestep: float, window: int = SMOOTHING_WINDOW,
                         order: int = SMOOTHING_ORDER) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed positions, velocities and accelerations (Savitzky–Golay)."""
    return tuple(_savgol(qpos, timestep, deriv, window, order) for deriv in (0, 1, 2))

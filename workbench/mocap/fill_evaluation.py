"""Train the BLSTM gap filler on the project's clips and evaluate it on held-out ones
against linear and cubic-spline interpolation.

Markers of every clip by forward kinematics (the 14-marker set); ``held_out`` clips
(chosen by ``seed``) are kept out of training; on each of them ``missing_fraction``
of the samples is hidden in runs shaped like real occlusions; the error (m) of each
method on every hidden sample is tabulated with its marker and the length of its gap.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from workbench.figures import png_bytes
from workbench.mocap.fill import FillConfig, FillerEnsemble, GapFiller
from workbench.mocap.markers import fill_gaps, marker_positions, occlusion_mask

METHODS = ("blstm", "linear", "cubic")
GAP_BINS = (0, 1, 2, 4, 8, 16, 10_000)


@dataclass
class FillEvaluation:
    held_out: int = 7
    missing_fraction: float = 0.2
    mean_gap_frames: float = 4.0
    seed: int = 0
    """Seed of the held-out choice and the evaluation's masks."""
    fill: FillConfig = field(default_factory=FillConfig)
    """The networks' settings; network k of an ensemble is seeded with ``fill.seed + k``."""
    networks: int = 1
    """Networks to train; filling averages the ensemble's predictions."""


def gap_lengths(mask: np.ndarray) -> np.ndarray:
    """For each hidden sample of ``mask`` (frames, markers), the length of its run of hidden
    frames (0 where not hidden)."""
    lengths = np.zeros(mask.shape, dtype=int)
    for marker in range(mask.shape[1]):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], mask[:, marker].astype(int), [0]])))
        for start, stop in zip(edges[::2], edges[1::2]):
            lengths[start:stop, marker] = stop - start
    return lengths


def _errors_on(name, truth, mask, filler, markers) -> list[dict]:
    observed = truth.copy()
    observed[mask] = np.nan
    gaps = gap_lengths(mask)
    rows = []
    for method in METHODS:
        filled = filler.fill(observed) if method == "blstm" else fill_gaps(observed, method)
        error = np.linalg.norm(filled - truth, axis=-1)
        rows += [{"clip": name, "method": method, "marker": markers.name[m],
                  "gap_frames": int(gaps[f, m]), "error_m": float(error[f, m])}
                 for f, m in zip(*np.nonzero(mask))]
    return rows


def held_out_clips(names, config: FillEvaluation) -> list[str]:
    """The clips ``evaluate_filler`` keeps out of training (chosen by ``config.seed``)."""
    names = sorted(names)
    rng = np.random.default_rng(config.seed)
    return sorted(rng.choice(names, min(config.held_out, len(names) - 1), replace=False))


def evaluate_filler(model, markers: pd.DataFrame, clips: dict[str, object],
                    config: FillEvaluation | None = None, progress=None, members=(),
                    starts=()):
    """Train ``config.networks`` networks on ``clips`` (name → Clip) less the held-out ones,
    joining ``members`` (networks trained before on the same split); new network k starts
    from ``starts[k]``'s weights where given (trained on the same split). Returns (filler or
    ensemble, errors table with clip, method, marker, gap_frames, error_m)."""
    config = FillEvaluation() if config is None else config
    names = sorted(clips)
    test = held_out_clips(names, config)
    tracks = {n: marker_positions(model, clips[n].qpos, markers) for n in names}
    networks = list(members)
    for _ in range(config.networks):
        settings = dataclasses.replace(config.fill, seed=config.fill.seed + len(networks))
        network = GapFiller(len(markers), settings, tuple(markers.name))
        if len(networks) - len(members) < len(starts):
            network.continue_from(starts[len(networks) - len(members)])
        networks.append(network.train([tracks[n] for n in names if n not in test], progress))
    filler = networks[0] if len(networks) == 1 else FillerEnsemble(networks)
    rows = []
    for index, name in enumerate(test):
        mask = occlusion_mask(len(tracks[name]), len(markers), config.missing_fraction,
                              np.random.default_rng(config.seed + 100 + index),
                              config.mean_gap_frames)
        rows += _errors_on(name, tracks[name], mask, filler, markers)
    return filler, pd.DataFrame(rows)


def _rms(errors: pd.Series) -> float:
    return float(np.sqrt((errors ** 2).mean()))


def summaries(errors: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """RMS error (m) per marker and method, and per gap length (binned) and method."""
    by_marker = errors.groupby(["marker", "method"]).error_m.apply(_rms).unstack()
    labels = [f"{a + 1}-{b}" if b > a + 1 else f"{b}" for a, b in zip(GAP_BINS[:-2],
                                                                       GAP_BINS[1:-1])]
    bins = pd.cut(errors.gap_frames, GAP_BINS, labels=labels + [f"{GAP_BINS[-2] + 1}+"])
    by_gap = errors.groupby([bins, "method"], observed=True).error_m.apply(_rms).unstack()
    by_gap.index.name = "gap_frames"
    return by_marker[list(METHODS)], by_gap[list(METHODS)]


def figure_png(errors: pd.DataFrame) -> bytes:
    """Bars of RMS error per marker and per gap length, one colour per method (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_marker, by_gap = summaries(errors)
    figure, axes = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [2, 1]})
    for axis, table, label in ((axes[0], by_marker, "marker"),
                               (axes[1], by_gap, "gap length (frames at 40 Hz)")):
        (table * 1000).plot.bar(ax=axis, width=0.8)
        axis.set_xlabel(label)
        axis.set_ylabel("RMS error on hidden samples (mm)")
        axis.grid(axis="y", alpha=0.3)
    figure.suptitle("Marker gap filling on held-out clips")
    figure.tight_layout()
    return png_bytes(figure)

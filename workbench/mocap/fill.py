"""Marker gap filling with a bidirectional LSTM, trained like a denoising autoencoder.

Input per frame: every marker's position relative to the centroid of the frame's
observed markers (m; a missing marker's linear interpolation over time as a first
guess) and a 0/1 flag per marker saying it is missing; output: a correction added
to that guess. Training hides markers at random (each sample
with probability ``mask_probability``, 0.1 as in the paper, plus runs shaped like
real occlusions) on segments of ``segment_frames`` (100) steps of true marker
trajectories and minimises the squared error on the hidden samples. Filling puts
the network's prediction where a sample is missing and keeps observed ones.
torch is imported lazily.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class FillConfig:
    hidden: int = 128
    layers: int = 2
    segment_frames: int = 100
    mask_probability: float = 0.1
    """Probability that a marker sample is hidden during training (the paper's 0.1)."""
    occluded_fraction: float = 0.1
    """Extra samples hidden in runs (``markers.occlusion_mask``) during training."""
    steps: int = 1500
    batch: int = 16
    learning_rate: float = 2e-3
    seed: int = 0


def _centred(markers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions relative to each frame's centroid of the observed markers, and the centroid
    (missing frames' centroids interpolated)."""
    centre = np.nanmean(markers, axis=1)
    frames = np.arange(len(markers))
    for axis in range(3):
        seen = ~np.isnan(centre[:, axis])
        if seen.any() and not seen.all():
            centre[~seen, axis] = np.interp(frames[~seen], frames[seen], centre[seen, axis])
    return markers - centre[:, None], centre


def _inputs(relative: np.ndarray, missing: np.ndarray) -> np.ndarray:
    """Per frame: positions (missing ones as linearly interpolated over time, a first guess
    the network corrects) and the missing flags."""
    from workbench.mocap.markers import fill_gaps

    guess = np.nan_to_num(fill_gaps(np.where(missing[..., None], np.nan, relative), "linear"))
    return np.concatenate([guess.reshape(len(guess), -1), missing.astype(float)], axis=1)


class GapFiller:
    """A trained BLSTM over a fixed marker set (``markers`` markers)."""

    def __init__(self, markers: int, config: FillConfig = FillConfig()):
        import torch

        self.markers, self.config = markers, config
        torch.manual_seed(config.seed)
        self.lstm = torch.nn.LSTM(4 * markers, config.hidden, config.layers, batch_first=True,
                                  bidirectional=True)
        self.head = torch.nn.Linear(2 * config.hidden, 3 * markers)
        self.losses: list[float] = []

    def _forward(self, inputs):
        """The first guess (the inputs' positions) plus the network's correction."""
        out, _ = self.lstm(inputs)
        return inputs[..., :3 * self.markers] + self.head(out)

    def train(self, trajectories: list[np.ndarray], progress=None) -> "GapFiller":
        """Fit on true marker trajectories (each (frames, markers, 3), no missing samples)."""
        import torch

        from workbench.mocap.markers import occlusion_mask

        config, rng = self.config, np.random.default_rng(self.config.seed)
        tracks = [t for t in trajectories if len(t) >= 8]
        parameters = list(self.lstm.parameters()) + list(self.head.parameters())
        optimiser = torch.optim.Adam(parameters, lr=config.learning_rate)
        for _ in range(config.steps):
            batch_in, batch_out, batch_mask = [], [], []
            for _ in range(config.batch):
                track = tracks[rng.integers(len(tracks))]
                length = min(config.segment_frames, len(track))
                start = int(rng.integers(0, len(track) - length + 1))
                missing = rng.random((length, self.markers)) < config.mask_probability
                missing |= occlusion_mask(length, self.markers, config.occluded_fraction, rng)
                # relative to the centroid of what is seen, as when filling
                _, centre = _centred(np.where(missing[..., None], np.nan,
                                              track[start:start + length]))
                segment = track[start:start + length] - centre[:, None]
                pad = config.segment_frames - length
                batch_in.append(np.pad(_inputs(segment, missing), ((0, pad), (0, 0))))
                batch_out.append(np.pad(segment.reshape(length, -1), ((0, pad), (0, 0))))
                weight = np.repeat(missing, 3, axis=1).astype(float)
                batch_mask.append(np.pad(weight, ((0, pad), (0, 0))))
            inputs, targets, weights = (torch.as_tensor(np.array(b), dtype=torch.float32)
                                        for b in (batch_in, batch_out, batch_mask))
            loss = (((self._forward(inputs) - targets) ** 2) * weights).sum() / weights.sum()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            self.losses.append(float(loss.detach()))
            if progress:
                progress(1)
        return self

    def fill(self, observed: np.ndarray) -> np.ndarray:
        """``observed`` (frames, markers, 3) with NaN where missing, filled."""
        import torch

        missing = np.isnan(observed[..., 0])
        relative, centre = _centred(observed)
        with torch.no_grad():
            predicted = self._forward(torch.as_tensor(_inputs(np.nan_to_num(relative), missing)[None],
                                                      dtype=torch.float32))[0].numpy()
        predicted = predicted.reshape(len(observed), self.markers, 3) + centre[:, None]
        return np.where(missing[..., None], predicted, observed)

"""Marker gap filling with a bidirectional LSTM, trained like a denoising autoencoder.

Input per frame: every marker's position relative to the frame's centroid (over all
markers, gaps linearly interpolated, so it does not jump when one drops out), turned
about the vertical (z) so that the segment runs along +x (m; a missing marker's linear
interpolation over time as a first guess), and a 0/1 flag per marker saying it is
missing; output: a correction added to that guess. Training hides markers at random
(each sample with probability ``mask_probability``, 0.1 as in the paper, plus runs
shaped like real occlusions) on segments of ``segment_frames`` (100) steps of true
marker trajectories and minimises the squared error on the hidden samples. Filling puts
the network's prediction where a sample is missing and keeps observed ones.
torch is imported lazily.
"""

from __future__ import annotations

import dataclasses
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.errors import WorkbenchError
from workbench.mocap.markers import fill_gaps, occlusion_mask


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
    final_learning_rate: float = 0.05
    """The step size decays (cosine) to this fraction of ``learning_rate`` at the last step."""
    seed: int = 0
    heading_jitter_rad: float = 0.3
    """Training segments are turned to run along +x, then by this much at random."""
    steps_before: int = 0
    """Steps the network was trained before this training (``continue_from``); they also
    offset the seed of the segments drawn, so continued training sees new ones."""
    mirror_probability: float = 0.0
    """Share of training segments mirrored left for right (the lateral axis of the turned
    segment reversed, each ``r_`` marker swapped with its ``l_`` one): the bird's bilateral
    symmetry doubles the gaits seen. Needs the markers' names."""


def _centred(markers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions relative to each frame's centroid, and the centroid. The centroid is taken
    over every marker with its gaps linearly interpolated, so it does not jump when a marker
    drops out; markers never seen are left out."""
    guess = fill_gaps(markers, "linear")
    centre = np.nanmean(guess, axis=1)
    return markers - centre[:, None], centre


def _heading_rotation(centre: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) about the vertical (z) that turns the centroid's travel over the
    segment onto +x (identity if it moves less than 5 cm), so that the network sees every
    run in the same direction."""
    travel = centre[-1, :2] - centre[0, :2]
    if not np.isfinite(travel).all() or np.linalg.norm(travel) < 0.05:
        return np.eye(3)
    return _yaw(-np.arctan2(travel[1], travel[0]))


def _yaw(angle: float) -> np.ndarray:
    cos, sin = np.cos(angle), np.sin(angle)
    return np.array([[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]])


def mirror_order(names) -> np.ndarray:
    """Marker indices with each ``r_`` name swapped for its ``l_`` twin (and back); names
    without a twin keep their place."""
    names = list(names)
    twin = {"r_": "l_", "l_": "r_"}
    return np.array([names.index(twin[n[:2]] + n[2:])
                     if n[:2] in twin and twin[n[:2]] + n[2:] in names else k
                     for k, n in enumerate(names)])


def mirrored(segment: np.ndarray, order: np.ndarray) -> np.ndarray:
    """A turned segment (frames, markers, 3; x along the travel, z up) mirrored left for
    right: lateral coordinate reversed, twin markers swapped."""
    flipped = segment[:, order].copy()
    flipped[..., 1] *= -1.0
    return flipped


def _inputs(relative: np.ndarray, missing: np.ndarray) -> np.ndarray:
    """Per frame: positions (missing ones as linearly interpolated over time, a first guess
    the network corrects) and the missing flags."""
    guess = np.nan_to_num(fill_gaps(np.where(missing[..., None], np.nan, relative), "linear"))
    return np.concatenate([guess.reshape(len(guess), -1), missing.astype(float)], axis=1)


WEIGHTS_FILE, SETTINGS_FILE = "filler.pt", "filler.json"


def member_files(index: int) -> tuple[str, str]:
    """File names of an ensemble's network ``index``: ``filler.pt``/``filler.json`` for the
    first, ``filler_1.pt``/``filler_1.json`` and so on for the others."""
    if index == 0:
        return WEIGHTS_FILE, SETTINGS_FILE
    return f"filler_{index}.pt", f"filler_{index}.json"


class GapFiller:
    """A trained BLSTM over a fixed marker set (``markers`` markers, named ``names``)."""

    def __init__(self, markers: int, config: FillConfig | None = None,
                 names: tuple[str, ...] = ()):
        import torch

        config = FillConfig() if config is None else config
        self.markers, self.config, self.names = markers, config, tuple(names)
        torch.manual_seed(config.seed)
        self.lstm = torch.nn.LSTM(4 * markers, config.hidden, config.layers, batch_first=True,
                                  bidirectional=True)
        self.head = torch.nn.Linear(2 * config.hidden, 3 * markers)
        self.losses: list[float] = []

    def continue_from(self, trained: GapFiller) -> GapFiller:
        """Start from ``trained``'s weights (same markers and layer sizes); ``train`` then
        goes on from them, recording the steps they had (``FillConfig.steps_before``)."""
        if (trained.markers, trained.config.hidden, trained.config.layers) != (
                self.markers, self.config.hidden, self.config.layers):
            raise WorkbenchError("the network to continue has other markers or layer sizes")
        self.lstm.load_state_dict(trained.lstm.state_dict())
        self.head.load_state_dict(trained.head.state_dict())
        before = trained.config.steps_before + trained.config.steps
        self.config = dataclasses.replace(self.config, steps_before=before)
        return self

    def _forward(self, inputs):
        """The first guess (the inputs' positions) plus the network's correction."""
        out, _ = self.lstm(inputs)
        return inputs[..., :3 * self.markers] + self.head(out)

    def train(self, trajectories: list[np.ndarray], progress=None) -> GapFiller:
        """Fit on true marker trajectories (each (frames, markers, 3), no missing samples)."""
        import torch

        config = self.config
        rng = np.random.default_rng(config.seed + config.steps_before)
        tracks = [t for t in trajectories if len(t) >= 8]
        if config.mirror_probability > 0 and len(self.names) != self.markers:
            raise WorkbenchError("mirroring needs the markers' names")
        order = mirror_order(self.names) if config.mirror_probability > 0 else None
        parameters = list(self.lstm.parameters()) + list(self.head.parameters())
        optimiser = torch.optim.Adam(parameters, lr=config.learning_rate)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimiser, config.steps, eta_min=config.learning_rate * config.final_learning_rate)
        for _ in range(config.steps):
            samples = [self._training_sample(tracks[rng.integers(len(tracks))], rng, order)
                       for _ in range(config.batch)]
            inputs, targets, weights = (torch.as_tensor(np.array(b), dtype=torch.float32)
                                        for b in zip(*samples))
            loss = (((self._forward(inputs) - targets) ** 2) * weights).sum() / weights.sum()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            self.losses.append(float(loss.detach()))
            if progress:
                progress(1)
        return self

    def _training_sample(self, track: np.ndarray, rng: np.random.Generator, order
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One training segment of ``track``: the network's inputs with markers hidden at
        random, the true positions, and the loss weights (1 where hidden), zero-padded to
        ``segment_frames``; centred and turned as when filling, mirrored at random."""
        config = self.config
        length = min(config.segment_frames, len(track))
        start = int(rng.integers(0, len(track) - length + 1))
        missing = rng.random((length, self.markers)) < config.mask_probability
        missing |= occlusion_mask(length, self.markers, config.occluded_fraction, rng)
        # relative to the centroid of what is seen, as when filling
        _, centre = _centred(np.where(missing[..., None], np.nan, track[start:start + length]))
        turn = _yaw(rng.normal(0.0, config.heading_jitter_rad)) @ _heading_rotation(centre)
        segment = (track[start:start + length] - centre[:, None]) @ turn.T
        if order is not None and rng.random() < config.mirror_probability:
            segment = mirrored(segment, order)
        pad = ((0, config.segment_frames - length), (0, 0))
        weight = np.repeat(missing, 3, axis=1).astype(float)
        return (np.pad(_inputs(segment, missing), pad),
                np.pad(segment.reshape(length, -1), pad), np.pad(weight, pad))

    def fill(self, observed: np.ndarray) -> np.ndarray:
        """``observed`` (frames, markers, 3) with NaN where missing, filled."""
        import torch

        missing = np.isnan(observed[..., 0])
        relative, centre = _centred(observed)
        turn = _heading_rotation(centre)
        inputs = _inputs(np.nan_to_num(relative @ turn.T), missing)
        with torch.no_grad():
            predicted = self._forward(torch.as_tensor(inputs[None], dtype=torch.float32))[0]
        predicted = predicted.numpy().reshape(len(observed), self.markers, 3) @ turn
        predicted = predicted + centre[:, None]
        return np.where(missing[..., None], predicted, observed)

    def files(self, index: int = 0) -> dict[str, bytes]:
        """The filler as files (``member_files(index)``: the network's weights, and its config
        and marker names), for ``write_files_atomically``."""
        import torch

        buffer = io.BytesIO()
        torch.save({"lstm": self.lstm.state_dict(), "head": self.head.state_dict()}, buffer)
        settings = {"markers": self.markers, "names": list(self.names),
                    "config": dataclasses.asdict(self.config)}
        weights, settings_file = member_files(index)
        return {weights: buffer.getvalue(),
                settings_file: json.dumps(settings, indent=1).encode()}


class FillerEnsemble:
    """Networks over one marker set, each trained from its own seed; a missing sample gets
    the mean of their predictions."""

    def __init__(self, members: list[GapFiller]):
        if len({m.names for m in members}) != 1:
            raise WorkbenchError("the ensemble's networks were trained on different marker sets")
        self.members = list(members)
        self.markers, self.names = members[0].markers, members[0].names

    def fill(self, observed: np.ndarray) -> np.ndarray:
        """``observed`` (frames, markers, 3) with NaN where missing, filled."""
        return np.mean([member.fill(observed) for member in self.members], axis=0)

    def files(self) -> dict[str, bytes]:
        """Every network's files (``member_files``)."""
        return {name: content for index, member in enumerate(self.members)
                for name, content in member.files(index).items()}


def load_filler(folder) -> GapFiller | FillerEnsemble:
    """The filler written by ``files()`` into ``folder``: one network, or an ensemble where
    the folder holds ``filler_1.pt`` and so on as well."""
    folder = Path(folder)
    if not all((folder / name).is_file() for name in member_files(0)):
        raise FileNotFoundError(f"{folder}: no trained filler ({WEIGHTS_FILE} and "
                                f"{SETTINGS_FILE}); train one with ostrich-mocap train-filler")
    members, index = [], 0
    while all((folder / name).is_file() for name in member_files(index)):
        members.append(_load_member(folder, index))
        index += 1
    return members[0] if len(members) == 1 else FillerEnsemble(members)


def _load_member(folder, index: int) -> GapFiller:
    import torch

    weights, settings_file = member_files(index)
    settings = json.loads((folder / settings_file).read_text())
    filler = GapFiller(settings["markers"], FillConfig(**settings["config"]), settings["names"])
    state = torch.load(folder / weights, weights_only=True)
    filler.lstm.load_state_dict(state["lstm"])
    filler.head.load_state_dict(state["head"])
    return filler

"""Training checkpoints, written atomically, and the exported policy.

A checkpoint is a folder ``DIR/checkpoints/step-NNNNNNNNNN`` holding
``state.pt`` (networks, optimisers, normaliser, exploration noise, RNG
states, counters), the replay buffer as ``replay_*.npy`` (unless the run
was told not to keep it) and ``log.csv`` (the log up to that step). It is
written under a temporary name, flushed and renamed into place, and only
then named in ``DIR/checkpoints/latest``; older checkpoints are removed
after that. A run killed at any moment therefore leaves the previous
complete checkpoint in place.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

import pandas as pd

from workbench.errors import WorkbenchError
from workbench.outputs import write_files_atomically


class CheckpointError(WorkbenchError):
    """A missing or unreadable checkpoint (one line naming the folder)."""


def checkpoint_folder(out: Path) -> Path:
    return Path(out) / "checkpoints"


def latest_checkpoint(out: Path) -> Path | None:
    """The folder of the newest complete checkpoint of the run in ``out``, or None."""
    pointer = checkpoint_folder(out) / "latest"
    if not pointer.exists():
        return None
    folder = checkpoint_folder(out) / pointer.read_text().strip()
    if not (folder / "state.pt").is_file():
        raise CheckpointError(f"{pointer} names {folder.name}, which holds no state.pt")
    return folder


def _sync_folder(folder: Path) -> None:
    for path in folder.iterdir():
        with open(path, "rb") as stream:
            os.fsync(stream.fileno())
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def save_checkpoint(out: Path, steps: int, state: dict, log: pd.DataFrame, replay=None) -> Path:
    """Write a checkpoint at ``steps`` (see module docstring); returns its folder."""
    import torch

    root = checkpoint_folder(out)
    root.mkdir(parents=True, exist_ok=True)
    name = f"step-{steps:010d}"
    temporary = root / f".tmp-{name}"
    shutil.rmtree(temporary, ignore_errors=True)
    temporary.mkdir()
    torch.save(state, temporary / "state.pt")
    log.to_csv(temporary / "log.csv", index=False)
    if replay is not None:
        replay.save(temporary)
    _sync_folder(temporary)
    final = root / name
    shutil.rmtree(final, ignore_errors=True)
    os.replace(temporary, final)
    write_files_atomically({root / "latest": name + "\n"})
    for old in root.iterdir():
        if old.is_dir() and old.name != name:
            shutil.rmtree(old, ignore_errors=True)
    return final


def load_checkpoint(folder: Path) -> tuple[dict, pd.DataFrame]:
    """The state and log of a checkpoint folder; CheckpointError if unreadable."""
    import torch

    try:
        state = torch.load(folder / "state.pt", weights_only=False)
        text = (folder / "log.csv").read_text()  # empty before a run's first epoch
        log = pd.read_csv(folder / "log.csv") if text.strip() else pd.DataFrame()
    except Exception as error:  # a truncated or foreign file: say which
        raise CheckpointError(f"cannot read checkpoint {folder}: {error}") from error
    for key in ("agent", "steps", "epoch"):
        if key not in state:
            raise CheckpointError(f"checkpoint {folder} lacks {key!r}")
    return state, log


def policy_bytes(agent, config: dict) -> bytes:
    """The exported policy (actor with its normaliser, sizes and the run's config)."""
    import torch

    buffer = io.BytesIO()
    torch.save({"actor": agent.actor.state_dict(), "observation_size": agent.observation_size,
                "action_size": agent.action_size, "config": config}, buffer)
    return buffer.getvalue()


def lean_state(source: Path, destination: Path) -> None:
    """A checkpoint's ``state.pt`` without its target networks (about a quarter of its size),
    for committed resume points: loading it sets each target to its online network, so the
    resumed run's bootstrap targets start from the current networks instead of their
    Polyak-averaged lag. Written atomically."""
    import torch

    state = torch.load(source, weights_only=False)
    networks = state["agent"]["networks"]
    for name in [n for n in networks if n.startswith("target_")]:
        del networks[name]
    staged = Path(destination).with_suffix(".partial")
    torch.save(state, staged)
    staged.replace(destination)

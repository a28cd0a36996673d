"""Trained policies: loading, evaluation (``ostrich-evaluate``) and learning curves.

``load_policy(DIR)`` reads ``DIR/policy.pt`` (written by ``ostrich-train``)
and gives a :class:`Policy`: flat float32 observations (N, size) -> actions
(N, actions) in [-1, 1], deterministic (no exploration noise). A policy
trained with residual root forces (``--residual-force-bw``) acts on the
actuators alone: its 6 residual outputs are dropped, so evaluation and
rollouts show what the muscles do without help.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.config import option, path_field
from workbench.control.agents.config import AgentConfig
from workbench.control.curves import curve_png
from workbench.control.evaluation import run_episodes
from workbench.control.residuals import ACTIONS as RESIDUAL_ACTIONS
from workbench.control.training_config import trained_task_kwargs
from workbench.control.workers import load_task
from workbench.errors import WorkbenchError, said
from workbench.outputs import FORCE_HELP, check_new_output, write_files_atomically


class Policy:
    """A deterministic actor with its observation normaliser (see module docstring)."""

    def __init__(self, folder: Path):
        import torch

        from workbench.control.agents.agent import make_actor
        from workbench.control.agents.networks import Normalizer

        path = Path(folder) / "policy.pt"
        if not path.is_file():
            raise FileNotFoundError(f"{folder} holds no policy.pt (train one with ostrich-train)")
        try:
            saved = torch.load(path, weights_only=False)
        except Exception as error:  # any failure to read the file is the file's: name it
            raise WorkbenchError(f"{path} cannot be read as a policy (truncated or not written "
                                 f"by ostrich-train): {said(error)}") from error
        try:
            self.config = saved["config"]
            fields = {f: self.config[f] for f in AgentConfig.__dataclass_fields__
                      if f in self.config}  # policies written before a field existed: its default
            self.observation_size, self.action_size = saved["observation_size"], saved["action_size"]
            self.actor = make_actor(AgentConfig(**fields), Normalizer(self.observation_size),
                                    self.observation_size, self.action_size)
            self.residual_size = RESIDUAL_ACTIONS if self.config.get("residual_force_bw") else 0
            self.action_size -= self.residual_size
            self.actor.load_state_dict(saved["actor"])
        except (KeyError, TypeError, RuntimeError, EOFError, ValueError) as error:
            raise WorkbenchError(f"{path} is not a policy written by ostrich-train: "
                                 f"{said(error)}") from error
        _refuse_non_finite(self.actor, path)
        self.actor.eval()
        self.task = self.config["task"]

        self.task_kwargs = trained_task_kwargs(self.config, folder)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        import torch

        observations = np.asarray(observations, dtype=np.float32)
        if observations.shape[-1] != self.observation_size:
            raise WorkbenchError(f"the policy expects {self.observation_size} observation values, "
                                 f"got {observations.shape[-1]} (trained on {self.task})")
        with torch.no_grad():
            return self.actor(torch.as_tensor(observations)).numpy()[..., :self.action_size]


def _refuse_non_finite(actor, path: Path) -> None:
    """A policy whose weights or normaliser hold NaN or inf (a diverged run) acts as garbage."""
    import torch

    tensors = list(actor.state_dict().values())
    bad = sum(int((~torch.isfinite(t)).sum()) for t in tensors if t.is_floating_point())
    if bad:
        total = sum(t.numel() for t in tensors if t.is_floating_point())
        raise WorkbenchError(f"{path}: {bad} of {total} weights are NaN or infinite (the run "
                             "diverged); train again, e.g. with a lower learning rate")


def load_policy(folder: Path) -> Policy:
    """The policy trained in ``folder`` (see module docstring)."""
    return Policy(Path(folder))


@dataclass
class EvaluateConfig:
    """What ``ostrich-evaluate`` runs."""

    task: str | None = option("task as DOMAIN/TASK (default: the one the policy was trained on)",
                              None)
    policy: Path | None = path_field("directory of a trained policy (policy.pt)", required=True)
    episodes: int = option("episodes to run", 100)
    seed: int = option("seed of the task", 0)
    clip: str | None = option("clip of a mocap tracking task (default: the policy's)", None)
    mode: str | None = option("mode of a mocap tracking task (default: test)", None)
    action_mapping: str | None = option("action mapping of the task: affine or published "
                                        "(default: the one the policy was trained with)", None)
    out_file: Path | None = path_field("per-episode CSV to write")
    force: bool = option(FORCE_HELP, False)
    progress: bool = option("show a progress bar (episodes)", False)


def evaluate(config: EvaluateConfig) -> pd.DataFrame:
    """One row per episode (see ``workbench.control.evaluation``); written to ``out``."""
    if config.policy is None:
        raise WorkbenchError("--policy is required")
    if config.episodes < 1:
        raise WorkbenchError(f"--episodes must be positive, got {config.episodes}")

    check_new_output(config.out_file, option="--out-file", force=config.force)
    policy = load_policy(config.policy)
    task = config.task or policy.task
    kwargs = dict(policy.task_kwargs)
    if "mode" in kwargs or config.mode or "mocap_tracking" in task:
        kwargs["mode"] = config.mode or "test"  # tracking: from frame 0 unless told
    if config.clip:
        kwargs["clip"] = config.clip
    if config.action_mapping:
        kwargs["action_mapping"] = config.action_mapping
    with tqdm(total=config.episodes, desc=f"evaluate {task}", unit="episode",
              disable=not config.progress) as bar:
        table = run_episodes(load_task(task, config.seed, kwargs), policy, config.episodes,
                             bar.update)
    table.attrs["task"] = task
    if config.out_file:
        write_files_atomically({Path(config.out_file): table.to_csv(index=False)})
    return table


@dataclass
class CurvesConfig:
    """What ``ostrich-curves`` draws."""

    runs: list[str] = option("a run directory (repeatable; runs with the same --label are "
                             "averaged)", [])
    label: list[str] = option("label of each run, in --runs order (repeatable)", [])
    title: str = option("figure title", "learning curve")
    max_steps: int = option("draw every run only up to this many environment steps (an equal "
                            "budget; 0: all)", 0)
    out_file: Path | None = path_field("PNG file to write", required=True)
    force: bool = option(FORCE_HELP, False)


def load_logs(runs: list[str], max_steps: int = 0) -> list[pd.DataFrame]:
    """Each run's ``log.csv``, cut at ``max_steps`` environment steps when positive."""
    logs = []
    for run in runs:
        path = Path(run) / "log.csv"
        if not path.is_file():
            raise FileNotFoundError(f"{run} holds no log.csv")
        log = pd.read_csv(path)
        logs.append(log[log["steps"] <= max_steps] if max_steps > 0 else log)
    return logs


def load_changes(runs: list[str], max_steps: int = 0) -> pd.DataFrame | None:
    """The rows of each run's ``changes.csv`` (where a resume changed a method option; up to
    ``max_steps`` when positive), together; None when no run has one."""
    tables = [pd.read_csv(Path(run) / "changes.csv") for run in runs
              if (Path(run) / "changes.csv").is_file()]
    if not tables:
        return None
    changes = pd.concat(tables, ignore_index=True)
    return changes[changes["steps"] <= max_steps] if max_steps > 0 else changes


def plot_curves(config: CurvesConfig) -> None:
    """Learning curves of ``runs`` (mean ± sd per label) as a PNG."""
    if not config.runs or config.out_file is None:
        raise WorkbenchError("give at least one --runs DIR and --out-file PNG")
    check_new_output(config.out_file, option="--out-file", force=config.force)
    if config.label and len(config.label) != len(config.runs):
        raise WorkbenchError(f"{len(config.label)} --label for {len(config.runs)} --runs")
    logs = load_logs(config.runs, config.max_steps)
    changes = load_changes(config.runs, config.max_steps)
    write_files_atomically({Path(config.out_file): curve_png(logs, config.title, config.label or None,
                                                             changes)})


def run_config(folder: Path) -> dict:
    """The training config saved beside a policy."""
    return json.loads((Path(folder) / "config.json").read_text())

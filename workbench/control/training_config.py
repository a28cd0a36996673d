"""The training config: ``ostrich-train``'s options (a :class:`TrainConfig`), the task options
a run was trained with, and the config a run saved (``DIR/config.json``)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.config import option, path_field
from workbench.control.agents.config import AgentConfig
from workbench.control.checkpoints import CheckpointError
from workbench.control.feedforward import run_feedforward
from workbench.control.muscle_feedback import ACTION_SPACES
from workbench.control.suite import task_parameters
from workbench.errors import WorkbenchError
from workbench.outputs import check_output


@dataclass
class TrainConfig(AgentConfig):
    """What ``ostrich-train`` trains, for how long, and where it writes."""

    task: str = option("task as DOMAIN/TASK, e.g. ostrich/neck_reach", "ostrich/neck_reach")
    steps: int = option("training budget in control steps (all environments together)",
                        1_000_000)
    seed: int = option("seed of the networks, the exploration and the environments", 0)
    out: Path | None = path_field("output directory of the run", required=True)
    resume: bool = option("continue the run in --out from its last checkpoint", False)
    checkpoint_every: int = option("steps between checkpoints", 100_000)
    keep_replay: bool = option("store the replay buffer in checkpoints (exact resume)", True)
    epoch_steps: int = option("steps between test episodes and log rows", 20_000)
    test_episodes: int = option("deterministic test episodes per epoch", 5)
    workers: int = option("environment worker processes (0: in the learner's process)", 1)
    envs_per_worker: int = option("sequential environments per worker", 1)
    initial_random_steps: int = option("steps with uniform random actions at the start", 10_000)
    learning_starts: int = option("steps before the first update", 50_000)
    update_every: int = option("environment steps per block of updates", 50)
    batch_iterations: int = option("updates per block", 50)
    time_limit: float | None = option("episode length in seconds (default: the task's)", None)
    action_mapping: str = option(
        "muscle excitation e from action a in [-1, 1]: affine (e = (a + 1) / 2) or published "
        "(e = max(a, 0): action 0 is no excitation); see workbench.control.actions", "affine")
    action_space: str = option(
        "muscle tasks: excitation (actions are excitations through --action-mapping), "
        "muscle_length (target lengths in each muscle's calibrated range, turned into "
        "excitations by a feedback law) or reference (tracking: target lengths around the "
        "clip's own muscle lengths; see workbench.control.muscle_feedback) or feedforward "
        "(tracking: static optimisation's excitations of the clip, --feedforward, plus "
        "--feedforward-span x the action; see workbench.control.feedforward)", "excitation")
    feedforward: Path | None = path_field(
        "feedforward: the static-optimisation .npz of the tracked clip (ostrich-static-opt)")
    feedforward_span: float = option("feedforward: excitation per unit action around the "
                                     "solution's (0.5: the affine mapping's slope)", 0.5)
    feedback_stiffness_per_m: float = option(
        "muscle_length/reference: tension per metre of length error, per newton of peak force",
        20.0)
    feedback_damping_per_m_s: float = option(
        "muscle_length/reference: tension per m/s of lengthening, per newton of peak force", 1.0)
    reference_span: float = option("reference: the actions' reach around the clip's length, "
                                   "as a fraction of each muscle's length range", 0.25)
    effort_weight: float = option("run and tracking tasks: reward cost per unit of the summed "
                                  "squared muscle excitations (0: the published reward)", 0.0)
    joint_damping: float | None = option(
        "ostrich run and tracking tasks: damping of every joint but the root's, N m s/rad "
        "(default: the model's own, the published 5)", None)
    observe_reference: bool = option("ostrich mocap tracking: observe the clip's next frame "
                                     "less the bird's joint positions and velocities", False)
    residual_force_bw: float = option(
        "run and tracking tasks: bound of residual root forces as 6 extra actions, body weights "
        "(torque: x body weight x COM height; 0: none)", 0.0)
    residual_cost: float = option("reward cost per mean square residual action", 0.0)
    residual_anneal_steps: int = option("steps over which the residual bound falls linearly "
                                        "to 0 (0: it stays)", 0)
    variant: str | None = option("model variant of the ostrich run and tracking tasks: full "
                                 "(120 muscles) or legs (68, neck welded) (default: full)", None)
    clip: str | None = option("clip of a mocap tracking task", None)
    mode: str | None = option("mode of a mocap tracking task (train, test, play)", None)
    init_from_static_opt: Path | None = path_field(
        "pretrain the actor on this static-optimisation .npz of the task's clip")
    pretrain_epochs: int = option("epochs of actor pretraining on --init-from-static-opt", 200)
    torch_threads: int = option("threads of the learner's torch", 1)
    progress: bool = option("show a progress bar", False)

    def task_kwargs(self, environments: int = 1, steps: int = 0) -> dict:
        """The task's keyword arguments; a residual's schedule counts control steps of each of
        ``environments`` environments, ``steps`` (all environments) already taken."""
        kwargs = {k: v for k, v in (("clip", self.clip), ("mode", self.mode),
                                    ("time_limit", self.time_limit), ("variant", self.variant))
                  if v is not None}
        if self.action_mapping != "affine":  # the tasks' default
            kwargs["action_mapping"] = self.action_mapping
        if self.action_space != "excitation":
            kwargs["action_space"] = self.action_space
            kwargs["feedback"] = {"stiffness_per_m": self.feedback_stiffness_per_m,
                                  "damping_per_m_s": self.feedback_damping_per_m_s,
                                  "reference_span": self.reference_span}
        if self.action_space == "feedforward":
            kwargs.pop("feedback")
            given = str(self.feedforward) if self.feedforward else None
            kwargs["feedforward"] = run_feedforward(self.out, given) if self.out else given
            kwargs["feedforward_span"] = self.feedforward_span
        if self.effort_weight:
            kwargs["effort"] = self.effort_weight
        if self.observe_reference:
            kwargs["observe_reference"] = True
        if self.joint_damping is not None:
            kwargs["joint_damping"] = self.joint_damping
        if self.residual_force_bw > 0:
            kwargs["residual"] = {"force_bw": self.residual_force_bw, "cost": self.residual_cost,
                                  "anneal_steps": self.residual_anneal_steps // environments,
                                  "start_step": steps // environments}
        return kwargs

    def test_task_kwargs(self, environments: int = 1) -> dict:
        """The test episodes' task: a task with modes (mocap tracking) runs in mode ``test``,
        from the clip's first frame without noise, whatever ``--mode`` training uses."""
        kwargs = self.task_kwargs(environments)
        if "/" in self.task and "mode" in task_parameters(*self.task.split("/", 1)):
            kwargs["mode"] = "test"
        return kwargs

    def validate(self) -> None:
        """ValueError naming the option for a bad value."""
        if self.out is None:
            raise WorkbenchError("--out is required")

        check_output(self.out, directory=True, claim=False)  # the trainer claims it
        for name in ("steps", "checkpoint_every", "epoch_steps", "update_every", "batch_size",
                     "replay_size"):
            if getattr(self, name) <= 0:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be positive, got "
                                     f"{getattr(self, name)}")
        for name in ("test_episodes", "workers", "initial_random_steps", "learning_starts",
                     "batch_iterations", "residual_anneal_steps"):
            if getattr(self, name) < 0:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be >= 0, got "
                                     f"{getattr(self, name)}")

        if self.action_space not in ACTION_SPACES:
            raise WorkbenchError(f"--action-space must be one of {', '.join(ACTION_SPACES)}, got "
                                 f"{self.action_space!r}")
        if (self.action_space == "feedforward") != (self.feedforward is not None):
            raise WorkbenchError("--action-space feedforward and --feedforward FILE go together")
        if not self.feedforward_span > 0:
            raise WorkbenchError(f"--feedforward-span must be positive, got {self.feedforward_span}")
        self._check_numbers()
        if self.envs_per_worker < 1:
            raise WorkbenchError(f"--envs-per-worker must be >= 1, got {self.envs_per_worker}")
        self.agent_fields().resolved()
        self.bodies()

    def _check_numbers(self) -> None:
        """Every number finite, and those with a range inside it (ValueError naming it)."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, float) and not np.isfinite(value):
                raise WorkbenchError(f"--{field.name.replace('_', '-')} must be a finite number, "
                                     f"got {value}")
        ranges = {"discount": (0.0, 1.0), "target_update_rate": (0.0, 1.0)}
        for name, (low, high) in ranges.items():
            if not low < getattr(self, name) <= high:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be in ({low}, {high}], got "
                                     f"{getattr(self, name)}")
        if not 0.0 <= self.hindsight_fraction <= 1.0:
            raise WorkbenchError(f"--hindsight-fraction must be in [0, 1], got "
                                 f"{self.hindsight_fraction}")
        for name in ("actor_learning_rate", "critic_learning_rate", "temperature_learning_rate",
                     "sac_initial_temperature"):
            if not getattr(self, name) > 0:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be positive, got "
                                     f"{getattr(self, name)}")
        for name in ("exploration_scale", "target_action_noise_clip", "residual_force_bw",
                     "residual_cost", "effort_weight", "feedback_stiffness_per_m",
                     "feedback_damping_per_m_s", "reference_span", "feedforward_span"):
            if getattr(self, name) < 0:
                raise WorkbenchError(f"--{name.replace('_', '-')} must be >= 0, got "
                                     f"{getattr(self, name)}")
        if not self.value_max > self.value_min:
            raise WorkbenchError(f"--value-max ({self.value_max}) must exceed --value-min "
                                 f"({self.value_min})")
        if self.joint_damping is not None and not self.joint_damping >= 0:
            raise WorkbenchError(f"--joint-damping must be >= 0, got {self.joint_damping}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise WorkbenchError(f"--time-limit must be positive, got {self.time_limit}")

    def to_json(self) -> dict:
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in dataclasses.asdict(self).items()}


ACTION_OPTIONS = ("action_mapping", "variant", "action_space", "feedback", "effort",
                  "observe_reference", "joint_damping", "feedforward", "feedforward_span")
"""Task options that define a policy's model, observations and actions: a rollout uses the
policy's own."""


def trained_task_kwargs(saved: dict, folder: Path | str | None = None) -> dict:
    """The task options a run was trained with (its saved config as a dict), less residual
    root forces: a policy is evaluated and rolled out on its actuators alone. ``folder``: where
    the run is now (its feedforward copy is read from there; default: where it was trained)."""
    fields = {k: v for k, v in saved.items() if k in TrainConfig.__dataclass_fields__}
    if folder is not None:
        fields["out"] = Path(folder)
    kwargs = TrainConfig(**fields).task_kwargs()
    kwargs.pop("residual", None)
    return kwargs


def saved_config(out: Path) -> TrainConfig:
    """The config stored in ``out/config.json`` (for ``--resume``)."""
    path = Path(out) / "config.json"
    if not path.is_file():
        raise CheckpointError(f"{out} holds no run to resume (no config.json)")
    try:
        values = json.loads(path.read_text())
        for name in ("out", "init_from_static_opt", "feedforward"):
            values[name] = Path(values[name]) if values.get(name) else None
        return TrainConfig(**values)
    except (ValueError, TypeError) as error:
        raise CheckpointError(f"{path} is not a training config: {error}") from error

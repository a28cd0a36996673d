"""Training: ``run(TrainConfig(...)) -> TrainResult`` (``ostrich-train`` is its CLI).

The loop acts in every environment, hands the actions to the worker
processes, performs the learner's updates while they simulate, and stores
the step in the replay buffer. Updates start after ``learning_starts``
steps: ``batch_iterations`` updates per ``update_every`` environment steps,
spread over those steps so the learner works while the simulation runs.
Every ``epoch_steps`` the deterministic policy is tested, a row is added to
``DIR/log.csv`` and the learning curve is redrawn; every
``checkpoint_every`` steps (and at the end) a checkpoint is written (see
``workbench.control.checkpoints``). ``DIR/config.json`` holds the full
config; ``DIR/policy.pt`` the latest policy; ``DIR/tensorboard/`` the log's
numbers as TensorBoard scalars (``tensorboard --logdir DIR``).

Steps count control steps summed over all environments. On ``--resume``
the run continues from its last checkpoint with fresh episodes (the
episodes in progress when it stopped are not restored) and the log is
restored to the checkpoint's rows, so no row is duplicated or missing. A
resume may change the options of ``resumption.METHOD_CHANGES`` (hindsight
relabelling) and no others; ``DIR/changes.csv`` records at which step each changed. An
interrupted run (Ctrl-C, or SIGTERM through ``ostrich-train``) writes a
checkpoint at the step it reached before it stops. A
checkpoint without its replay buffer (``--no-keep-replay``, or the light
checkpoints shipped under ``policies/*/resume/``) resumes with an empty
buffer: updates wait until it holds min(learning_starts, 10,000) fresh
transitions again.
"""

from __future__ import annotations

import json
import shutil
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.control.agents.dep import DEP
from workbench.control.agents.hindsight import GoalColumns, Hindsight
from workbench.control.checkpoints import (
    CheckpointError,
    latest_checkpoint,
    load_checkpoint,
    policy_bytes,
    save_checkpoint,
)
from workbench.control.curves import curve_png
from workbench.control.evaluation import run_episodes
from workbench.control.feedforward import RUN_COPY, run_copy_bytes
from workbench.control.resumption import CHANGE_COLUMNS, check_output, recorded_changes
from workbench.control.training_config import TrainConfig
from workbench.control.warm_start import pretrain_actor
from workbench.control.workers import Environments, flat_observation, load_task
from workbench.errors import WorkbenchError
from workbench.outputs import write_files_atomically

COUNTERS = ("steps", "epoch", "wall_s", "sim_s", "learner_s", "updates_due")
"""The trainer's counters, saved in and restored from checkpoints."""


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during training; its message says whether the run can resume."""


@dataclass
class TrainResult:
    steps: int
    log: pd.DataFrame
    out: Path
    resumed_from: int | None


def _probe(config: TrainConfig) -> tuple[int, int]:
    """Observation and action sizes of the task (ValueError for an unknown task)."""
    if "/" not in config.task:
        raise WorkbenchError(f"--task must be DOMAIN/TASK, e.g. ostrich/neck_reach, got {config.task!r}")
    env = load_task(config.task, config.seed, config.task_kwargs())
    observation = flat_observation(env.reset().observation)
    return observation.size, int(env.action_spec().shape[0])


class _Episodes:
    """Returns, lengths and successes of the training episodes that ended recently."""

    def __init__(self, environments: int):
        self.returns, self.lengths = np.zeros(environments), np.zeros(environments, int)
        self.finished: deque = deque(maxlen=100)
        self.epoch: list[tuple[float, int, float]] = []

    def step(self, rewards: np.ndarray, ended: np.ndarray, success: np.ndarray) -> None:
        self.returns += rewards
        self.lengths += 1
        for index in np.flatnonzero(ended):
            record = (float(self.returns[index]), int(self.lengths[index]), float(success[index]))
            self.finished.append(record)
            self.epoch.append(record)
        self.returns[ended], self.lengths[ended] = 0.0, 0

    def summary(self) -> dict:
        rows, self.epoch = self.epoch, []
        if not rows:
            return {"train_return": np.nan, "train_episode_length": np.nan,
                    "train_success_rate": np.nan, "train_episodes": 0}
        values = np.array(rows)
        success = values[:, 2]
        return {"train_return": values[:, 0].mean(), "train_episode_length": values[:, 1].mean(),
                "train_success_rate": np.nan if np.isnan(success).all() else np.nanmean(success),
                "train_episodes": len(rows)}


def observation_columns(observation: dict) -> dict[str, slice]:
    """Each entry's columns in the flat observation (the entries in order, flattened)."""
    columns, start = {}, 0
    for key, value in observation.items():
        size = int(np.asarray(value).size)
        columns[key], start = slice(start, start + size), start + size
    return columns


class Trainer:
    """The training loop of one run (see module docstring)."""

    def __init__(self, config: TrainConfig):
        import torch

        from workbench.control.agents.agent import make_agent

        config.validate()
        check_output(config)
        torch.set_num_threads(max(1, config.torch_threads))
        self.config, self.out = config, Path(config.out)
        self.observation_size, self.action_size = _probe(config)
        self.environments = max(config.workers, 1) * config.envs_per_worker
        self.agent = make_agent(config, self.observation_size, self.action_size,
                                self.environments, config.seed)
        self.dep_sensors = None
        if config.exploration == "dep":
            self._attach_dep()
        if config.hindsight_fraction > 0:
            self._attach_hindsight()
        self.steps, self.epoch, self.wall_s, self.sim_s, self.learner_s = 0, 0, 0.0, 0.0, 0.0
        self.updates_due, self.log, self.resumed_from = 0.0, pd.DataFrame(), None
        self.pretraining: dict | None = None
        self.changes: pd.DataFrame | None = None
        """Method options changed on resumes (``METHOD_CHANGES``): steps, option, before, after."""
        self.losses: dict[str, list[float]] = {}
        """This epoch's update losses, averaged into the log row."""
        self.board = None
        self.learning_began: tuple[float, int, float, float] | None = None
        """(clock, steps, sim_s, learner_s) at the first update of this process."""
        if config.resume:
            self._restore()
        self.copy_feedforward = config.feedforward is not None and not (
            config.resume and (self.out / RUN_COPY).is_file())
        """A new run copies its feedforward into its folder (``workbench.control.feedforward``)."""
        self.last_checkpoint = self.steps
        if not config.resume and config.init_from_static_opt:
            self.pretraining = pretrain_actor(self.agent, config)

    def _attach_dep(self) -> None:
        """DEP over the muscle lengths of the observation, scaled to [-1, 1] over each muscle's
        calibrated range; its actions go to the muscles' action columns."""
        env = load_task(self.config.task, self.config.seed, self.config.task_kwargs())
        observation = env.reset().observation
        if "muscle_lengths" not in observation:
            raise WorkbenchError(f"--exploration dep needs muscle lengths in the observation; "
                                 f"{self.config.task} has none")
        muscles = env.physics.muscle_ids()
        low, high = env.physics.model.actuator_lengthrange[muscles].T
        columns = observation_columns(observation)["muscle_lengths"]
        self.dep_sensors = lambda obs: 2.0 * (obs[:, columns] - low) / (high - low) - 1.0
        self.dep_columns = muscles
        self.agent.dep = DEP(len(muscles), self.environments, self.agent.rng)

    def _attach_hindsight(self) -> None:
        """Hindsight relabelling over the task's goal observations (``task.goal``)."""
        env = load_task(self.config.task, self.config.seed, self.config.task_kwargs())
        goal = getattr(env.task, "goal", None)
        if goal is None:
            raise WorkbenchError(f"--hindsight-fraction needs a goal task (neck_reach); "
                                 f"{self.config.task} has no goal")
        columns = observation_columns(env.reset().observation)
        difference = columns[goal.difference] if goal.difference else None
        self.agent.hindsight = Hindsight(
            GoalColumns(columns[goal.achieved], columns[goal.desired], difference,
                        goal.success_distance), self.config.hindsight_fraction, self.agent.rng)

    def _dep_act(self, observations: np.ndarray) -> np.ndarray | None:
        """DEP's actions when it acts this step, else None (it learns every step)."""
        proposal = self.agent.dep(self.dep_sensors(observations))
        if self.steps >= self.config.learning_starts and not self.agent.dep.intervening():
            return None
        actions = np.zeros((len(observations), self.action_size))
        actions[:, self.dep_columns] = proposal
        return actions

    def _restore(self) -> None:
        folder = latest_checkpoint(self.out)
        state, self.log = load_checkpoint(folder)
        sizes = (state.get("observation_size"), state.get("action_size"))
        if sizes != (self.observation_size, self.action_size):
            raise CheckpointError(f"checkpoint {folder} is for observation/action sizes {sizes}, "
                                  f"task {self.config.task} has "
                                  f"{(self.observation_size, self.action_size)}")
        if self.config.steps < state["steps"]:
            raise WorkbenchError(f"--steps {self.config.steps} is below the {state['steps']} steps "
                                 f"the run in {self.out} has reached; give a larger budget")
        self.agent.load_state_dict(state["agent"])
        for name in COUNTERS:
            setattr(self, name, state[name])
        self.changes = recorded_changes(self.out, self.steps, self.config)
        if self.config.keep_replay and (folder / "replay_head.npy").exists():
            self.agent.replay.load(folder)
        self.resumed_from = self.steps

    def _state(self) -> dict:
        state = {name: getattr(self, name) for name in COUNTERS}
        return {**state, "agent": self.agent.state_dict(),
                "observation_size": self.observation_size, "action_size": self.action_size}

    def _write_run_files(self) -> None:
        files: dict[Path, bytes | str] = {
            self.out / "config.json": json.dumps(self.config.to_json(), indent=2) + "\n",
            self.out / "policy.pt": policy_bytes(self.agent, {**self.config.to_json(),
                                                              "trained_steps": self.steps}),
            self.out / "log.csv": self.log.to_csv(index=False)}
        if self.changes is not None:
            files[self.out / "changes.csv"] = self.changes[CHANGE_COLUMNS].to_csv(index=False)
        if self.pretraining is not None:
            files[self.out / "warm_start.json"] = json.dumps(self.pretraining, indent=2) + "\n"
        if self.copy_feedforward:  # once, before any environment of the run reads it
            files[self.out / RUN_COPY] = run_copy_bytes(self.config.feedforward)
        if len(self.log):
            files[self.out / "learning_curve.png"] = curve_png([self.log], self.config.task,
                                                                changes=self.changes)
        write_files_atomically(files)
        self.copy_feedforward = False

    def _write_board(self, row: dict) -> None:
        """The row's numbers as TensorBoard scalars under ``DIR/tensorboard`` (test/*, train/*,
        loss/*, speed/steps_per_s); a resumed run first drops events after its step."""
        from torch.utils.tensorboard import SummaryWriter

        if self.board is None:
            self.board = SummaryWriter(str(self.out / "tensorboard"),
                                       purge_step=self.resumed_from)
        for name, value in row.items():
            if name in ("epoch", "steps") or not np.isfinite(value):
                continue
            group = "loss" if name.endswith("_loss") else name.split("_", 1)[0]
            tag = f"{group}/{name.split('_', 1)[1] if group in ('test', 'train') else name}"
            self.board.add_scalar(tag, value, row["steps"])
        if row["wall_time_s"] > 0:
            self.board.add_scalar("speed/steps_per_s", row["steps"] / row["wall_time_s"],
                                  row["steps"])
        self.board.flush()

    def _checkpoint(self) -> None:
        replay = self.agent.replay if self.config.keep_replay else None
        save_checkpoint(self.out, self.steps, self._state(), self.log, replay)
        self.last_checkpoint = self.steps  # only once written: a stop mid-write writes it again

    def _learn(self) -> None:
        config = self.config
        # After a resume without its replay buffer, wait for fresh transitions as at the start.
        if self.steps < config.learning_starts or \
                len(self.agent.replay) < max(1, min(config.learning_starts, 10_000)):
            return
        self.updates_due += self.environments * config.batch_iterations / config.update_every
        count = int(self.updates_due)
        if count:
            self.agent.normalizer.apply_statistics()
            if self.learning_began is None:  # for throughput measurements
                self.learning_began = (time.perf_counter(), self.steps, self.sim_s, self.learner_s)
        for _ in range(count):
            for name, value in self.agent.update().items():
                self.losses.setdefault(name, []).append(value)
        self.updates_due -= count

    def _act(self, observations: np.ndarray) -> np.ndarray:
        if self.agent.dep is not None:
            actions = self._dep_act(observations)
            if actions is not None:
                return actions
            return self.agent.explore(observations)
        if self.steps < self.config.initial_random_steps:
            return self.agent.random_actions(len(observations))
        return self.agent.explore(observations)

    def _epoch_end(self, episodes: _Episodes, test_env, started: float) -> None:
        self.epoch += 1
        self.wall_s += time.perf_counter() - started
        test_env.task.set_training_step(self.steps // self.environments)  # a residual's bound
        test = run_episodes(test_env, self.agent.test_actions, self.config.test_episodes)
        row = {"epoch": self.epoch, "steps": self.steps, "wall_time_s": round(self.wall_s, 2),
               **episodes.summary(),
               "test_return": test["return"].mean() if len(test) else np.nan,
               "test_episode_length": test["steps"].mean() if len(test) else np.nan,
               "test_success_rate": test["success"].mean() if len(test) else np.nan,
               "sim_s": round(self.sim_s, 2), "learner_s": round(self.learner_s, 2),
               "updates": self.agent.updates}
        if getattr(test_env.task, "residual", None):  # the bound the test episodes had
            row["residual_bound_bw"] = test_env.task.residual.bound_bw()
        row |= {name: float(np.mean(values)) for name, values in self.losses.items()}
        self.losses = {}
        self._write_board(row)
        self.log = pd.concat([self.log, pd.DataFrame([row])], ignore_index=True)
        self._write_run_files()

    def run(self) -> TrainResult:
        config, envs = self.config, None
        fresh = not self.out.exists() or not any(self.out.iterdir())
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            self._write_run_files()
            envs = Environments(config.task, config.seed * 1_000_003 + self.steps,
                                config.workers, config.envs_per_worker,
                                config.task_kwargs(self.environments, self.steps))
            test_env = load_task(config.task, config.seed + 10 ** 6 + self.steps,
                                 config.test_task_kwargs(self.environments))
            self._loop(envs, test_env)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM (see the CLI): keep what was trained
            raise self._interrupted(fresh) from None
        finally:
            if envs is not None:
                envs.close()
            if self.board is not None:
                self.board.close()
        return TrainResult(self.steps, self.log, self.out, self.resumed_from)

    def _interrupted(self, fresh: bool) -> TrainingInterrupted:
        """Make the run resumable, or leave nothing: a checkpoint at the step reached; no
        checkpoint and no step: the folder is removed if the run made it (``fresh``)."""
        if self.steps > self.last_checkpoint:
            self._checkpoint()
        if latest_checkpoint(self.out) is not None:
            return TrainingInterrupted(f"interrupted at step {self.steps}; checkpoint written: "
                                       f"continue with ostrich-train --out {self.out} --resume")
        if fresh:
            shutil.rmtree(self.out, ignore_errors=True)
        return TrainingInterrupted("interrupted before the first step; nothing written")

    def _loop(self, envs: Environments, test_env) -> None:
        config, episodes = self.config, _Episodes(self.environments)
        observations = envs.start()
        self.agent.episodes_started(np.ones(self.environments, bool))
        started = time.perf_counter()
        bar = tqdm(total=config.steps, initial=self.steps, desc=config.task, unit="step",
                   disable=not config.progress)
        with bar:
            while self.steps < config.steps:
                actions = self._act(observations)
                clock = time.perf_counter()
                envs.send(actions)
                self._learn()
                learned = time.perf_counter()
                step = envs.receive()
                self.learner_s += learned - clock
                self.sim_s += time.perf_counter() - learned
                self.agent.replay.add(observations, actions, step.rewards, step.next_observations,
                                      step.terminal, step.ended)
                self.agent.normalizer.record(step.next_observations)
                episodes.step(step.rewards, step.ended, step.success)
                self.agent.episodes_started(step.ended)
                observations = step.observations
                self.steps += self.environments
                bar.update(self.environments)
                if self.steps // config.epoch_steps > self.epoch or self.steps >= config.steps:
                    self._epoch_end(episodes, test_env, started)
                    started = time.perf_counter()
                    if episodes.finished:
                        bar.set_postfix(recent_return=f"{np.mean([r for r, _, _ in episodes.finished]):.2f}")
                    if self._checkpoint_due() or self.steps >= config.steps:
                        self._checkpoint()

    def _checkpoint_due(self) -> bool:
        return self.steps - self.last_checkpoint >= self.config.checkpoint_every


def run(config: TrainConfig) -> TrainResult:
    """Train (or resume) the run of ``config`` (see module docstring)."""
    return Trainer(config).run()

"""Environments stepped beside the learner: W worker processes, each with E sequential tasks.

``Environments(task, ...)`` starts ``workers`` processes (none: the tasks run in
this process) that each hold ``per_worker`` dm_control environments of
``task`` ("DOMAIN/TASK"). ``send(actions)`` hands every environment its
action and returns at once, so the learner can update while the simulation
runs; ``receive()`` collects the step. Episodes restart automatically: the
returned ``observations`` are those to act on next, ``next_observations``
those the step ended in (they differ where an episode ended). Observations
are flattened to float32 in the order of the task's observation spec.
"""

from __future__ import annotations

import multiprocessing
from dataclasses import dataclass

import numpy as np

from workbench.control.gym import flatten
from workbench.control.suite import load
from workbench.errors import WorkbenchError


@dataclass
class Step:
    """One step of every environment (leading axis: environments)."""

    observations: np.ndarray
    next_observations: np.ndarray
    rewards: np.ndarray
    terminal: np.ndarray
    ended: np.ndarray
    success: np.ndarray
    """1/0 at the end of an episode of a task that defines success; NaN elsewhere."""


def load_task(task: str, seed: int, task_kwargs: dict | None = None):
    """The dm_control environment of ``task`` ("DOMAIN/TASK") seeded with ``seed``."""
    domain, _, name = task.partition("/")
    return load(domain, name, {**(task_kwargs or {}), "random": seed})


def flat_observation(observation: dict) -> np.ndarray:
    """The observation as the agents see it: the Gymnasium adapter's flattening, in float32."""
    return flatten(observation, np.float32)


def episode_success(env) -> float:
    """The task's own success test at the end of an episode: 1, 0 or NaN (undefined)."""
    test = getattr(env.task, "success", None)
    outcome = test(env.physics) if test else None
    return np.nan if outcome is None else float(outcome)


class _Group:
    """Several environments stepped one after another in one process."""

    def __init__(self, task: str, seeds: list[int], task_kwargs: dict | None):
        self.envs = [load_task(task, seed, task_kwargs) for seed in seeds]

    def start(self) -> np.ndarray:
        return np.stack([flat_observation(env.reset().observation) for env in self.envs])

    def step(self, actions: np.ndarray) -> tuple:
        rows = []
        for env, action in zip(self.envs, actions):
            timestep = env.step(np.asarray(action, dtype=np.float64))
            after = flat_observation(timestep.observation)
            ended = timestep.last()
            terminal = bool(ended and timestep.discount == 0.0)
            success = episode_success(env) if ended else np.nan
            current = flat_observation(env.reset().observation) if ended else after
            rows.append((current, after, float(timestep.reward or 0.0), terminal, ended, success))
        return tuple(np.array(column) for column in zip(*rows))


def _serve(connection, task: str, seeds: list[int], task_kwargs: dict | None) -> None:
    """A worker's loop: step its environments until the learner says stop (None) or is gone
    (its end of the pipe closed, e.g. killed): then it exits quietly, no traceback."""
    try:
        group = _Group(task, seeds, task_kwargs)
        connection.send(group.start())
        while True:
            actions = connection.recv()
            if actions is None:
                return
            connection.send(group.step(actions))
    except (EOFError, ConnectionResetError, BrokenPipeError):
        return
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the learner reports it
        return


class Environments:
    """``workers`` processes x ``per_worker`` environments (see module docstring)."""

    def __init__(self, task: str, seed: int, workers: int = 1, per_worker: int = 1,
                 task_kwargs: dict | None = None):
        if workers < 0 or per_worker < 1:
            raise WorkbenchError(f"need workers >= 0 and per_worker >= 1, got {workers}, {per_worker}")
        self.count = max(workers, 1) * per_worker
        seeds = [seed * 1000 + index for index in range(self.count)]
        self.local = _Group(task, seeds, task_kwargs) if workers == 0 else None
        self.connections, self.processes = [], []
        if workers:
            context = multiprocessing.get_context("spawn")
            for index in range(workers):
                mine, theirs = context.Pipe()
                chunk = seeds[index * per_worker:(index + 1) * per_worker]
                process = context.Process(target=_serve, args=(theirs, task, chunk, task_kwargs),
                                          daemon=True)
                process.start()
                self.connections.append(mine)
                self.processes.append(process)
        self._pending = None

    def start(self) -> np.ndarray:
        """First observations of every environment, (N, size)."""
        if self.local:
            return self.local.start()
        return np.concatenate([connection.recv() for connection in self.connections])

    def send(self, actions: np.ndarray) -> None:
        if self.local:
            self._pending = self.local.step(actions)
            return
        for index, connection in enumerate(self.connections):
            size = len(actions) // len(self.connections)
            connection.send(actions[index * size:(index + 1) * size])

    def receive(self) -> Step:
        if self.local:
            columns = self._pending
        else:
            parts = [connection.recv() for connection in self.connections]
            columns = [np.concatenate(column) for column in zip(*parts)]
        return Step(*columns)

    def close(self) -> None:
        for connection in self.connections:
            try:
                connection.send(None)
            except (BrokenPipeError, OSError):
                pass
        for process in self.processes:
            process.join(timeout=5)
            if process.is_alive():
                process.kill()
        self.connections, self.processes = [], []

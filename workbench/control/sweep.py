"""Sweeps: tasks x seeds x hyperparameter grids, each run resumable, on Ray or in this process.

``run(SweepConfig(...)) -> pandas.DataFrame`` with one row per run. Every run
trains with :func:`workbench.control.training.run` into its own directory
``OUT/<task>/<setting>/seed_<S>`` and resumes there when that directory
already holds a checkpoint, so a sweep that was stopped continues where it
was. With ``ray`` set, each run is a Ray task needing ``cpus_per_run`` CPUs:
``local`` starts a Ray instance on this machine; an address such as
``auto`` (a cluster this machine has joined with ``ray start``) or
``ray://HEAD:10001`` (Ray Client) runs the same sweep on a cluster, whose
nodes must see ``OUT`` (a shared file system) and have this package
installed. ``OUT/sweep.csv`` lists the runs and their final numbers.
"""

from __future__ import annotations

import itertools
import socket
import typing
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from workbench.config import option, path_field, unwrap_optional
from workbench.control.checkpoints import latest_checkpoint
from workbench.control.training import run as train
from workbench.control.training_config import TrainConfig
from workbench.errors import WorkbenchError
from workbench.outputs import write_files_atomically


@dataclass
class SweepConfig:
    """What ``ostrich-sweep`` runs."""

    tasks: list[str] = option("a task as DOMAIN/TASK (repeatable)", [])
    seeds: list[str] = option("a seed (repeatable)", [])
    grid: list[str] = option("a training option and its values, NAME=V1,V2,... (repeatable; "
                             "NAME as in ostrich-train, e.g. actor-learning-rate=1e-4,3e-4)", [])
    steps: int = option("training budget of each run (control steps)", 1_000_000)
    out: Path | None = path_field("root directory of the sweep's runs")
    ray: str | None = option("run on Ray: 'local' (a Ray instance on this machine) or a "
                             "cluster address ('auto', 'ray://HEAD:10001'); default: in turn, "
                             "in this process", None)
    cpus_per_run: float = option("CPUs Ray reserves for each run", 1.0)


def _convert(name: str, text: str):
    hints = typing.get_type_hints(TrainConfig)
    if name not in hints:
        raise WorkbenchError(f"--grid: ostrich-train has no option --{name.replace('_', '-')}")

    kind = unwrap_optional(hints[name])
    if typing.get_origin(kind) is typing.Literal:
        kind = str
    try:
        if kind is bool:
            return {"true": True, "false": False}[text.lower()]
        return kind(text)
    except (KeyError, ValueError) as error:
        raise WorkbenchError(f"--grid {name}: {text!r} is not a {kind.__name__}") from error


def settings(grid: list[str]) -> list[dict]:
    """Every combination of the ``NAME=V1,V2`` entries, as TrainConfig field values."""
    axes = []
    for entry in grid:
        name, _, values = entry.partition("=")
        name = name.strip().lstrip("-").replace("-", "_")
        if not values:
            raise WorkbenchError(f"--grid {entry!r}: use NAME=V1,V2,...")
        axes.append([(name, _convert(name, v.strip())) for v in values.split(",")])
    return [dict(combination) for combination in itertools.product(*axes)]


def run_directory(out: Path, task: str, setting: dict, seed: int, varied: set[str]) -> Path:
    """``OUT/<task>/<the varied options' values>/seed_<S>`` (``default`` when none varies)."""
    label = "_".join(f"{k}={v}" for k, v in sorted(setting.items()) if k in varied) or "default"
    return Path(out) / task.replace("/", "_") / label / f"seed_{seed}"


def plan(config: SweepConfig):
    """The TrainConfig of every run (resuming those that have a checkpoint)."""
    if not config.tasks or not config.seeds or config.out is None:
        raise WorkbenchError("give at least one --tasks, one --seeds and --out")
    try:
        seeds = [int(seed) for seed in config.seeds]
    except ValueError as error:
        raise WorkbenchError(f"--seeds must be integers: {error}") from error
    runs, combinations = [], settings(config.grid)
    varied = {k for k in (combinations[0] if combinations else {})
              if len({repr(c[k]) for c in combinations}) > 1}
    for task, setting, seed in itertools.product(config.tasks, combinations, seeds):
        directory = run_directory(config.out, task, setting, seed, varied)
        resume = directory.exists() and latest_checkpoint(directory) is not None
        run_config = TrainConfig(**{**setting, "task": task, "seed": seed, "steps": config.steps,
                                    "out": directory, "resume": resume})
        run_config.validate()
        runs.append(run_config)
    return runs


def train_one(config) -> dict:
    """Train (or resume) one run; its summary row."""
    result = train(config)
    last = result.log.iloc[-1].to_dict() if len(result.log) else {}
    return {"task": config.task, "seed": config.seed, "out": str(config.out),
            "steps": result.steps, "resumed_from": result.resumed_from,
            "test_return": last.get("test_return"),
            "test_success_rate": last.get("test_success_rate")}


RAY_CONNECT_TIMEOUT_S = 10.0
"""How long ``--ray HOST:PORT`` (or ``ray://HOST:PORT``) may take to answer before the sweep
gives up, before Ray's own retries (minutes) begin."""


def check_ray_address(address: str, timeout_s: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Refuse an address of the form [ray://]HOST:PORT at which nothing accepts a connection
    within ``timeout_s`` ('local' and 'auto' are Ray's own to resolve)."""
    if address in ("local", "auto"):
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise WorkbenchError(f"--ray {address}: give 'local', 'auto', HOST:PORT or "
                             "ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as error:
        raise WorkbenchError(f"--ray {address}: nothing answers there within {timeout_s:g} s "
                             f"({error}); is the cluster's head running (ray start --head)?") \
            from error


def _on_ray(runs, config: SweepConfig) -> list[dict]:
    check_ray_address(config.ray)
    import ray

    if config.ray == "local":
        # Ray nices its workers to 15; a local sweep's runs are the user's main job, so they
        # keep the priority of any other command (at 15 they crawled beside other work)
        ray.init(include_dashboard=False, ignore_reinit_error=True, log_to_driver=False,
                 _system_config={"worker_niceness": 0})
    else:
        try:
            ray.init(address=config.ray, include_dashboard=False, ignore_reinit_error=True)
        except ConnectionError as error:
            raise WorkbenchError(f"--ray {config.ray}: {error}") from error
    try:
        remote = ray.remote(num_cpus=config.cpus_per_run, max_retries=0)(train_one)
        return ray.get([remote.remote(run) for run in runs])
    finally:
        ray.shutdown()


def run(config: SweepConfig) -> pd.DataFrame:
    """Every run of the sweep (see module docstring); ``OUT/sweep.csv`` lists them."""
    runs = plan(config)
    rows = _on_ray(runs, config) if config.ray else [train_one(run) for run in runs]
    names = [entry.partition("=")[0].strip().lstrip("-").replace("-", "_") for entry in config.grid]
    table = pd.concat([pd.DataFrame(rows),
                       pd.DataFrame([{name: getattr(run, name) for name in names} for run in runs])],
                      axis=1)
    write_files_atomically({Path(config.out) / "sweep.csv": table.to_csv(index=False)})
    return table

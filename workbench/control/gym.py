"""Gymnasium adapters: flattened observations, Box spaces, the same tasks.

``gymnasium.make("workbench/OstrichRun-v0")`` (after ``import
workbench.control``) wraps ``load("ostrich", "run")``. ``terminated`` means the
task ended the episode (fall, target reached, unstable simulation);
``truncated`` means the time limit. ``info["unstable"]`` flags a diverged step.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from workbench.control.environment import is_unstable
from workbench.control.suite import load

ENVIRONMENTS = {
    "workbench/OstrichRun-v0": ("ostrich", "run"),
    "workbench/OstrichRunTorque-v0": ("ostrich", "run_torque"),
    "workbench/OstrichNeckReach-v0": ("ostrich", "neck_reach"),
    "workbench/OstrichMocapTracking-v0": ("ostrich", "mocap_tracking"),
    "workbench/CassieRun-v0": ("cassie", "run"),
    "workbench/CassieMocapTracking-v0": ("cassie", "mocap_tracking"),
    "workbench/Rankin2016MocapTracking-v0": ("rankin2016", "mocap_tracking"),
}


def flatten(observation: dict, dtype=np.float64) -> np.ndarray:
    """The observation's arrays, raveled and concatenated in the spec's order."""
    return np.concatenate([np.asarray(v, dtype=dtype).ravel() for v in observation.values()])


class DmControlEnv(gymnasium.Env):
    """A Gymnasium view of one of this package's dm_control tasks."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(self, domain: str, task: str, task_kwargs: dict | None = None,
                 render_mode: str | None = None, camera: str | int = -1):
        self._domain, self._task, self._task_kwargs = domain, task, dict(task_kwargs or {})
        self._load = load
        self._env = load(domain, task, self._task_kwargs)
        action = self._env.action_spec()
        low = np.broadcast_to(action.minimum, action.shape).astype(np.float32)
        high = np.broadcast_to(action.maximum, action.shape).astype(np.float32)
        self.action_space = spaces.Box(low, high, dtype=np.float32)
        size = sum(int(np.prod(s.shape)) for s in self._env.observation_spec().values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), dtype=np.float64)
        self.render_mode, self._camera = render_mode, camera

    @property
    def dm_env(self):
        """The wrapped dm_control Environment."""
        return self._env

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._env = self._load(self._domain, self._task, {**self._task_kwargs, "random": seed})
        timestep = self._env.reset()
        return flatten(timestep.observation), {}

    def step(self, action):
        timestep = self._env.step(np.asarray(action, dtype=np.float64))
        unstable = is_unstable(timestep)
        ended = timestep.last()
        terminated = bool(ended and (unstable or timestep.discount == 0.0))
        truncated = bool(ended and not terminated)
        info = {"unstable": unstable}
        return flatten(timestep.observation), float(timestep.reward or 0.0), terminated, truncated, info

    def render(self):
        physics = self._env.physics
        return physics.render(height=480, width=640, camera_id=self._camera)


def register() -> None:
    """Register every environment of ``ENVIRONMENTS`` with Gymnasium (idempotent)."""
    for name, (domain, task) in ENVIRONMENTS.items():
        if name not in gymnasium.registry:
            gymnasium.register(name, entry_point=DmControlEnv,
                               kwargs={"domain": domain, "task": task})

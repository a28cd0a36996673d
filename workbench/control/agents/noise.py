"""Exploration noise added to the actor's actions (numpy, one row per environment).

``OrnsteinUhlenbeck``: x <- x + theta * (0 - x) * dt + scale * sqrt(dt) * N(0, 1),
reset to 0 at the start of each environment's episode. Its stationary
variance is scale^2 * dt / (1 - (1 - theta * dt)^2) and its lag-k
autocorrelation (1 - theta * dt)^k. ``Gaussian``: independent N(0, scale^2)
each step.
"""

from __future__ import annotations

import numpy as np

from workbench.errors import WorkbenchError


class Gaussian:
    """Independent Gaussian noise of standard deviation ``scale``."""

    def __init__(self, scale: float, action_size: int, environments: int, rng: np.random.Generator):
        self.scale, self.shape, self.rng = scale, (environments, action_size), rng

    def __call__(self) -> np.ndarray:
        return self.scale * self.rng.standard_normal(self.shape)

    def reset(self, mask: np.ndarray) -> None:
        """Nothing to reset (kept for the common interface)."""

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


class OrnsteinUhlenbeck:
    """Temporally correlated noise (see module docstring); one process per environment."""

    def __init__(self, scale: float, action_size: int, environments: int, rng: np.random.Generator,
                 theta: float = 0.15, dt: float = 0.01):
        if not 0 < theta * dt < 1:
            raise WorkbenchError(f"OU noise needs 0 < theta * dt < 1, got {theta * dt}")
        self.scale, self.theta, self.dt, self.rng = scale, theta, dt, rng
        self.state = np.zeros((environments, action_size))

    def __call__(self) -> np.ndarray:
        shocks = self.rng.standard_normal(self.state.shape)
        self.state = (self.state - self.theta * self.state * self.dt
                      + self.scale * np.sqrt(self.dt) * shocks)
        return self.state.copy()

    def reset(self, mask: np.ndarray) -> None:
        """Restart the processes of the environments where ``mask`` is True."""
        self.state[np.asarray(mask, dtype=bool)] = 0.0

    def stationary_variance(self) -> float:
        decay = 1.0 - self.theta * self.dt
        return self.scale ** 2 * self.dt / (1.0 - decay ** 2)

    def state_dict(self) -> dict:
        return {"state": self.state.copy()}

    def load_state_dict(self, state: dict) -> None:
        self.state = np.array(state["state"], dtype=float)


def make_noise(kind: str, scale: float, action_size: int, environments: int,
               rng: np.random.Generator, theta: float = 0.15, dt: float = 0.01):
    """``kind``: 'ou' or 'gaussian'."""
    if kind == "ou":
        return OrnsteinUhlenbeck(scale, action_size, environments, rng, theta, dt)
    if kind == "gaussian":
        return Gaussian(scale, action_size, environments, rng)
    raise WorkbenchError(f"unknown exploration noise {kind!r}; use ou or gaussian")

"""Differential extrinsic plasticity (DEP; Der & Martius 2015), as DEP-RL explores with it.

A DEP controller maps sensor values x (here each muscle's length, scaled to
[-1, 1] over its calibrated range) to actions y = tanh(kappa q / |q| + b),
q = C_n x, one controller per environment. Its matrix C is rebuilt every
step from the last ``tau`` steps of the sensors' history by the
differential Hebbian rule

    C = sum_s (M dx_s) dx_{s - delay}^T,     dx_s = x_s - x_{s-1},

with the inverse model M = -I (muscle shortening follows excitation), and
normalised row by row: C_n = kappa C / |rows of C M^T|. The bias b drifts
against the last action (rate ``bias_rate``, clipped to ±0.05, decaying by
0.1 % a step). So actions that moved the body are reinforced along the
directions the body itself moves: correlated, whole-body exploration
instead of uncorrelated noise.

As in DEP-RL's stochastic switching, the trainer acts with DEP until
updates start and afterwards hands DEP the actions for ``intervention_steps``
steps with probability ``intervention_probability`` per step; DEP keeps
learning from the sensors throughout. Defaults: DEP-RL's ostrich settings
(kappa 20, tau 8, delay 5, bias rate 0.03, 4-step interventions at 0.0004).
"""

from __future__ import annotations

from collections import deque

import numpy as np


class DEP:
    """One DEP controller per environment over ``sensors`` sensor values (module docstring)."""

    def __init__(self, sensors: int, environments: int, rng: np.random.Generator,
                 kappa: float = 20.0, tau: int = 8, delay: int = 5, bias_rate: float = 0.03,
                 intervention_steps: int = 4, intervention_probability: float = 0.0004):
        self.sensors, self.environments, self.rng = sensors, environments, rng
        self.kappa, self.tau, self.delay, self.bias_rate = kappa, tau, delay, bias_rate
        self.intervention_steps = intervention_steps
        self.intervention_probability = intervention_probability
        self.model = -np.eye(sensors)
        self.history: deque = deque(maxlen=tau + delay + 2)
        self.normalised = np.zeros((environments, sensors, sensors))
        self.bias = np.zeros((environments, sensors))
        self.last_action = np.zeros((environments, sensors))
        self.left = 0  # steps left of the current intervention

    def controller_matrix(self) -> np.ndarray:
        """C (environments, sensors, sensors) from the history (module docstring)."""
        x = list(self.history)
        matrix = np.zeros((self.environments, self.sensors, self.sensors))
        for s in range(2, min(len(x) - self.delay, self.tau)):  # the newest change left out
            change = x[-s] - x[-s - 1]
            earlier = x[-s - self.delay] - x[-s - self.delay - 1]
            matrix += np.einsum("ej,ek->ejk", change @ self.model.T, earlier)
        return matrix

    def learn(self) -> None:
        matrix = self.controller_matrix()
        response = np.einsum("ejk,mk->ejm", matrix, self.model)
        rows = np.linalg.norm(response, axis=-1, keepdims=True)
        self.normalised = self.kappa * matrix / (rows + 1e-12)
        self.bias -= np.clip(self.last_action * self.bias_rate, -0.05, 0.05) + 0.001 * self.bias

    def __call__(self, sensors: np.ndarray) -> np.ndarray:
        """DEP's actions (environments, sensors) in [-1, 1] for the sensor values now."""
        self.history.append(np.asarray(sensors, dtype=float).reshape(self.environments, -1))
        if len(self.history) > self.delay + 2:
            self.learn()
        q = np.einsum("ejk,ek->ej", self.normalised, self.history[-1])
        q = q / (np.linalg.norm(q, axis=-1, keepdims=True) + 1e-12)
        self.last_action = np.tanh(self.kappa * q + self.bias)
        return self.last_action.copy()

    def intervening(self) -> bool:
        """Whether DEP acts this step (after updates began): a running intervention, or a
        new one drawn with ``intervention_probability``."""
        if self.left == 0 and self.rng.uniform() < self.intervention_probability:
            self.left = self.intervention_steps
        if self.left:
            self.left -= 1
            return True
        return False

    def reset(self, mask: np.ndarray) -> None:
        """New episodes keep the controller (DEP-RL keeps learning across episodes)."""

    def state_dict(self) -> dict:
        return {"history": [x.copy() for x in self.history], "normalised": self.normalised.copy(),
                "bias": self.bias.copy(), "last_action": self.last_action.copy(),
                "left": self.left}

    def load_state_dict(self, state: dict) -> None:
        self.history.clear()
        self.history.extend(np.array(x) for x in state["history"])
        self.normalised, self.bias = np.array(state["normalised"]), np.array(state["bias"])
        self.last_action, self.left = np.array(state["last_action"]), int(state["left"])

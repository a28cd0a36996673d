"""An Environment whose episode ends, instead of the run crashing, on an unstable step.

MuJoCo flags a diverging simulation (NaN/Inf or huge accelerations); dm_control
raises ``PhysicsError`` for it. Here the step returns a final time step with
``unstable = True`` and no reward, the next step resets cleanly, and the count
is kept in ``unstable_steps`` and logged.
"""

from __future__ import annotations

import logging

import dm_env
import numpy as np
from dm_control.rl import control

log = logging.getLogger(__name__)


class UnstableTimeStep(dm_env.TimeStep):
    """The final time step of an episode cut short by an unstable simulation."""

    unstable = True


def is_unstable(timestep: dm_env.TimeStep) -> bool:
    """Whether ``timestep`` ended its episode because the simulation diverged."""
    return bool(getattr(timestep, "unstable", False))


class SafeEnvironment(control.Environment):
    """``control.Environment`` that survives unstable steps (see module docstring)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.unstable_steps = 0
        self._last_observation = None

    def reset(self):
        timestep = super().reset()
        self._last_observation = timestep.observation
        return timestep

    def step(self, action):
        try:
            timestep = super().step(action)
        except control.PhysicsError as error:
            self.unstable_steps += 1
            log.warning("unstable simulation, episode ended (%d so far): %s",
                        self.unstable_steps, error)
            self._reset_next_step = True
            observation = {k: np.nan_to_num(np.asarray(v), nan=0.0, posinf=0.0, neginf=0.0)
                           for k, v in (self._last_observation or {}).items()}
            return UnstableTimeStep(dm_env.StepType.LAST, 0.0, 0.0, observation)
        self._last_observation = timestep.observation
        return timestep

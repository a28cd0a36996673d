"""Residual root forces (Yuan & Kitani 2020's residual force control) as extra actions.

With ``RootResidual(force_bw > 0)``, a task's action gains 6 entries after
the actuators': a force (3) and a torque (3) on the root body, applied at its
centre of mass in the world frame (MuJoCo's ``xfrc_applied``). Action a in
[-1, 1] gives a force of a x ``force_bw`` x body weight (N, total mass x |g|)
and a torque of a x ``force_bw`` x body weight x h (N m), h the whole body's
centre-of-mass height at the model's reference pose (``qpos0``): static
optimisation's units for residuals (body weights, body weight x COM height).
The bound shrinks linearly to 0 over ``anneal_steps`` control steps of the
environment (0: it stays); ``start_step`` is where the schedule starts (a
resumed run's steps per environment). The reward loses ``cost`` x the mean
square of the six residual actions, whatever the bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.errors import WorkbenchError

ACTIONS = 6
"""Residual actions: force x, y, z then torque x, y, z (world frame)."""


@dataclass
class RootResidual:
    """Bounded, penalised forces and torques at the root (see module docstring)."""

    force_bw: float = 0.0
    cost: float = 0.0
    anneal_steps: int = 0
    start_step: int = 0

    def __post_init__(self):
        for name in ("force_bw", "cost"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise WorkbenchError(f"residual {name} must be a finite number >= 0, got {value!r}")
        for name in ("anneal_steps", "start_step"):
            if not isinstance(getattr(self, name), (int, np.integer)) or getattr(self, name) < 0:
                raise WorkbenchError(f"residual {name} must be an integer >= 0, got "
                                     f"{getattr(self, name)!r}")
        self.steps, self._scales = int(self.start_step), None

    @property
    def active(self) -> bool:
        return self.force_bw > 0

    def bound_bw(self) -> float:
        """The force bound now, body weights."""
        if not self.anneal_steps:
            return self.force_bw
        return self.force_bw * max(0.0, 1.0 - self.steps / self.anneal_steps)

    def scales(self, physics) -> np.ndarray:
        """Newtons and newton metres per unit action at bound 1 body weight, (6,)."""
        if self._scales is None:
            model = physics.model.ptr
            data = mujoco.MjData(model)
            mujoco.mj_forward(model, data)
            weight = float(mujoco.mj_getTotalmass(model) * np.linalg.norm(model.opt.gravity))
            up = -model.opt.gravity / np.linalg.norm(model.opt.gravity)
            height = float(data.subtree_com[0] @ up)
            self._scales = np.r_[np.full(3, weight), np.full(3, weight * height)]
        return self._scales

    def apply(self, physics, root_body: str, actions: np.ndarray) -> np.ndarray:
        """Put the wrench of ``actions`` (6,) on ``root_body``; returns it (N, N m)."""
        wrench = np.clip(actions, -1.0, 1.0) * self.bound_bw() * self.scales(physics)
        physics.named.data.xfrc_applied[root_body] = wrench
        self.steps += 1
        return wrench

    def penalty(self, actions: np.ndarray | None) -> float:
        """``cost`` x mean square of the residual actions (0 before the first step)."""
        if actions is None or not self.cost:
            return 0.0
        return float(self.cost * np.mean(np.square(np.clip(actions, -1.0, 1.0))))


def residual_options(force_bw: float = 0.0, cost: float = 0.0, anneal_steps: int = 0,
                     start_step: int = 0) -> RootResidual | None:
    """A :class:`RootResidual` for the tasks' keyword arguments, or None when off."""
    if not force_bw and not cost and not anneal_steps:
        return None
    return RootResidual(force_bw, cost, anneal_steps, start_step)

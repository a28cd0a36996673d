"""Muscle activation dynamics and activation weights for static optimisation.

MuJoCo's muscle activation obeys da/dt = (u - a) / tau(u, a) with
tau = tau_act (0.5 + 1.5 a) while rising and tau_deact / (0.5 + 1.5 a) while
falling (u the excitation in [0, 1]). Times in s, lengths in m, forces in N.
"""

from __future__ import annotations

import mujoco
import numpy as np


def excitations_from_activations(activations: np.ndarray, timestep: float,
                                 tau_act: np.ndarray, tau_deact: np.ndarray) -> np.ndarray:
    """Invert MuJoCo's muscle activation dynamics (no smoothing): u = a + da/dt * tau(u, a)."""
    rate = np.gradient(activations, timestep, axis=0)
    scale = 0.5 + 1.5 * np.clip(activations, 0, 1)
    tau = np.where(rate >= 0, tau_act * scale, tau_deact / scale)
    return np.clip(activations + rate * tau, 0.0, 1.0)


def volume_weights(model: mujoco.MjModel, muscles: np.ndarray) -> np.ndarray:
    """w_i = V_i / mean(V) with V_i ∝ F_max,i L0_i (N m: PCSA × L0 at a common specific
    tension); L0 is MuJoCo's (length-range span / range span)."""
    prm, lengths = model.actuator_gainprm[muscles], model.actuator_lengthrange[muscles]
    force = np.where(prm[:, 2] > 0, prm[:, 2], prm[:, 3] / np.maximum(model.actuator_acc0[muscles],
                                                                       1e-12))
    optimal = (lengths[:, 1] - lengths[:, 0]) / (prm[:, 1] - prm[:, 0])
    volume = force * optimal
    return volume / volume.mean()


ACTIVATION_SUBSTEPS = 20
"""Sub-steps of one clip step in :func:`activation_after` (the time constant follows the
activation, as in MuJoCo's integration; 20 agree with MuJoCo at 1e-4 s steps to ~1e-3)."""


def activation_after(previous: np.ndarray, excitation, timestep: float, tau_act: np.ndarray,
                     tau_deact: np.ndarray) -> np.ndarray:
    """Activation after ``timestep`` under a held ``excitation`` from ``previous``: MuJoCo's
    da/dt = (u - a) / tau(u, a), tau = tau_act (0.5 + 1.5 a) rising, tau_deact / (0.5 + 1.5 a)
    falling, integrated in exact exponential sub-steps."""
    a, u = np.array(previous, float), np.broadcast_to(excitation, np.shape(previous))
    h = timestep / ACTIVATION_SUBSTEPS
    for _ in range(ACTIVATION_SUBSTEPS):
        scale = 0.5 + 1.5 * np.clip(a, 0, 1)
        tau = np.where(u > a, tau_act * scale, tau_deact / scale)
        a = u + (a - u) * np.exp(-h / tau)
    return a


def activation_bounds(previous, timestep, tau_act, tau_deact) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest activations one step can reach from ``previous`` (excitation 0 / 1)."""
    return (activation_after(previous, 0.0, timestep, tau_act, tau_deact),
            activation_after(previous, 1.0, timestep, tau_act, tau_deact))


def excitations_through_steps(activations: np.ndarray, timestep: float, tau_act: np.ndarray,
                              tau_deact: np.ndarray, iterations: int = 40) -> np.ndarray:
    """The excitations that, held over each step, take ``activations[t-1]`` to
    ``activations[t]`` under :func:`activation_after` (bisection; the first frame's excitation
    is its activation)."""
    excitations = activations.copy()
    for t in range(1, len(activations)):
        low, high = np.zeros(activations.shape[1]), np.ones(activations.shape[1])
        for _ in range(iterations):
            middle = 0.5 * (low + high)
            reached = activation_after(activations[t - 1], middle, timestep, tau_act, tau_deact)
            above = reached > activations[t]
            high, low = np.where(above, middle, high), np.where(above, low, middle)
        excitations[t] = 0.5 * (low + high)
    return excitations

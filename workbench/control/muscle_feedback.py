"""Muscle-length actions: target lengths turned into excitations by a feedback law.

With the ``muscle_length`` action space each muscle's action a in [-1, 1]
sets a target length within its calibrated range (MuJoCo's
``actuator_lengthrange`` [lo, hi], m): l* = lo + (a + 1) / 2 (hi - lo). The
``reference`` action space of the tracking task sets l* = l_ref + a x
``reference_span`` x (hi - lo) around the clip's own muscle length l_ref at
the next frame, and damps towards the clip's muscle velocity v_ref. The
tension asked of a muscle of peak force F0 (N, ``gainprm[2]``) at length l
(m) and velocity v (m/s) is

    T* = F0 x max(0, stiffness x (l - l*) + damping x (v - v_ref))

(``stiffness`` in N per m and ``damping`` in N per m/s, both per newton of
peak force), and the excitation is the activation at which MuJoCo's own
muscle model gives that tension now: e = (-T* - bias) / gain, clipped to
[0, 1], with gain = ``mju_muscleGain`` (N per unit activation, negative:
muscles pull) and bias = ``mju_muscleBias`` (passive force, N) at (l, v).
Excitations are set once per control step; activation dynamics then follow
them as for any excitation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.errors import WorkbenchError

ACTION_SPACES = ("excitation", "muscle_length", "reference", "feedforward")
"""What a muscle task's actions mean (``reference`` and ``feedforward``: tracking only;
``feedforward``: ``workbench.control.feedforward``)."""


@dataclass(frozen=True)
class LengthFeedback:
    """The feedback law's gains, per newton of each muscle's peak force (module docstring).
    Defaults: full tension at 5 cm of length error (a quarter of a typical leg muscle's
    range), and a damping time constant of 0.05 s (two control steps)."""

    stiffness_per_m: float = 20.0
    damping_per_m_s: float = 1.0
    reference_span: float = 0.25

    def __post_init__(self):
        for name in ("stiffness_per_m", "damping_per_m_s", "reference_span"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise WorkbenchError(f"{name} must be a finite number >= 0, got {value!r}")

    def tensions(self, model, data, muscles: np.ndarray, targets: np.ndarray,
                 reference_velocities: np.ndarray | None = None) -> np.ndarray:
        """T* (N) of the ``muscles`` (actuator ids) for target lengths ``targets`` (m)."""
        velocity = data.actuator_velocity[muscles]
        if reference_velocities is not None:
            velocity = velocity - reference_velocities
        drive = self.stiffness_per_m * (data.actuator_length[muscles] - targets) \
            + self.damping_per_m_s * velocity
        return model.actuator_gainprm[muscles, 2] * np.maximum(drive, 0.0)

    def excitations(self, model, data, muscles: np.ndarray, targets: np.ndarray,
                    reference_velocities: np.ndarray | None = None) -> np.ndarray:
        """Excitations in [0, 1] that make MuJoCo's muscles pull with T* now."""
        tension = self.tensions(model, data, muscles, targets, reference_velocities)
        gain, bias = muscle_gain_and_bias(model, data, muscles)
        with np.errstate(divide="ignore", invalid="ignore"):
            activation = np.where(gain < 0, (-tension - bias) / gain, 0.0)
        return np.clip(np.nan_to_num(activation), 0.0, 1.0)


def muscle_gain_and_bias(model, data, muscles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's active gain (N per unit activation) and passive bias (N) of each muscle at its
    current length and velocity: actuator force = gain x activation + bias."""
    gain, bias = np.empty(len(muscles)), np.empty(len(muscles))
    for row, actuator in enumerate(muscles):
        length, velocity = data.actuator_length[actuator], data.actuator_velocity[actuator]
        lengthrange, acc0 = model.actuator_lengthrange[actuator], model.actuator_acc0[actuator]
        gain[row] = mujoco.mju_muscleGain(length, velocity, lengthrange, acc0,
                                          model.actuator_gainprm[actuator, :9])
        bias[row] = mujoco.mju_muscleBias(length, lengthrange, acc0,
                                          model.actuator_biasprm[actuator, :9])
    return gain, bias


def target_lengths(model, muscles: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """l* = lo + (a + 1) / 2 (hi - lo) within each muscle's ``actuator_lengthrange`` (m)."""
    low, high = model.actuator_lengthrange[muscles].T
    return low + (np.clip(actions, -1.0, 1.0) + 1.0) / 2.0 * (high - low)

"""Policy actions to actuator controls.

Policies act in [-1, 1] on every actuator. For muscles, whose excitation
MuJoCo keeps in [0, 1]:

- ``affine`` (default): excitation = (action + 1) / 2, so the whole policy
  range is used;
- ``published``: excitation = action, negatives clamped to 0, as the
  published OstrichRL tasks did (their ``ctrlrange="-1 1"`` muscles ignored
  negative controls), for comparison with published results.

Motors (``legs-torque``) take the action as it is (control range [-1, 1]).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

Mapping = Literal["affine", "published"]


def to_controls(action: np.ndarray, muscles: np.ndarray, mapping: Mapping = "affine") -> np.ndarray:
    """Controls for ``action`` in [-1, 1]; ``muscles`` marks muscle actuators (bool mask)."""
    action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    controls = action.copy()
    if mapping == "affine":
        controls[muscles] = (action[muscles] + 1.0) / 2.0
    elif mapping == "published":
        controls[muscles] = np.maximum(action[muscles], 0.0)
    else:
        raise ValueError(f"unknown action mapping {mapping!r}; use 'affine' or 'published'")
    return controls

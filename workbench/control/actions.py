"""Policy actions to actuator controls.

Policies act in [-1, 1] on every actuator. For muscles, whose excitation
MuJoCo keeps in [0, 1]:

- ``affine`` (default): excitation = (action + 1) / 2, so the whole policy
  range is used;
- ``published``: excitation = action, negatives clamped to 0, as the
  published OstrichRL tasks did (their ``ctrlrange="-1 1"`` muscles ignored
  negative controls), for comparison with published results.

Motors: ``affine`` maps [-1, 1] onto each motor's control range (identity
for ``legs-torque``'s [-1, 1]; Cassie's motors span ±0.9 to ±12.2); ``published`` passes
the action as it is.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from workbench.errors import WorkbenchError

Mapping = Literal["affine", "published"]


def to_controls(action: np.ndarray, muscles: np.ndarray, mapping: Mapping = "affine",
                ctrlrange: np.ndarray | None = None) -> np.ndarray:
    """Controls for ``action`` in [-1, 1]; ``muscles`` marks muscle actuators (bool mask).

    ``ctrlrange`` (nu, 2): the motors' control ranges for the ``affine`` mapping
    (default: [-1, 1]).
    """
    action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    controls = action.copy()
    if mapping == "affine":
        controls[muscles] = (action[muscles] + 1.0) / 2.0
        if ctrlrange is not None:
            motors = ~np.asarray(muscles)
            low, high = np.asarray(ctrlrange, dtype=float)[motors].T
            controls[motors] = low + (action[motors] + 1.0) / 2.0 * (high - low)
    elif mapping == "published":
        controls[muscles] = np.maximum(action[muscles], 0.0)
    else:
        raise WorkbenchError(f"unknown action mapping {mapping!r}; use 'affine' or 'published'")
    return controls

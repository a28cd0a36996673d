"""MuJoCo's own length-range method (``mj_setLengthRange``), for comparison.

It simulates the whole model while pushing each actuator in turn, which on
the ostrich is slow (seconds per muscle) and often fails; failures are
recorded, not raised.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import mujoco


@dataclass
class BuiltinRange:
    muscle: str
    min_length_m: float
    max_length_m: float
    seconds: float
    error: str
    """Empty when MuJoCo returned a valid range."""


def builtin_length_range(model: mujoco.MjModel, actuator: int) -> BuiltinRange:
    """Run ``mj_setLengthRange`` with MuJoCo's default options on one actuator.

    Works on a copy of ``model``; MuJoCo's warnings about instability are
    expected here and say nothing about the model in normal use.
    """
    scratch = copy.deepcopy(model)
    data = mujoco.MjData(scratch)
    options = mujoco.MjSpec().compiler.LRopt
    options.useexisting = 0
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
    start = time.perf_counter()
    try:
        mujoco.mj_setLengthRange(scratch, data, actuator, options)
        low, high = (float(v) for v in scratch.actuator_lengthrange[actuator])
        error = "" if high > low else f"inverted range ({low:.4f}, {high:.4f})"
    except Exception as failure:  # MuJoCo raises a plain Exception subclass
        low = high = math.nan
        error = " ".join(str(failure).split())
    return BuiltinRange(name, low, high, time.perf_counter() - start, error)

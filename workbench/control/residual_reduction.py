"""Residual reduction in the spirit of OpenSim's RRA: a root trajectory that the ground forces
can carry.

Static optimisation needs root residuals r (6 generalised forces on the root's
three slides and three hinges) where the motion's accelerations cannot come from
gravity, the muscles and the ground: in flight no horizontal force exists, and
marker noise puts accelerations where no foot is down. Each pass solves static
optimisation, then changes only the root's translational accelerations by
Δq̈ = −H_tt⁻¹ r_t (H_tt the slides' block of the joint-space inertia matrix at
each frame), which cancels the residual force if the rest of the solution stays, and turns Δq̈ into a root
trajectory change by a regularised double integration that follows it above
``CUTOFF_HZ`` and leaves slower drift alone, so the bird keeps its average
position, heading and speed. Joint angles are not
touched. Each pass's residuals and the root change are reported; a pass that
does not lower the median residual force is undone and ends the reduction (on
clips of about a second, shorter than the 2 s the cutoff leaves alone, passes can
move the root by decimetres and raise the residuals). A clip in which no foot is
ever in stance gets no pass: no ground force exists to agree with, and passes moved
such clips' roots by 1–2 m, letting the bird fall. Stance is detected once, on the clip as
given, and held in every pass: detected again on a moved clip, a sinking root invented
contact (clip 0026: stance frames per foot went from 65/8 to 36/36 as the root sank 2 m).

The trunk's mass and centre of mass are left as tabulated: with ground forces as
unknowns of the optimisation they are not identifiable from the motion alone
(they are, where force-plate data are given).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from workbench.control.static_optimization import (ROOT_DOFS, StaticOptimizationResult,
                                                   static_optimization)
from workbench.kinematics import up_direction
from workbench.mocap.clips import Clip


@dataclass
class ResidualReduction:
    """The adjusted clip, the static optimisation on it and each pass's figures."""

    clip: Clip
    result: StaticOptimizationResult
    passes: pd.DataFrame
    """pass, median/95th-percentile root residual force (body weights), median residual
    moment (body weight × COM height), largest root shift so far (m, rad), and whether the
    pass was kept (it lowered the median residual force)."""
    root_shift: np.ndarray
    """(frames, 6) change of the root's qpos (m for slides, rad for hinges)."""
    first: StaticOptimizationResult | None = None
    """Static optimisation of the clip as given (pass 0)."""
    note: str = ""
    """Why no pass was made, where none was."""


TRANSLATIONS = 3
"""Root dofs a pass changes: the three slides. Changing the three root rotations as well
(dofs = 6) halved the median residual moment on ``cyclic`` but turned the trunk by up to 35°
and raised the 95th-percentile force: rotations are left as measured."""
CUTOFF_HZ = 0.5
"""Slowest root motion a pass may change: slower drifts (periods over 2 s, several strides)
belong to the measured trajectory and stay."""


NO_STANCE = ("no foot is in stance in any frame, so no ground force can carry the motion; "
             "moving the root would only let the bird fall (metres on such clips): no pass made")


def smooth_double_integral(acceleration: np.ndarray, timestep: float,
                           cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Positions x (frames, k) whose second differences follow ``acceleration``:
    minimise |D2 x - a|^2 + w^4 |x|^2 with w = 2 pi cutoff, so components faster than the
    cutoff are followed and slower ones (drift) are not."""
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    frames = len(acceleration)
    second = sparse.diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(frames - 2, frames)) / timestep ** 2
    penalty = (2 * np.pi * cutoff_hz) ** 4
    system = (second.T @ second + penalty * sparse.eye(frames)).tocsc()
    return np.column_stack([spsolve(system, second.T @ column[1:-1])
                            for column in acceleration.T])


def root_acceleration_change(model: mujoco.MjModel, qpos: np.ndarray, residuals: np.ndarray,
                             dofs: int = TRANSLATIONS) -> np.ndarray:
    """(frames, 6) Δq̈ = −H⁻¹ r over the first ``dofs`` root dofs (H their block of the
    joint-space inertia matrix) at each frame's pose; zero for the other root dofs."""
    data, change = mujoco.MjData(model), np.zeros_like(residuals)
    full = np.zeros((model.nv, model.nv))
    for frame, (pose, residual) in enumerate(zip(qpos, residuals)):
        data.qpos[:] = pose
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fullM(model, data, full)
        change[frame, :dofs] = -np.linalg.solve(full[:dofs, :dofs], residual[:dofs])
    return change


def _figures(model, result: StaticOptimizationResult, shift: np.ndarray, number: int) -> dict:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    height = float(data.subtree_com[0] @ up_direction(model))
    force = np.linalg.norm(result.residuals[:, :3], axis=1) / weight
    moment = np.linalg.norm(result.residuals[:, 3:ROOT_DOFS], axis=1) / (weight * height)
    return {"pass": number, "residual_force_median_bw": float(np.median(force)),
            "residual_force_p95_bw": float(np.percentile(force, 95)),
            "residual_moment_median_bw_h": float(np.median(moment)),
            "root_shift_max_m": float(np.abs(shift[:, :3]).max()),
            "root_shift_max_rad": float(np.abs(shift[:, 3:ROOT_DOFS]).max())}


def bounded_step(shift: np.ndarray, step: np.ndarray,
                 bound_m: float | None) -> tuple[np.ndarray, float]:
    """``shift + a * step`` with the largest ``a`` in [0, 1] that keeps every root translation
    within ``bound_m`` (m) of the clip's (None: no bound, ``a`` = 1); and ``a``."""
    if bound_m is None:
        return shift + step, 1.0
    current, change = shift[:, :TRANSLATIONS], step[:, :TRANSLATIONS]
    moving = np.abs(change) > 0
    limits = (bound_m - current[moving] * np.sign(change[moving])) / np.abs(change[moving])
    fraction = float(np.clip(limits.min(initial=1.0), 0.0, 1.0))
    return shift + fraction * step, fraction


def reduce_residuals(model: mujoco.MjModel, clip: Clip, passes: int = 3, progress=None,
                     max_root_shift_m: float | None = None, **options) -> ResidualReduction:
    """``passes`` rounds of static optimisation and root-trajectory change (module docstring);
    ``options`` go to :func:`static_optimization`. Pass 0 is the clip as given.
    ``max_root_shift_m``: no root translation moves further than this from the clip's (m; a
    pass's change is scaled down to stay within it; Hicks et al. 2015 accept RRA changes of
    about 0.02 m); None: no bound."""
    from workbench.mocap.clips import with_qpos

    shift = np.zeros((clip.frames, ROOT_DOFS))
    current, rows = clip, []
    result = first = static_optimization(model, current, progress=progress, **options)
    rows.append(dict(_figures(model, result, shift, 0), kept=True))
    if not first.stance.any():
        table = pd.DataFrame(rows)
        table.attrs["note"] = NO_STANCE  # for whoever prints the table
        return ResidualReduction(clip, result, table, shift, first, NO_STANCE)
    for number in range(1, passes + 1):
        acceleration = root_acceleration_change(model, result.qpos, result.residuals)
        trial, fraction = bounded_step(shift, smooth_double_integral(acceleration,
                                                                     clip.timestep_s),
                                       max_root_shift_m)
        if fraction == 0.0:  # the bound is reached: nothing left to change
            break
        qpos = clip.qpos.copy()
        qpos[:, :ROOT_DOFS] += trial
        moved = with_qpos(model, dataclasses.replace(clip, name=f"{clip.name}_rra"), qpos)
        attempt = static_optimization(model, moved, progress=progress, stance=first.stance,
                                      **options)
        row = _figures(model, attempt, trial, number)
        row["kept"] = row["residual_force_median_bw"] < rows[-1]["residual_force_median_bw"]
        rows.append(row)
        if not row["kept"]:  # a pass that does not lower the median residual is undone
            break
        shift, current, result = trial, moved, attempt
    return ResidualReduction(current, result, pd.DataFrame(rows), shift, first)

"""Cyclic clips: a section of a clip repeated, joined smoothly (``ostrich-mocap cyclic``).

The paper made ``cyclic`` by repeating the middle of one running clip and
smoothing the joins. Here the section's frames ``start`` … ``stop`` (``stop``
exclusive: the frame after the section, where the next repeat begins) are made
periodic: the forward root translation advances by the section's displacement each repeat
(``root_x`` where the model has one, else the slide joint that moves furthest over the
section, e.g. an OpenSim model's ``pelvis_tx``), every other joint gets a linear ramp over the section
that removes its mismatch at the join, q(stop) = q(start). The repeats are then
joined C1-continuously: over ``blend`` frames on each side of every join the
positions are replaced by the cubic Hermite curve that meets the positions and
velocities on both sides. Velocities are the derivative of the result (central
differences). Units as the clip's (m, rad, s).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.clips import Clip, with_qpos
from workbench.errors import WorkbenchError

FORWARD = "root_x"
"""The ostrich's forward root translation."""


@dataclass
class Joins:
    """How far the raw repeats part at a join, and the result's worst step there."""

    position_mismatch: float
    """Largest |q(stop) - q(start)| over joints before the ramp (m or rad; root_x excluded)."""
    velocity_mismatch: float
    """Largest |q'(stop) - q'(start)| over joints (m/s or rad/s) before blending."""
    joined_acceleration_ratio: float
    """Largest |q''| within the blends over the largest |q''| elsewhere in the result."""


def _hermite(q0, v0, q1, v1, frames: int, timestep: float) -> np.ndarray:
    """``frames`` + 1 positions from (q0, v0) to (q1, v1) (cubic Hermite, per column)."""
    s = np.linspace(0.0, 1.0, frames + 1)[:, None]
    duration = frames * timestep
    return ((2 * s ** 3 - 3 * s ** 2 + 1) * q0 + (s ** 3 - 2 * s ** 2 + s) * duration * v0
            + (-2 * s ** 3 + 3 * s ** 2) * q1 + (s ** 3 - s ** 2) * duration * v1)


def forward_joint(clip: Clip, displacement: np.ndarray) -> int | None:
    """Index of the clip's forward root translation: ``root_x`` where the clip has it, else the
    root translation (one of the first three joints, named ``*_tx``, ``*_ty`` or ``*_tz`` as
    OpenSim's are) with the largest ``displacement`` (m) over the section; None: neither."""
    if FORWARD in clip.joint_names:
        return clip.joint_names.index(FORWARD)
    slides = [index for index, name in enumerate(clip.joint_names[:3])
              if name.endswith(("_tx", "_ty", "_tz"))]
    if not slides:
        return None
    return max(slides, key=lambda index: abs(displacement[index]))


def cyclic_qpos(clip: Clip, start: int, stop: int, repeats: int = 4,
                blend: int = 4) -> tuple[np.ndarray, Joins]:
    """The cyclic joint positions (repeats x (stop - start) frames) and the join figures."""
    if not 0 <= start < stop < clip.frames:
        raise WorkbenchError(f"--frames {start}:{stop} must lie within 0:{clip.frames - 1} "
                             "(stop is the frame after the section)")
    length = stop - start
    if length < 4 * blend or repeats < 1:
        raise WorkbenchError(f"the section needs at least {4 * blend} frames and one repeat, got "
                             f"{length} frames and {repeats} repeats")
    dt, section = clip.timestep_s, clip.qpos[start:stop + 1]
    mismatch = section[-1] - section[0]
    forward = forward_joint(clip, mismatch)
    advance = np.zeros_like(mismatch)
    if forward is not None:
        advance[forward] = mismatch[forward]
    ramp = np.linspace(0.0, 1.0, length + 1)[:, None] * (mismatch - advance)
    periodic = (section - ramp)[:-1]
    velocity = np.gradient(clip.qpos, dt, axis=0)
    others = [j for j in range(len(mismatch)) if j != forward]
    qpos = np.concatenate([periodic + k * advance for k in range(repeats)])
    smooth = np.gradient(qpos, dt, axis=0)
    for join in range(length, repeats * length, length):
        a, b = join - blend, join + blend
        qpos[a:b + 1] = _hermite(qpos[a], smooth[a], qpos[b], smooth[b], 2 * blend, dt)
    acceleration = np.abs(np.gradient(np.gradient(qpos, dt, axis=0), dt, axis=0))
    near = np.zeros(len(qpos), dtype=bool)
    for join in range(length, repeats * length, length):
        near[join - blend:join + blend + 1] = True
    ratio = acceleration[near].max() / acceleration[~near].max() if near.any() else 1.0
    return qpos, Joins(float(np.abs(mismatch[others]).max()),
                       float(np.abs(velocity[stop] - velocity[start])[others].max()),
                       float(ratio))


def cyclic_clip(model: mujoco.MjModel, clip: Clip, start: int, stop: int, repeats: int = 4,
                blend: int = 4, name: str | None = None) -> tuple[Clip, Joins]:
    """A cyclic clip of ``model`` from ``clip``'s frames ``start:stop`` (module docstring)."""
    qpos, joins = cyclic_qpos(clip, start, stop, repeats, blend)
    template = dataclasses.replace(clip, name=name or f"{clip.name}_cyclic", qpos=qpos,
                                   qvel=np.zeros_like(qpos), xipos=np.zeros((len(qpos),) +
                                                                             clip.xipos.shape[1:]),
                                   ximat=np.zeros((len(qpos),) + clip.ximat.shape[1:]))
    return with_qpos(model, template, qpos), joins

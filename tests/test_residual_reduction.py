"""Residual reduction: the regularised double integration by hand, and a pass on a clip segment
lowering the root residual force while joint angles and root rotations stay as measured."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from workbench.control.residual_reduction import reduce_residuals, smooth_double_integral
from workbench.mocap import load_clip


def test_fast_motion_is_followed_and_slow_drift_is_not():
    """x = A sin(w t) has x'' = -A w^2 sin(w t): at 2 Hz (above the 0.5 Hz cutoff) the
    integral recovers x to within the filter's w^4 / (w^4 + w_c^4) = 0.996; a 0.05 Hz component
    of the same acceleration amplitude gives back almost nothing of its 10 m swing."""
    dt, time = 0.025, np.arange(800) * 0.025
    fast = 2 * np.pi * 2.0
    acceleration = -0.01 * fast ** 2 * np.sin(fast * time)
    recovered = smooth_double_integral(acceleration[:, None], dt)[:, 0]
    middle = slice(100, -100)
    assert recovered[middle] == pytest.approx(0.01 * np.sin(fast * time[middle]), abs=4e-4)
    slow = 2 * np.pi * 0.05
    drift = smooth_double_integral((-0.01 * fast ** 2 * np.sin(slow * time))[:, None], dt)
    assert np.abs(drift).max() < 0.02 * 0.01 * fast ** 2 / slow ** 2


def test_a_pass_lowers_the_residual_and_moves_only_the_root_translation(models):
    clip = load_clip("cyclic")
    segment = dataclasses.replace(clip, qpos=clip.qpos[:120], qvel=clip.qvel[:120],
                                  xipos=clip.xipos[:120], ximat=clip.ximat[:120])
    reduced = reduce_residuals(models["full"], segment, passes=1)
    before, after = reduced.passes.residual_force_median_bw
    assert after < 0.8 * before and reduced.passes.kept.all()  # measured 0.094 -> 0.065 BW
    assert np.array_equal(reduced.clip.qpos[:, 3:], segment.qpos[:, 3:])  # rotations, joints
    assert np.abs(reduced.root_shift[:, :3]).max() < 0.1
    assert reduced.clip.xipos.shape == segment.xipos.shape
    assert np.array_equal(reduced.result.stance, reduced.first.stance)  # held, not re-detected


def test_a_given_stance_replaces_the_thresholds(models):
    """``stance=`` says which feet are down: the cyclic segment lifted 0.5 m (no foot below the
    thresholds) with the stance of the segment as measured gets ground forces exactly in those
    frames; a wrong shape is refused."""
    from workbench.control.static_optimization import static_optimization

    clip = load_clip("cyclic")
    part = dict(qpos=clip.qpos[:60], qvel=clip.qvel[:60], xipos=clip.xipos[:60],
                ximat=clip.ximat[:60])
    measured = static_optimization(models["full"], dataclasses.replace(clip, **part))
    assert measured.stance.any() and not measured.stance.all()
    qpos = part["qpos"].copy()
    qpos[:, 2] += 0.5
    lifted = dataclasses.replace(clip, **{**part, "qpos": qpos})
    held = static_optimization(models["full"], lifted, stance=measured.stance)
    assert np.array_equal(held.stance, measured.stance)
    pushed = np.linalg.norm(held.contact_forces, axis=2) > 1.0
    assert pushed.any() and not (pushed & ~measured.stance).any()
    with pytest.raises(ValueError, match="stance must have shape"):
        static_optimization(models["full"], lifted, stance=measured.stance[:10])


def test_a_clip_that_never_touches_the_floor_gets_no_pass(models):
    """The cyclic segment lifted 1 m: no foot is ever in stance, so no ground force could carry
    the motion; the reduction makes no pass and leaves the root where it was, saying why
    (passes moved the roots of such published clips by 1-2 m)."""
    clip = load_clip("cyclic")
    qpos = clip.qpos[:40].copy()
    qpos[:, 2] += 1.0  # root_z, the vertical slide
    lifted = dataclasses.replace(clip, qpos=qpos, qvel=clip.qvel[:40], xipos=clip.xipos[:40] +
                                 np.array([0.0, 0.0, 1.0]), ximat=clip.ximat[:40])
    reduced = reduce_residuals(models["full"], lifted, passes=2)
    assert not reduced.first.stance.any()
    assert len(reduced.passes) == 1 and "no pass" in reduced.note
    assert reduced.passes.attrs["note"] == reduced.note
    assert not reduced.root_shift.any() and np.array_equal(reduced.clip.qpos, qpos)


def test_a_root_shift_bound_is_kept():
    """``bounded_step`` by hand: the step is scaled by the largest fraction keeping every root
    translation within the bound (here 0.5 of it), rotations follow the same fraction, and
    no bound takes the whole step."""
    from workbench.control.residual_reduction import bounded_step

    shift = np.zeros((3, 6))
    shift[0, 0] = 0.01
    step = np.zeros((3, 6))
    step[0, 0], step[1, 2], step[2, 1] = 0.02, -0.01, 0.004
    moved, fraction = bounded_step(shift, step, 0.02)
    assert fraction == pytest.approx(0.5)
    assert np.abs(moved[:, :3]).max() == pytest.approx(0.02)
    assert np.allclose(moved, shift + 0.5 * step)
    assert bounded_step(shift, step, None)[1] == 1.0
    assert bounded_step(shift + step * 0.5, step, 0.02)[1] == 0.0


def test_reduction_within_a_root_shift_bound(models):
    """On the cyclic segment the unbounded pass moves the root by more than 5 mm; bounded to
    5 mm it stays within it and still lowers the residual."""
    clip = load_clip("cyclic")
    segment = dataclasses.replace(clip, qpos=clip.qpos[:120], qvel=clip.qvel[:120],
                                  xipos=clip.xipos[:120], ximat=clip.ximat[:120])
    free = reduce_residuals(models["full"], segment, passes=1)
    assert np.abs(free.root_shift[:, :3]).max() > 0.005
    bounded = reduce_residuals(models["full"], segment, passes=1, max_root_shift_m=0.005)
    assert np.abs(bounded.root_shift[:, :3]).max() <= 0.005 + 1e-12
    before, after = bounded.passes.residual_force_median_bw
    assert after < before and bounded.passes.kept.all()

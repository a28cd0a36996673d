"""Residual reduction: the linearised root balance against MuJoCo's inverse dynamics, the
per-frame ground force and the bounded root change on made-up problems, and passes on a clip
segment lowering the root residuals within their bounds while the joints stay as measured."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from tests.conftest import mujoco_root_rows
from workbench.inverse.residual_reduction import reduce_residuals, root_change
from workbench.inverse.root_problem import RootProblem, frame_residuals, root_problem
from workbench.mocap import load_clip


def _segment(frames: int = 120):
    clip = load_clip("cyclic")
    return dataclasses.replace(clip, qpos=clip.qpos[:frames], qvel=clip.qvel[:frames],
                               xipos=clip.xipos[:frames], ximat=clip.ximat[:frames])


def _moved(model, clip, change):
    from workbench.clips import with_qpos

    qpos = clip.qpos.copy()
    qpos[:, :6] += change
    return with_qpos(model, clip, qpos)


def test_the_linearised_root_balance_is_mujocos_after_a_translation(models):
    """The bias plus H (S delta) equals MuJoCo's inverse dynamics of the clip moved by delta:
    to rounding for a translation (1 cm at 3 Hz), within 3 % of the change for a 1 degree turn
    (its gravity and velocity terms are left to the next pass)."""
    model, clip = models["full"], _segment(60)
    stance = np.zeros((clip.frames, 2), dtype=bool)
    problem = root_problem(model, clip, stance)
    time = np.arange(clip.frames) * clip.timestep_s
    wave = np.sin(2 * np.pi * 3.0 * time)
    for change, tolerance in (((0.01, 0.0, 0.006, 0, 0, 0), 1e-7),
                              ((0, 0, 0, 0.0, np.deg2rad(1.0), 0.0), 0.03)):
        delta = wave[:, None] * np.array(change)
        predicted = frame_residuals(problem, delta) / problem.scale
        measured = mujoco_root_rows(model, _moved(model, clip, delta))
        before = problem.bias / problem.scale
        error = np.abs(predicted - measured).max()
        assert error <= tolerance * np.abs(measured - before).max() + 1e-6


def test_each_frame_gets_the_nearest_force_its_pyramid_allows():
    """By hand, one column that can only push up: a force wanted forwards stays a residual,
    one wanted upwards is carried, one wanted downwards cannot be (the ground does not pull)."""
    push_up = np.zeros((6, 1))
    push_up[2] = 1.0
    bias = np.array([[0.3, 0, 0.5, 0, 0, 0], [0, 0, -0.5, 0, 0, 0], [0, 0, 0.2, 0, 0, 0]])
    problem = RootProblem(bias, np.zeros((3, 6, 6)), [push_up, push_up, np.zeros((6, 0))],
                          np.zeros((3, 3)), np.ones(6))
    residuals = frame_residuals(problem, np.zeros((3, 6)))
    assert residuals[0] == pytest.approx([0.3, 0, 0, 0, 0, 0])
    assert residuals[1] == pytest.approx([0, 0, -0.5, 0, 0, 0])
    assert residuals[2] == pytest.approx([0, 0, 0.2, 0, 0, 0])  # in flight: all of it


def test_a_flight_wobble_is_taken_out_within_the_bound():
    """A made-up flight (no contact, unit inertia on the slides): the bias is what a 5 mm
    wobble at 4 Hz accelerates, so moving the root by minus that wobble cancels it. With a
    1 cm bound the change takes out nearly all of it; with a 1 mm bound it stays within 1 mm
    and takes out less."""
    from scipy.signal import savgol_filter

    frames, dt = 80, 0.025
    second = savgol_filter(np.eye(frames), 9, 3, deriv=2, delta=dt, axis=0, mode="interp")
    wobble = np.zeros((frames, 6))
    wobble[:, 0] = 0.005 * np.sin(2 * np.pi * 4.0 * np.arange(frames) * dt)
    inertia = np.zeros((frames, 6, 6))
    inertia[:, [0, 1, 2], [0, 1, 2]] = 1.0
    problem = RootProblem(second @ wobble, inertia, [np.zeros((6, 0))] * frames, second,
                          np.ones(6))
    before = np.abs(problem.bias).max()
    wide = root_change(problem, np.full(6, 0.01), dofs=3)
    assert np.abs(frame_residuals(problem, wide)).max() < 0.02 * before
    assert np.abs(wide[:, 3:]).max() == 0.0
    tight = root_change(problem, np.full(6, 0.001), dofs=3)
    assert np.abs(tight).max() <= 0.001 + 1e-12
    assert 0.3 * before < np.abs(frame_residuals(problem, tight)).max()  # measured 0.46


def test_reduction_lowers_the_residuals_within_the_bounds(models):
    """Two passes on the cyclic segment: the root within 2 cm and 2 degrees of the clip and
    smooth, the joints untouched, stance held, and the 95th-percentile residual force and the
    median moment far lower (measured 0.61 -> 0.14 BW and 0.081 -> 0.018 BW h)."""
    segment = _segment()
    reduced = reduce_residuals(models["full"], segment, passes=2)
    passes = reduced.passes
    assert passes.kept.all() and len(passes) == 3
    assert passes.residual_force_p95_bw.iloc[-1] < 0.3 * passes.residual_force_p95_bw.iloc[0]
    assert (passes.residual_moment_median_bw_h.iloc[-1]
            < 0.5 * passes.residual_moment_median_bw_h.iloc[0])
    assert np.abs(reduced.root_shift[:, :3]).max() <= 0.02 + 1e-12
    assert np.abs(reduced.root_shift[:, 3:]).max() <= np.deg2rad(2.0) + 1e-12
    plain = np.diff(reduced.root_shift[:, :3], 2, axis=0) / segment.timestep_s ** 2
    assert np.abs(plain).max() < 30.0  # smooth: measured 13 m/s^2; a 40 Hz zigzag within 2 cm: 128
    assert np.array_equal(reduced.clip.qpos[:, 6:], segment.qpos[:, 6:])  # the joints
    assert np.allclose(reduced.clip.qpos[:, :6] - segment.qpos[:, :6], reduced.root_shift)
    assert reduced.clip.xipos.shape == segment.xipos.shape
    assert np.array_equal(reduced.result.stance, reduced.first.stance)  # held, not re-detected


def test_rotations_stay_as_measured_when_their_bound_is_zero(models):
    segment = _segment(80)
    reduced = reduce_residuals(models["full"], segment, passes=1, max_root_shift_m=0.005,
                               max_root_turn_rad=0.0)
    assert np.array_equal(reduced.clip.qpos[:, 3:], segment.qpos[:, 3:])
    assert np.abs(reduced.root_shift[:, :3]).max() <= 0.005 + 1e-12
    before, after = reduced.passes.residual_force_median_bw
    assert after < before


def test_a_given_stance_replaces_the_thresholds(models):
    """``stance=`` says which feet are down: the cyclic segment lifted 0.5 m (no foot below the
    thresholds) with the stance of the segment as measured gets ground forces exactly in those
    frames; a wrong shape is refused."""
    from workbench.inverse.static_optimization import static_optimization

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


def test_the_command_writes_the_reduced_solution_and_its_root_shift(tmp_path):
    """``ostrich-static-opt --residual-passes 1`` on clip 0047 with rotations held: the file's
    root shift stays within the translation bound, its rotations are zero, its qpos is the
    clip's plus the shift (smoothed as every solution's), and its residual force is lower than
    the plain run's."""
    from workbench.inverse.cli import static_opt_main
    from workbench.inverse.smoothing import smoothed_derivatives

    plain, reduced = tmp_path / "plain.npz", tmp_path / "reduced.npz"
    assert static_opt_main(["--clip", "0047", "--out-file", str(plain)]) == 0
    assert static_opt_main(["--clip", "0047", "--residual-passes", "1", "--max-root-shift-m",
                            "0.01", "--max-root-turn-deg", "0", "--out-file", str(reduced)]) == 0
    before, after = np.load(plain), np.load(reduced)
    shift = after["root_shift"]
    assert 0 < np.abs(shift[:, :3]).max() <= 0.01 + 1e-12 and not shift[:, 3:].any()
    qpos = load_clip("0047").qpos.copy()
    qpos[:, :6] += shift
    assert np.allclose(after["qpos"], smoothed_derivatives(qpos, 0.025)[0], atol=1e-9)
    force = [np.median(np.linalg.norm(f["residuals"][:, :3], axis=1)) for f in (before, after)]
    assert force[1] < 0.8 * force[0]


def test_the_moment_scale_uses_the_standing_com_height(models):
    """Body weight by hand from the masses; the COM height above the feet's lowest contact
    point at the reference pose, from MuJoCo's subtree COM and geom positions: about 1 m for
    the ostrich, and positive for Rankin's, whose root sits at the origin above its feet."""
    from pathlib import Path

    from workbench.build import build_model, load_source
    from workbench.inverse.root_problem import residual_scale

    model = models["full"]
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    weight = model.body_mass.sum() * 9.81
    lowest = min(data.geom_xpos[g][2] for g in range(model.ngeom)  # any colliding leg geom
                 if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY,
                                      model.geom_bodyid[g]).startswith(("r_", "l_"))
                 and model.geom_contype[g] | model.geom_conaffinity[g])
    scale = residual_scale(model)
    assert 1 / scale[0] == pytest.approx(weight, rel=1e-3)
    height = scale[0] / scale[3]
    assert 0.9 < height < 1.1 and height <= data.subtree_com[0][2] - lowest + 1e-9
    rankin = Path(__file__).resolve().parents[1] / "models" / "rankin2016"
    other = build_model("full", load_source(rankin / "tables", rankin / "specs"))
    assert 0.8 < residual_scale(other, ("R_pes", "L_pes"))[0] / residual_scale(
        other, ("R_pes", "L_pes"))[3] < 1.3

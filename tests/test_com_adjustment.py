"""The trunk's centre of mass moved by residual reduction: its effect on the root balance by
hand, the shift recovered on a made-up problem, and a reduced file whose balance MuJoCo
recomputes on the moved model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tests.conftest import file_imbalance
from workbench.inverse.com_adjustment import (
    com_shift,
    horizontal_axes,
    root_rows_by_shift,
    shifted_model,
    trunk_body,
)
from workbench.inverse.frame_balance import inverse_model


def test_a_shifted_trunk_com_tilts_the_held_bird_by_its_weight_times_the_shift(models):
    """Held still at the reference pose (trunk frame = world), moving the trunk's centre of
    mass 1 cm forward needs -m g x 1 cm more about the pitch hinge (root_rot_y) and nothing
    on the slides; 1 cm left, +m g x 1 cm about the roll hinge (root_rot_x): torques by hand
    from the trunk's mass, and the derivative agrees."""
    model = inverse_model(models["full"])
    mass, g = model.body_mass[trunk_body(model)], 9.81

    def root_rows(m):
        data = mujoco.MjData(m)
        data.qpos[:] = m.qpos0
        mujoco.mj_inverse(m, data)
        return data.qfrc_inverse[:6].copy()

    base = root_rows(model)
    forward = root_rows(shifted_model(model, [0.01, 0, 0])) - base
    left = root_rows(shifted_model(model, [0, 0.01, 0])) - base
    assert forward[4] == pytest.approx(-mass * g * 0.01, rel=1e-6)
    assert left[3] == pytest.approx(mass * g * 0.01, rel=1e-6)
    assert np.abs(forward[:3]).max() < 1e-9 and np.abs(left[:3]).max() < 1e-9
    still = np.zeros((1, model.nv))
    assert horizontal_axes(model) == (0, 1)
    slopes = root_rows_by_shift(model, model.qpos0[None], still, still, np.ones(6), (0, 1))[0]
    assert np.allclose(slopes[:, 0] * 0.01, forward, atol=1e-9)
    assert np.allclose(slopes[:, 1] * 0.01, left, atol=1e-9)


def test_the_shift_that_cancels_a_moment_bias_is_found_within_its_bound():
    """Twenty made-up frames whose one residual is a pitch moment that a 1 cm forward shift
    removes, no foot down: the shift is 1 cm; bounded at 5 mm it stops there; a bias the
    ground can carry (an upward force, a foot down) asks for no shift."""
    frames = 20
    slopes = np.zeros((frames, 6, 2))
    slopes[:, 4, 0] = -2.0  # scaled residual per metre forward
    bias = np.zeros((frames, 6))
    bias[:, 4] = 0.02
    none = [np.zeros((6, 0))] * frames
    assert com_shift(bias, none, slopes, (0, 1), 0.03) == pytest.approx([0.01, 0, 0], abs=1e-6)
    assert com_shift(bias, none, slopes, (0, 1), 0.005) == pytest.approx([0.005, 0, 0],
                                                                        abs=1e-9)
    assert com_shift(bias, none, slopes, (0, 2), 0.03) == pytest.approx([0.01, 0, 0], abs=1e-6)
    up = np.zeros((6, 1))
    up[2] = 1.0
    carried = np.zeros((frames, 6))
    carried[:, 2] = 0.5
    assert np.abs(com_shift(carried, [up] * frames, slopes, (0, 1), 0.03)).max() < 1e-9


def test_a_reduced_file_recomputes_on_the_model_with_the_moved_com(models, tmp_path):
    """``ostrich-static-opt --residual-passes 1``: the file stores the trunk's centre-of-mass
    shift (within --max-com-shift-m); MuJoCo's inverse dynamics of the moved model balances
    its actuator forces, ground forces, residuals and reserves, and the unmoved model does
    not; --max-com-shift-m 0 leaves it as tabulated."""
    from workbench.inverse.cli import static_opt_main

    out, held = tmp_path / "reduced.npz", tmp_path / "held.npz"
    assert static_opt_main(["--clip", "0047", "--residual-passes", "1", "--max-com-shift-m",
                            "0.02", "--out-file", str(out)]) == 0
    assert static_opt_main(["--clip", "0047", "--residual-passes", "1", "--max-com-shift-m",
                            "0", "--out-file", str(held)]) == 0
    assert not np.load(held)["com_shift"].any()
    result = np.load(out)
    shift = result["com_shift"]
    assert 0 < np.abs(shift).max() <= 0.02 + 1e-12 and shift[2] == 0

    model = models["full"]
    assert file_imbalance(shifted_model(model, shift), result, (10, 25, 40)) < 1e-3
    assert file_imbalance(model, result, (10, 25, 40)) > 1e-2  # the shift mattered


def test_the_shift_stays_horizontal_on_a_model_from_opensim():
    """Rankin's ostrich keeps OpenSim's y up (gravity along -y): its trunk's centre of mass
    moves along x and z, not up and down."""
    from pathlib import Path

    from workbench.build import build_model, load_source

    folder = Path(__file__).resolve().parents[1] / "models" / "rankin2016"
    rankin = build_model("full", load_source(folder / "tables", folder / "specs"))
    assert rankin.opt.gravity[1] < 0 and horizontal_axes(rankin) == (0, 2)


def test_one_shift_for_several_clips_and_a_given_shift(models):
    """The shared shift over a clip taken twice is that clip's own (the summed objective is
    the clip's, doubled); a given shift is used as it is, and the balance holds on the model
    moved by it."""
    import dataclasses

    from workbench.inverse.com_adjustment import shared_com_shift
    from workbench.inverse.residual_reduction import reduce_residuals
    from workbench.inverse.static_optimization import static_optimization
    from workbench.mocap import load_clip

    model = models["full"]
    clip = load_clip("0047")
    clip = dataclasses.replace(clip, qpos=clip.qpos[:30], qvel=clip.qvel[:30],
                               xipos=clip.xipos[:30], ximat=clip.ximat[:30])
    stance = static_optimization(model, clip).stance
    alone = shared_com_shift(model, [clip], [stance], 0.05)
    twice = shared_com_shift(model, [clip, clip], [stance, stance], 0.05)
    assert np.allclose(alone, twice, atol=1e-6) and np.abs(alone).max() > 1e-3
    given = np.array([0.004, -0.002, 0.0])
    reduced = reduce_residuals(model, clip, passes=1, com_shift_m=given)
    assert np.array_equal(reduced.com_shift_m, given)
    assert np.allclose(reduced.model.body_ipos[trunk_body(model)] - model.body_ipos[
        trunk_body(model)], given)
    from workbench.inverse.static_optimization import result_arrays

    arrays = result_arrays(reduced.result)
    assert file_imbalance(shifted_model(model, given), arrays, (8, 15, 22)) < 1e-3

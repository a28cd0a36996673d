"""Markers on the model, synthetic marker data, differentiable forward kinematics against MuJoCo,
and inverse kinematics on exact markers."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import torch
from conftest import exit_status

from workbench.clips import load_clip
from workbench.kinematics import subtree
from workbench.mocap.ik import IKConfig, solve_ik
from workbench.mocap.kinematics_torch import TorchKinematics
from workbench.mocap.markers import (
    fill_gaps,
    load_markers,
    marker_positions,
    marker_rows,
    occlusion_mask,
    synthetic_markers,
)


def _random_poses(model, count, seed=0):
    rng = np.random.default_rng(seed)
    poses = np.repeat(model.qpos0[None], count, axis=0)
    for joint in range(model.njnt):
        low, high = model.jnt_range[joint] if model.jnt_limited[joint] else (-1.0, 1.0)
        poses[:, model.jnt_qposadr[joint]] = rng.uniform(low, high, count)
    return poses


def test_torch_kinematics_equals_mujoco(models):
    model = models["full"]
    poses = _random_poses(model, 6)
    fk = TorchKinematics(model)
    positions, rotations = fk.bodies(torch.as_tensor(poses))
    inertial = fk.inertial_positions(torch.as_tensor(poses))
    data = mujoco.MjData(model)
    for index, pose in enumerate(poses):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        assert np.abs(positions[index].numpy() - data.xpos).max() < 1e-9
        assert np.abs(rotations[index].numpy() - data.xmat.reshape(-1, 3, 3)).max() < 1e-9
        assert np.abs(inertial[index].numpy() - data.xipos).max() < 1e-9


def test_torch_point_jacobian_equals_mujoco_and_autograd(models):
    """The analytic marker Jacobian the IK uses against MuJoCo's ``mj_jac`` and against
    autograd through the same kinematics, at random poses."""
    model, markers = models["full"], load_markers()
    poses = _random_poses(model, 3, seed=4)
    fk = TorchKinematics(model)
    bodies = [model.body(b).id for b in markers.body]
    offsets = torch.as_tensor(markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float))
    points, jacobian = fk.point_jacobian(torch.as_tensor(poses), bodies, offsets)
    data = mujoco.MjData(model)
    for frame, pose in enumerate(poses):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for k, body in enumerate(bodies):
            expected = np.zeros((3, model.nv))
            mujoco.mj_jac(model, data, expected, None, points[frame, k].numpy(), body)
            assert np.abs(jacobian[frame, k].numpy() - expected).max() < 1e-9
    pose = torch.as_tensor(poses[:1])
    numeric = torch.autograd.functional.jacobian(
        lambda q: fk.points(q, bodies, offsets), pose)[0, :, :, 0, :]
    assert torch.allclose(numeric, jacobian[0], atol=1e-9)


def test_the_committed_marker_set_is_the_models_own(models):
    markers = load_markers()
    assert len(markers) == 14 and set(markers.body) <= {models["full"].body(i).name
                                                         for i in range(models["full"].nbody)}
    rebuilt = marker_rows(models["full"])
    assert np.allclose(markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float),
                       rebuilt[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float), atol=1e-6)
    # the hip marker sits on the hip joint: it does not move when only the hip turns
    model = models["full"]
    pose = model.qpos0.copy()
    before = marker_positions(model, pose[None], markers)[0]
    pose[model.joint("r_hip_y").qposadr[0]] += 0.5
    after = marker_positions(model, pose[None], markers)[0]
    hip, knee = list(markers.name).index("r_hip"), list(markers.name).index("r_knee")
    assert np.linalg.norm(after[hip] - before[hip]) < 1e-9
    assert np.linalg.norm(after[knee] - before[knee]) > 0.1


def test_occlusions_come_in_runs_of_several_markers():
    mask = occlusion_mask(400, 14, 0.2, np.random.default_rng(0), mean_gap_frames=4)
    assert 0.2 <= mask.mean() < 0.25
    starts = np.diff(mask.astype(int), axis=0) == 1
    runs = mask[1:].sum() / max(1, starts.sum())
    assert runs > 2  # runs of frames, not scattered samples
    assert (starts.sum(axis=1) > 1).any()  # several markers hidden at once


def test_linear_gap_filling_by_hand():
    observed = np.full((5, 1, 3), np.nan)
    observed[[0, 4], 0] = [[0, 0, 0], [4, 8, 0]]
    filled = fill_gaps(observed, "linear")
    assert np.allclose(filled[2, 0], [2, 4, 0])
    observed[0, 0] = np.nan
    held = fill_gaps(observed, "linear")  # one sample: nothing to interpolate from
    assert np.isnan(held[1, 0, 0])


def _leg_columns(model):
    return [model.jnt_qposadr[j] for j in range(model.njnt)
            if model.joint(j).name[:2] in ("r_", "l_")]


def _leg_rmse_deg(model, fitted, truth):
    legs = _leg_columns(model)
    return float(np.degrees(np.sqrt(((fitted[:, legs] - truth[:, legs]) ** 2).mean())))


def test_ik_recovers_a_clip_from_its_exact_markers(models):
    """Markers from 12 frames of clip 0047 by MuJoCo's kinematics, none missing, no noise: the
    fit reaches them to a millimetre and the leg joints to under a degree."""
    model = models["full"]
    clip = load_clip("0047")
    clip = dataclasses.replace(clip, qpos=clip.qpos[:12])
    markers = load_markers()
    observed, truth = synthetic_markers(model, clip.qpos, markers, 0.0, 0.0)
    assert np.array_equal(observed, truth)
    result = solve_ik(model, [observed], markers)
    assert result.marker_rmse_m[0] < 0.002
    assert _leg_rmse_deg(model, result.qpos[0], clip.qpos) < 1.0
    assert result.loss[-1] < 1e-3 * result.loss[0]


def test_ik_on_noisy_markers_of_two_clips_in_one_batch(models):
    """5 mm noise on every marker of 30 frames of two clips, one of them running the other way
    (heading 2.1 rad): leg joints within 3 degrees RMS, markers within 10 mm, and the shared
    offsets stay within 5 mm of the table (the noise is all there is to fit)."""
    model, markers = models["full"], load_markers()
    clips = [load_clip(name).qpos[:30] for name in ("0061", "0026")]
    observed = [synthetic_markers(model, q, markers, 0.0, 0.005, seed=k)[0]
                for k, q in enumerate(clips)]
    result = solve_ik(model, observed, markers)
    for fitted, truth, rmse in zip(result.qpos, clips, result.marker_rmse_m):
        assert _leg_rmse_deg(model, fitted, truth) < 3.0
        assert 0.003 < rmse < 0.010  # about the noise: neither unfitted nor over-fitted
    table = markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float)
    moved = dict(zip(markers.name, np.linalg.norm(result.offsets - table, axis=1)))
    # the head's offset trades against 17 loosely held neck joints: only its prior holds it
    assert moved.pop("head") < IKConfig().offset_prior_m
    assert max(moved.values()) < 0.005
    limited = np.flatnonzero(model.jnt_limited)
    for fitted in result.qpos:
        columns = model.jnt_qposadr[limited]
        assert (fitted[:, columns] >= model.jnt_range[limited, 0] - 1e-12).all()
        assert (fitted[:, columns] <= model.jnt_range[limited, 1] + 1e-12).all()


def test_blstm_gap_filler_learns_and_keeps_what_was_seen(models):
    """A tiny BLSTM trained for 80 steps on two clips' markers: its loss on the hidden samples
    (a correction of their linear interpolation) falls by more than 30 %, and filling keeps
    every observed sample and fills every hidden one."""
    from workbench.mocap.fill import FillConfig, GapFiller

    model, markers = models["full"], load_markers()
    tracks = [marker_positions(model, load_clip(name).qpos, markers) for name in ("0047", "0061")]
    filler = GapFiller(14, FillConfig(hidden=32, layers=1, steps=80, batch=8)).train(tracks)
    assert np.mean(filler.losses[-10:]) < 0.7 * np.mean(filler.losses[:10])
    observed = tracks[0].copy()
    hidden = occlusion_mask(len(observed), 14, 0.2, np.random.default_rng(1), 4)
    observed[hidden] = np.nan
    filled = filler.fill(observed)
    assert np.array_equal(filled[~hidden], tracks[0][~hidden])
    assert np.isfinite(filled).all()


def test_mirroring_a_segment_by_hand_and_in_training(models):
    """Mirrored left for right: r_/l_ twins swap, the lateral (y) coordinate changes sign,
    unpaired markers stay; twice is the identity. Training with every segment mirrored sees
    other data than without (other losses) and needs the markers' names."""
    from workbench.mocap.fill import FillConfig, GapFiller, mirror_order, mirrored

    names = ("head", "r_toe", "spine", "l_toe")
    order = mirror_order(names)
    assert order.tolist() == [0, 3, 2, 1]
    segment = np.arange(24, dtype=float).reshape(2, 4, 3)
    flipped = mirrored(segment, order)
    assert flipped[0, 1].tolist() == [9.0, -10.0, 11.0]  # l_toe's x, -y, z in r_toe's place
    assert flipped[1, 0].tolist() == [12.0, -13.0, 14.0]
    assert np.array_equal(mirrored(flipped, order), segment)
    model, markers = models["full"], load_markers()
    tracks = [marker_positions(model, load_clip("0047").qpos, markers)]
    settings = dict(hidden=16, layers=1, steps=5, batch=4)
    plain = GapFiller(14, FillConfig(**settings), tuple(markers.name)).train(tracks)
    mirror = GapFiller(14, FillConfig(**settings, mirror_probability=1.0),
                       tuple(markers.name)).train(tracks)
    assert not np.allclose(plain.losses, mirror.losses)
    with pytest.raises(ValueError, match="names"):
        GapFiller(14, FillConfig(**settings, mirror_probability=1.0)).train(tracks)


def test_ik_with_a_gap_filler_keeps_its_filled_samples_at_their_noise(models):
    """20 % of the markers hidden in runs: with an oracle filler (the true markers) kept at
    5 mm the legs come out as well as without gaps (< 3 degrees); without any filling the hidden
    toe leaves the mtp to the smoothness prior, and the fit is worse."""
    model, markers = models["full"], load_markers()
    truth = load_clip("0061").qpos[:40]
    observed, exact = synthetic_markers(model, truth, markers, 0.2, 0.005, seed=3)
    oracle = solve_ik(model, [observed], markers, IKConfig(filled_noise_m=0.005),
                      gap_filler=lambda o: np.where(np.isnan(o), exact, o))
    bridged = solve_ik(model, [observed], markers, IKConfig(gap_guess=""))
    assert _leg_rmse_deg(model, oracle.qpos[0], truth) < 3.0
    assert _leg_rmse_deg(model, bridged.qpos[0], truth) > _leg_rmse_deg(model, oracle.qpos[0],
                                                                         truth)
    assert oracle.marker_rmse_m[0] < 0.01  # over the observed samples only


def test_joint_acceleration_scales_by_hand(models, tmp_path):
    """A clip whose one joint moves as a t^2 / 2 has acceleration a there and 0 elsewhere; the
    table loads back and a bad cell is named."""
    from workbench.clips import clip_from_qpos
    from workbench.errors import TableError
    from workbench.mocap.ik_priors import joint_acceleration_scales, load_joint_accelerations

    model = models["full"]
    time = np.arange(20) * 0.025
    qpos = np.repeat(model.qpos0[None], 20, axis=0)
    qpos[:, model.joint("r_knee_y").qposadr[0]] = -1.0 + 30.0 * time ** 2 / 2
    table = joint_acceleration_scales(model, [clip_from_qpos(model, "q", qpos)], 99.0)
    values = dict(zip(table.joint, table.acceleration_per_s2))
    assert values["r_knee_y"] == pytest.approx(30.0) and values["r_hip_y"] == 1.0  # floor
    table.to_csv(tmp_path / "a.csv", index=False)
    assert load_joint_accelerations(tmp_path / "a.csv")["r_knee_y"] == pytest.approx(30.0)
    table.loc[3, "acceleration_per_s2"] = -2
    table.to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(TableError, match="line 5"):
        load_joint_accelerations(tmp_path / "b.csv")
    committed = load_joint_accelerations()
    assert set(committed) == {model.joint(j).name for j in range(model.njnt)}


def test_ik_keeps_the_feet_out_of_the_clips_floor(models):
    """Exact markers of the 52 frames of clip 0047 with the right toe and mtp markers pushed 4 cm
    down on frames 4 and 5, where that foot stands (a foot through the floor): with the floor
    prior (the default) the right foot's geoms, by MuJoCo's kinematics, sink clearly less deep
    below the clip's floor than without it (the markers, as noisy as the prior, still pull),
    and the frames of its swing fit as well."""
    model, markers = models["full"], load_markers()
    truth = load_clip("0047").qpos  # 52 frames
    observed, _ = synthetic_markers(model, truth, markers, 0.0, 0.0)
    names = list(markers.name)
    observed[4:6, [names.index("r_toe"), names.index("r_mtp")], 2] -= 0.04
    data = mujoco.MjData(model)
    feet = set(subtree(model, model.body("r_pes").id))
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in feet
             and (model.geom_contype[g] or model.geom_conaffinity[g])]

    def lowest(qpos):
        heights = []
        for values in qpos:
            data.qpos[:] = values
            mujoco.mj_kinematics(model, data)
            heights.append(data.geom_xpos[geoms, 2].min())
        return np.array(heights)

    floor = np.percentile(lowest(truth), 5)
    with_floor = solve_ik(model, [observed], markers).qpos[0]
    without = solve_ik(model, [observed], markers, IKConfig(floor_noise_m=0.0)).qpos[0]
    depth_with = (floor - lowest(with_floor)[4:6]).clip(min=0).max()
    depth_without = (floor - lowest(without)[4:6]).clip(min=0).max()
    assert geoms and depth_without > 0.02 and depth_with < 0.8 * depth_without
    kept = np.r_[15:52]
    assert _leg_rmse_deg(model, with_floor[kept], truth[kept]) < 1.0



def test_a_pose_prior_carries_a_joint_whose_marker_is_hidden(models):
    """The right toe marker hidden throughout 40 frames of clip 0061 (5 mm noise on the rest):
    only the smoothness prior holds the right mtp joint, and it strays; a pose prior of the leg
    joints (here from the clip's own frames) puts it where the other joints, which the markers
    see, say it is, and leaves those joints as well fitted."""
    from workbench.mocap.ik_priors import PosePrior

    model, markers = models["full"], load_markers()
    truth = load_clip("0061").qpos[:40]
    observed, _ = synthetic_markers(model, truth, markers, 0.0, 0.005, seed=5)
    observed[:, list(markers.name).index("r_toe")] = np.nan
    joints = [model.joint(j).name for j in range(model.njnt) if model.joint(j).name[:2] in
              ("r_", "l_")]
    columns = [model.joint(j).qposadr[0] for j in joints]
    prior = PosePrior(joints, truth[:, columns].mean(axis=0), np.cov(truth[:, columns].T))
    without = solve_ik(model, [observed], markers).qpos[0]
    with_prior = solve_ik(model, [observed], markers,
                          IKConfig(pose_prior=prior, pose_prior_weight=1.0)).qpos[0]
    mtp = model.joint("r_mtp_y").qposadr[0]

    def mtp_error(qpos):
        return np.degrees(np.sqrt(((qpos[:, mtp] - truth[:, mtp]) ** 2).mean()))

    assert mtp_error(with_prior) < 0.7 * mtp_error(without)
    assert _leg_rmse_deg(model, with_prior, truth) < _leg_rmse_deg(model, without, truth)


def test_a_marker_on_a_body_the_variant_lacks_is_refused_naming_the_row(tmp_path, refused):
    """The default markers sit on the legs; the neck variant has none of those bodies."""
    import csv

    import mujoco

    from workbench.build import build_model
    from workbench.mocap.cli import main as mocap_main
    from workbench.mocap.markers import DEFAULT_MARKERS

    neck = build_model("neck")
    with open(DEFAULT_MARKERS, newline="") as table:
        rows = list(csv.DictReader(table))
    line, row = next((k + 2, r) for k, r in enumerate(rows)
                     if mujoco.mj_name2id(neck, mujoco.mjtObj.mjOBJ_BODY, r["body"]) < 0)
    trial = tmp_path / "trial.trc"
    trial.write_text("not read: the markers table is checked first\n")
    refused(exit_status(mocap_main, ["ik", "--files", str(trial), "--variant", "neck", "--out",
                        str(tmp_path / "clips")]),
            f"markers.csv, line {line} ({row['name']}), column 'body': no body {row['body']!r} "
            "in variant neck; its bodies: ostrich")
    assert not (tmp_path / "clips").exists()

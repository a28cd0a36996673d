"""Marker files (TRC, C3D, CSV) read against files written independently (by hand, by ezc3d),
resampling and scaling by hand, and ``ostrich-mocap ik|fill|train-filler`` end to end."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from workbench.clips import load_clip
from workbench.errors import TableError, WorkbenchError
from workbench.mocap.from_markers import held_out_rmse
from workbench.mocap.marker_files import (
    MarkerData,
    leg_length_m,
    marker_csv_text,
    read_c3d,
    read_marker_csv,
    read_marker_file,
    read_trc,
    resample,
    scale_to_model,
)
from workbench.mocap.markers import load_markers, marker_positions, synthetic_markers


def _trc_text(names, positions_mm, rate_hz, missing=()):
    """A TRC file as OpenSim writes one (y up, mm), written here by hand."""
    frames = len(positions_mm)
    lines = ["PathFileType\t4\t(X/Y/Z)\tmarkers.trc",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
             "OrigDataStartFrame\tOrigNumFrames",
             f"{rate_hz}\t{rate_hz}\t{frames}\t{len(names)}\tmm\t{rate_hz}\t1\t{frames}",
             "Frame#\tTime\t" + "\t\t\t".join(names),
             "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(len(names)) for a in "XYZ"), ""]
    for frame in range(frames):
        cells = []
        for marker in range(len(names)):
            if (frame, marker) in missing:
                cells += ["", "", ""]
            else:
                cells += [f"{v:.5f}" for v in positions_mm[frame, marker]]
        lines.append("\t".join([str(frame + 1), f"{frame / rate_hz:.5f}"] + cells))
    return "\n".join(lines) + "\n"


def test_trc_in_mm_with_y_up_and_a_gap(tmp_path):
    positions = np.arange(4 * 2 * 3, dtype=float).reshape(4, 2, 3) * 10  # mm, y up
    path = tmp_path / "walk.trc"
    path.write_text(_trc_text(["r_hip", "r_knee"], positions, 100.0, missing={(2, 1)}))
    data = read_marker_file(path)
    assert data.names == ("r_hip", "r_knee") and data.rate_hz == 100.0 and data.frames == 4
    # y up in the file: z (up) is the file's y, y is minus the file's z; mm -> m
    assert np.allclose(data.positions[1, 0], [0.06, -0.08, 0.07])
    assert np.isnan(data.positions[2, 1]).all() and not np.isnan(data.positions[2, 0]).any()
    assert np.allclose(read_trc(path, up="z").positions[1, 0], [0.06, 0.07, 0.08])


def test_c3d_written_by_ezc3d(tmp_path):
    import ezc3d

    rng = np.random.default_rng(0)
    points = np.ones((4, 3, 10))
    points[:3] = rng.uniform(-1000, 1000, (3, 3, 10))  # mm
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [240.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("head", "spine", "r_toe")
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points_missing = points.copy()
    points_missing[:3, 2, 4] = np.nan  # how ezc3d writes a missing sample
    c3d["data"]["points"] = points_missing
    c3d.write(str(tmp_path / "run.c3d"))
    data = read_c3d(tmp_path / "run.c3d")
    assert data.names == ("head", "spine", "r_toe") and data.rate_hz == 240.0
    assert np.isnan(data.positions[4, 2]).all()
    keep = ~np.isnan(data.positions[..., 0])
    assert np.allclose(data.positions[keep], points[:3].transpose(2, 1, 0)[keep] / 1000, atol=1e-6)


def test_csv_round_trip_and_a_bad_column(tmp_path):
    positions = np.random.default_rng(1).normal(size=(5, 2, 3))
    positions[3, 1] = np.nan
    data = MarkerData(("a", "b"), positions, 50.0)
    (tmp_path / "m.csv").write_text(marker_csv_text(data))
    back = read_marker_csv(tmp_path / "m.csv")
    assert back.names == ("a", "b") and back.rate_hz == pytest.approx(50.0)
    assert np.allclose(back.positions, positions, atol=1e-6, equal_nan=True)
    table = pd.read_csv(tmp_path / "m.csv").drop(columns="b_y_m")
    table.to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(TableError, match="b_y_m"):
        read_marker_csv(tmp_path / "bad.csv")
    table = pd.read_csv(tmp_path / "m.csv", dtype=str)
    table.loc[2, "a_z_m"] = "0.1x"  # a typo is not a gap: file, line and column named
    table.to_csv(tmp_path / "typo.csv", index=False)
    with pytest.raises(TableError, match=r"typo.csv, line 4, column 'a_z_m': not a number"):
        read_marker_csv(tmp_path / "typo.csv")
    with pytest.raises(ValueError, match="unknown marker file type"):
        read_marker_file(tmp_path / "m.xyz")


def test_resampling_by_hand():
    ramp = np.arange(13, dtype=float)[:, None, None] * np.ones((1, 1, 3))  # 240 Hz, 0.05 s
    out = resample(ramp, 240.0, 40.0)
    assert np.allclose(out[:, 0, 0], [0, 6, 12])
    ramp[5] = np.nan  # only the 40 Hz sample that interpolates across it can be lost
    out = resample(ramp, 240.0, 80.0)  # samples at source frames 0, 3, 6, 9, 12
    assert np.allclose(out[:, 0, 0], [0, 3, 6, 9, 12])
    out = resample(ramp, 240.0, 96.0)  # source frames 0, 2.5, 5, 7.5, 10, 12.5 -> 5 and 12
    assert np.isnan(out[2, 0, 0]) and np.isfinite(out[1, 0, 0]) and np.isfinite(out[3, 0, 0])


def test_scaling_to_the_model_recovers_a_known_factor(models):
    model, markers = models["full"], load_markers()
    truth = marker_positions(model, load_clip("0047").qpos[:10], markers)
    scaled, factor = scale_to_model(truth * 0.8, markers, model)
    assert factor == pytest.approx(1.25, rel=1e-9)
    assert np.allclose(scaled, truth)
    assert leg_length_m(truth, list(markers.name)) > 0.8  # an ostrich leg: about a metre


def _leg_rmse_deg(model, fitted, truth):
    legs = [model.jnt_qposadr[j] for j in range(model.njnt)
            if model.joint(j).name[:2] in ("r_", "l_")]
    return float(np.degrees(np.sqrt(((fitted[:, legs] - truth[:, legs]) ** 2).mean())))


def test_ostrich_mocap_ik_turns_trc_and_c3d_files_into_clips_the_task_plays(models, tmp_path):
    """Two clips' markers with 5 mm noise, written as a TRC (mm, y up, a smaller bird) and a C3D
    (mm, z up) at 40 Hz, become clips whose leg joints are within 3 degrees RMS of the truth,
    that the tracking task plays, and whose legs and wings earn the task's reward against the
    truth."""
    import ezc3d

    from workbench.control.suite import load
    from workbench.control.tracking import tracking_reward
    from workbench.mocap.cli import main

    model, markers = models["full"], load_markers()
    names = list(markers.name)
    truths = {n: dataclasses.replace(load_clip(n), qpos=load_clip(n).qpos[:24])
              for n in ("0047", "0026")}
    noisy = {n: synthetic_markers(model, c.qpos, markers, 0.0, 0.005, seed=k)[0]
             for k, (n, c) in enumerate(truths.items())}
    small = noisy["0047"] * 0.9 * 1000  # a bird 10 % smaller, in mm, y up:
    (tmp_path / "0047.trc").write_text(_trc_text(
        names, np.stack([small[..., 0], small[..., 2], -small[..., 1]], axis=-1), 40.0))
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [40.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(names)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, len(names), 24))
    points[:3] = noisy["0026"].transpose(2, 1, 0) * 1000
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "0026.c3d"))
    out = tmp_path / "clips"
    # --no-ground: the published clips' feet sink into the floor; grounding would lift them
    assert main(["ik", "--files", str(tmp_path / "0047.trc"), "--files",
                 str(tmp_path / "0026.c3d"), "--no-ground", "--out", str(out)]) == 0
    report = pd.read_csv(out / "report.csv", dtype={"clip": str}).set_index("clip")
    assert report.loc["0047", "scale"] == pytest.approx(1 / 0.9, rel=0.02)
    assert (report.marker_rmse_m < 0.010).all()
    errors = pd.read_csv(out / "marker_errors.csv", dtype={"clip": str})
    assert len(errors) == 2 * len(names) and (errors.rmse_m < 0.02).all()
    assert (out / "marker_errors.png").stat().st_size > 10_000
    for name, truth in truths.items():
        clip = load_clip(str(out / f"{name}.npz"))
        assert clip.frames == 24 and clip.timestep_s == 0.025
        assert _leg_rmse_deg(model, clip.qpos, truth.qpos) < 3.0
        # legs and wings against the truth, in the task's own reward (the neck's 17 vertebrae
        # are seen through two markers only: its shape comes from the prior)
        limbs = [b for b in truth.body_names if not b.startswith(("vertebra", "head"))]
        ours = [clip.body_names.index(b) for b in limbs]
        theirs = [truth.body_names.index(b) for b in limbs]
        rewards = [tracking_reward(truth.xipos[f, theirs], truth.ximat[f, theirs],
                                   clip.xipos[f, ours], clip.ximat[f, ours])
                   for f in range(clip.frames)]
        assert np.mean(rewards) > 0.9
    env = load("ostrich", "mocap_tracking", {"clip": str(out / "0026.npz"), "mode": "play"})
    env.reset()
    assert min(env.step(np.zeros(env.action_spec().shape)).reward for _ in range(10)) > 0.99
    # a second run does not replace the folder
    assert main(["ik", "--files", str(tmp_path / "0026.c3d"), "--out", str(out)]) == 2
    # a negative floor noise is refused before anything is written
    assert main(["ik", "--files", str(tmp_path / "0026.c3d"), "--floor-noise-m", "-1",
                 "--out", str(tmp_path / "other")]) == 2
    assert not (tmp_path / "other").exists()


def test_ostrich_mocap_fill_writes_a_complete_csv(tmp_path):
    positions = np.linspace(0, 1, 30)[:, None, None] * np.ones((1, 2, 3))
    positions[10:14, 1] = np.nan
    (tmp_path / "in.csv").write_text(marker_csv_text(MarkerData(("a", "b"), positions, 40.0)))
    from workbench.mocap.cli import main

    assert main(["fill", "--file", str(tmp_path / "in.csv"), "--fill", "linear",
                 "--out-file", str(tmp_path / "out.csv")]) == 0
    filled = read_marker_csv(tmp_path / "out.csv").positions
    assert np.allclose(filled, np.linspace(0, 1, 30)[:, None, None] * np.ones((1, 2, 3)),
                       atol=1e-6)
    assert main(["fill", "--file", str(tmp_path / "in.csv"), "--fill", "linear",
                 "--out-file", str(tmp_path / "out.csv")]) == 2  # not overwritten


def test_train_filler_writes_a_filler_that_fill_uses(models, tmp_path):
    """A 30-step filler: its folder holds the weights, the evaluation (every hidden sample of the
    held-out clips, once per method) and the plot;
    ``fill`` with it completes a marker file of the model's markers and refuses other markers."""
    from workbench.mocap.cli import main
    from workbench.mocap.fill_evaluation import gap_lengths

    out = tmp_path / "filler"
    assert main(["train-filler", "--steps", "30", "--held-out", "2", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"filler.pt", "filler.json", "errors.csv",
                                               "by_marker.csv", "by_gap.csv", "fill_errors.png",
                                               ".workbench-outputs"}
    errors = pd.read_csv(out / "errors.csv", dtype={"clip": str})
    counts = errors.groupby("method").size()
    assert set(counts.index) == {"blstm", "linear", "cubic"} and counts.nunique() == 1
    # the held-out error travels in filler.json, so the network works without the evaluation
    blstm = errors.error_m[errors.method == "blstm"].to_numpy()
    settings = json.loads((out / "filler.json").read_text())
    assert settings["held_out_rmse_m"] == pytest.approx(np.sqrt(np.mean(blstm ** 2)), rel=1e-4)  # %.5g
    alone = tmp_path / "alone"
    alone.mkdir()
    for name in ("filler.pt", "filler.json"):
        (alone / name).write_bytes((out / name).read_bytes())
    assert held_out_rmse(alone) == settings["held_out_rmse_m"]
    assert (gap_lengths(np.array([[0], [1], [1], [0], [1]], bool))[:, 0] == [0, 2, 2, 0, 1]).all()
    model, markers = models["full"], load_markers()
    truth = marker_positions(model, load_clip("0061").qpos[:40], markers)
    observed = truth.copy()
    observed[10:15, 3] = np.nan
    (tmp_path / "m.csv").write_text(marker_csv_text(MarkerData(tuple(markers.name), observed,
                                                               40.0)))
    assert main(["fill", "--file", str(tmp_path / "m.csv"), "--fill", str(out),
                 "--out-file", str(tmp_path / "filled.csv")]) == 0
    filled = read_marker_csv(tmp_path / "filled.csv").positions
    assert np.isfinite(filled).all()
    assert np.allclose(filled[~np.isnan(observed)], observed[~np.isnan(observed)], atol=1e-6)
    (tmp_path / "few.csv").write_text(marker_csv_text(MarkerData(("a", "b"), observed[:, :2],
                                                                 40.0)))
    assert main(["fill", "--file", str(tmp_path / "few.csv"), "--fill", str(out),
                 "--out-file", str(tmp_path / "few_filled.csv")]) == 2
    assert not (tmp_path / "few_filled.csv").exists()


def test_filler_ensemble_averages_its_networks_and_grows_from_a_folder(models, tmp_path):
    """``--networks 2``: two networks seeded 0 and 1, saved as filler.pt and filler_1.pt, whose
    ensemble fills each hidden sample with the mean of their fills; ``--members-from`` adds a
    third (seed 2) to them, and refuses a folder trained with other held-out clips."""
    from workbench.mocap.cli import main
    from workbench.mocap.fill import FillerEnsemble, load_filler

    pair, trio = tmp_path / "pair", tmp_path / "trio"
    assert main(["train-filler", "--steps", "5", "--held-out", "2", "--networks", "2",
                 "--out", str(pair)]) == 0
    assert {"filler.pt", "filler_1.pt", "filler_1.json"} <= {p.name for p in pair.iterdir()}
    ensemble = load_filler(pair)
    assert isinstance(ensemble, FillerEnsemble)
    assert [m.config.seed for m in ensemble.members] == [0, 1]
    model, markers = models["full"], load_markers()
    truth = marker_positions(model, load_clip("0061").qpos[:40], markers)
    observed = truth.copy()
    observed[10:15, 3] = np.nan
    first, second = (m.fill(observed) for m in ensemble.members)
    assert not np.allclose(first, second)
    assert np.allclose(ensemble.fill(observed), (first + second) / 2)
    assert main(["train-filler", "--steps", "5", "--held-out", "2", "--networks", "1",
                 "--members-from", str(pair), "--out", str(trio)]) == 0
    grown = load_filler(trio)
    assert [m.config.seed for m in grown.members] == [0, 1, 2]
    assert np.allclose(grown.members[1].fill(observed), second)
    assert main(["train-filler", "--steps", "5", "--held-out", "3", "--members-from", str(pair),
                 "--out", str(tmp_path / "other")]) == 2
    assert not (tmp_path / "other").exists()


def test_accelerations_command_over_the_published_clips(tmp_path, capsys):
    """``ostrich-mocap accelerations``: the published (numbered) clips only, less those
    excluded; a joint's scale is the 99th percentile of its |second difference| / dt² over
    them, computed here with numpy; an existing file is not overwritten."""
    from workbench.clips import list_clips, published_clips
    from workbench.mocap.cli import main

    names = published_clips()
    assert "cyclic" in list_clips() and "cyclic" not in names
    assert not any(n.startswith("rankin2016") for n in names) and len(names) >= 30
    out = tmp_path / "acc.csv"
    assert main(["accelerations", "--exclude", "0005,0006", "--out-file", str(out)]) == 0
    assert f"from {len(names) - 2} clips" in capsys.readouterr().out
    table = pd.read_csv(out).set_index("joint")
    clips = [load_clip(n) for n in names if n not in ("0005", "0006")]
    column = clips[0].joint_names.index("r_knee_y")
    second = np.concatenate([np.abs(np.diff(c.qpos[:, column], 2)) / c.timestep_s ** 2
                             for c in clips])
    assert table.acceleration_per_s2["r_knee_y"] == pytest.approx(np.percentile(second, 99),
                                                                  rel=1e-3)
    assert main(["accelerations", "--out-file", str(out)]) == 2


def test_filler_training_continues_from_a_trained_folder(models, tmp_path):
    """``--continue-from``: the new network starts from the folder's weights (with zero steps
    it fills exactly as they do), records the steps they had, draws other segments, and is
    refused for another layer size or another held-out split."""
    from workbench.mocap.cli import main
    from workbench.mocap.fill import load_filler

    first, same, more = tmp_path / "first", tmp_path / "same", tmp_path / "more"
    assert main(["train-filler", "--steps", "4", "--held-out", "2", "--out", str(first)]) == 0
    assert main(["train-filler", "--steps", "0", "--held-out", "2", "--continue-from",
                 str(first), "--out", str(same)]) == 0
    assert main(["train-filler", "--steps", "3", "--held-out", "2", "--learning-rate", "1e-3",
                 "--continue-from", str(first), "--out", str(more)]) == 0
    model, markers = models["full"], load_markers()
    truth = marker_positions(model, load_clip("0061").qpos[:40], markers)
    observed = truth.copy()
    observed[10:15, 3] = np.nan
    start, unchanged, continued = (load_filler(f) for f in (first, same, more))
    assert np.array_equal(unchanged.fill(observed), start.fill(observed))
    assert not np.allclose(continued.fill(observed), start.fill(observed))
    assert (continued.config.steps_before, continued.config.learning_rate) == (4, 1e-3)
    assert main(["train-filler", "--steps", "0", "--held-out", "2", "--mirror-probability",
                 "1.5", "--out", str(tmp_path / "no")]) == 2
    for refused in (["--hidden", "16"], ["--held-out", "3"]):
        assert main(["train-filler", "--steps", "1", "--continue-from", str(first),
                     "--held-out", "2", *refused, "--out", str(tmp_path / "no")]) == 2
        assert not (tmp_path / "no").exists()


def test_pose_prior_command_and_table(tmp_path, capsys):
    """``ostrich-mocap pose-prior``: the leg joints' mean and covariance over the published
    clips less those excluded, against numpy; the table loads back; an unknown clip, a cell
    that is not a number and a covariance that is not symmetric are refused by name."""
    from workbench.clips import published_clips
    from workbench.errors import TableError
    from workbench.mocap.cli import main
    from workbench.mocap.ik_priors import load_pose_prior

    out = tmp_path / "prior.csv"
    assert main(["pose-prior", "--exclude", "0005,0006", "--out-file", str(out)]) == 0
    names = [n for n in published_clips() if n not in ("0005", "0006")]
    assert f"from {len(names)} clips" in capsys.readouterr().out
    prior = load_pose_prior(out)
    clips = [load_clip(n) for n in names]
    columns = [clips[0].joint_names.index(j) for j in prior.joints]
    values = np.concatenate([c.qpos[:, columns] for c in clips])
    assert len(prior.joints) == 14 and all(j[:2] in ("r_", "l_") for j in prior.joints)
    assert np.allclose(prior.mean, values.mean(axis=0), atol=1e-7)
    assert np.allclose(prior.covariance, np.cov(values.T), rtol=1e-6, atol=1e-10)
    assert main(["pose-prior", "--exclude", "9999", "--out-file", str(tmp_path / "b.csv")]) == 2
    assert "9999" in capsys.readouterr().err and not (tmp_path / "b.csv").exists()
    table = pd.read_csv(out).astype({"cov_r_hip_x_rad2": object})
    table.loc[2, "cov_r_hip_x_rad2"] = "x"
    table.to_csv(tmp_path / "nan.csv", index=False)
    with pytest.raises(TableError, match="line 4"):
        load_pose_prior(tmp_path / "nan.csv")
    table = pd.read_csv(out)
    table.loc[2, "cov_r_hip_x_rad2"] += 0.01
    table.to_csv(tmp_path / "asym.csv", index=False)
    with pytest.raises(TableError, match="not symmetric"):
        load_pose_prior(tmp_path / "asym.csv")
    assert load_pose_prior().joints == prior.joints  # the committed one
    assert main(["ik", "--files", str(out), "--pose-prior-weight", "-1", "--out",
                 str(tmp_path / "clips")]) == 2
    assert "--pose-prior-weight" in capsys.readouterr().err and not (tmp_path / "clips").exists()


def _c3d_file(path, frames=50, rate=240.0):  # (ezc3d itself aborts on a rate of 0)
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("head", "spine", "r_toe")
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, 3, frames))
    points[:3] = np.random.default_rng(0).uniform(-1000, 1000, (3, 3, frames))
    c3d["data"]["points"] = points
    c3d.write(str(path))
    return path


def _cut_last_line(text):
    return text[:text.rstrip("\n").rindex("\t") - 3]


def _drop_last_frame(text):
    return text[:text.rstrip("\n").rindex("\n") + 1]


def _rate_zero(text):
    lines = text.split("\n")
    lines[2] = "0\t" + lines[2].split("\t", 1)[1]
    return "\n".join(lines)


@pytest.mark.parametrize("damage,message", [
    (_cut_last_line, "walk.trc, line 11: 7 of 8 values (the file is truncated?)"),  # 6 header
    (_drop_last_frame, "walk.trc: NumFrames says 5 frames, the file holds 4"),
    (_rate_zero, "walk.trc: DataRate must be a positive number of frames per second, got 0.0"),
])
def test_a_damaged_trc_is_refused_naming_what_is_wrong(damage, message, tmp_path):
    positions = np.arange(5 * 2 * 3, dtype=float).reshape(5, 2, 3) * 10
    path = tmp_path / "walk.trc"
    path.write_text(damage(_trc_text(["r_hip", "r_knee"], positions, 100.0)))
    with pytest.raises(WorkbenchError) as refused:
        read_marker_file(path)
    assert str(refused.value).startswith(str(tmp_path)) and message in str(refused.value)


def test_a_truncated_c3d_is_refused_though_ezc3d_reads_what_is_left(tmp_path):
    import ezc3d

    whole = _c3d_file(tmp_path / "run.c3d")
    assert read_c3d(whole).frames == 50
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(whole.read_bytes()[:-600])
    assert ezc3d.c3d(str(cut))["data"]["points"].shape[2] < 50  # ezc3d alone says nothing
    with pytest.raises(WorkbenchError, match=r"cut.c3d: its header says 50 frames, the file "
                                             r"holds \d+ \(truncated\?\)"):
        read_c3d(cut)


def test_a_marker_the_file_never_shows_is_named():
    """A marker whose every sample is missing is named (as one the file lacks is), and its
    positions stay missing; a marker seen once is not named."""
    from workbench.mocap.marker_files import on_marker_set

    markers = load_markers()
    names = tuple(markers.name[:3])
    positions = np.random.default_rng(0).normal(size=(5, 3, 3))
    positions[:, 1] = np.nan       # never seen
    positions[1:, 2] = np.nan      # seen in the first frame only
    out, notes = on_marker_set(MarkerData(names, positions, 40.0, "trial.trc"), markers)
    assert [n for n in notes if "never seen" in n] == [
        f"marker {names[1]}: in trial.trc but never seen (no frame has it); fitted as missing"]
    assert np.isnan(out[:, 1]).all() and np.isfinite(out[0, 2]).all()
    assert sum("not in trial.trc" in n for n in notes) == len(markers) - 3

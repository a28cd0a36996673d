"""Calibration: crossed joints, sampling, gradient refinement, write-back, bad cases."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pandas as pd
import pytest

from workbench.build import build_model, load_source
from workbench.calibrate import (
    CalibrateConfig,
    LengthModel,
    muscle_joints,
    range_from_architecture,
    refine,
    run,
    sample_extremes,
    write_back,
)
from workbench.calibrate.anatomy import joint_names
from workbench.calibrate.builtin import builtin_length_range
from workbench.calibrate.cli import main as calibrate_main
from workbench.calibrate.jumps import COLUMNS, MIN_JUMP_M

TINY = dict(samples=300, starts=1, max_iterations=30, threads=2, figures=False, moment_arm_points=5,
            jump_poses=0)


@pytest.fixture(scope="module")
def crossing(models):
    return {m.muscle: m for m in muscle_joints(models["full"])}


def test_crossed_joints_follow_the_path(models, crossing):
    model = models["full"]
    assert joint_names(model, crossing["r_ic"].joints) == ["r_hip_x", "r_hip_y", "r_hip_z",
                                                           "r_knee_y", "r_knee_z"]
    assert joint_names(model, crossing["r_tct"].joints) == ["r_ankle_y"]
    assert len(crossing["longus_colli_dorsali"].joints) == 34
    assert len(crossing) == 120 and not any(m.unlimited for m in crossing.values())


def test_tendon_gradient_matches_finite_differences(models, crossing):
    model, muscle = models["full"], crossing["r_ilfbp"]
    lengths = LengthModel(model)
    dofs = np.array([model.jnt_dofadr[j] for j in muscle.joints])
    qidx = np.array([model.jnt_qposadr[j] for j in muscle.joints])
    pose = model.qpos0.copy()
    pose[qidx] = [-0.2, -0.7, 0.1, 0.8, 0.1]
    _, gradient = lengths.length_and_gradient(pose, muscle.tendon, dofs)
    step, numeric = 1e-6, []
    for i in qidx:
        up, down = pose.copy(), pose.copy()
        up[i] += step
        down[i] -= step
        numeric.append((lengths.length_and_gradient(up, muscle.tendon, dofs)[0]
                        - lengths.length_and_gradient(down, muscle.tendon, dofs)[0]) / (2 * step))
    assert np.allclose(gradient, numeric, atol=1e-7)


def test_sampling_does_not_depend_on_threads(models):
    lengths = LengthModel(models["full"])
    one = sample_extremes(lengths, 600, seed=4, threads=1, batch=100)
    two = sample_extremes(lengths, 600, seed=4, threads=2, batch=100)
    assert np.array_equal(one.shortest, two.shortest) and np.array_equal(one.longest_pose, two.longest_pose)
    assert np.all(one.shortest[0] <= one.longest[0])


def test_refinement_finds_a_one_joint_muscles_extremes(models, crossing):
    model, muscle = models["full"], crossing["r_tct"]
    lengths = LengthModel(model)
    adr = model.jnt_qposadr[muscle.joints[0]]
    grid = np.tile(model.qpos0, (2001, 1))
    grid[:, adr] = np.linspace(*model.jnt_range[muscle.joints[0]], 2001)
    dense = lengths.lengths(grid)[:, muscle.tendon]
    start = model.qpos0.copy()
    start[adr] = -1.0
    shortest = refine(lengths, muscle.tendon, list(muscle.joints), start[None], +1)
    longest = refine(lengths, muscle.tendon, list(muscle.joints), start[None], -1)
    assert shortest.length_m == pytest.approx(dense.min(), abs=1e-6)  # interior minimum
    assert longest.length_m == pytest.approx(dense.max(), abs=1e-12)  # at the joint limit
    assert longest.pose[adr] == pytest.approx(0.0)


def test_diverse_starts_skip_near_duplicates(models, crossing):
    from workbench.calibrate.lengths import diverse_starts

    model, muscle = models["full"], crossing["r_tct"]
    adr = model.jnt_qposadr[muscle.joints[0]]
    poses = np.tile(model.qpos0, (4, 1))
    poses[:, adr] = [-1.0, -1.01, -2.0, -1.02]  # best first; the range is 2.3 rad wide
    chosen = diverse_starts(poses, model, list(muscle.joints), 2)
    assert list(chosen[:, adr]) == [-1.0, -2.0]
    assert list(diverse_starts(poses, model, list(muscle.joints), 3)[:, adr]) == [-1.0, -2.0, -1.01]


def test_range_from_architecture_hand_computed():
    result = range_from_architecture("m", 0.27, 0.33, 0.1, 0.2, 0.5)
    effective = 0.1 * math.cos(0.5)
    assert effective == pytest.approx(0.0877583, abs=1e-7)
    assert result.range_lo == pytest.approx(0.797645, abs=1e-6)  # 0.07 / 0.0877583
    assert result.range_hi == pytest.approx(1.481342, abs=1e-6)  # 0.13 / 0.0877583
    assert result.problems == []
    negative = range_from_architecture("m", 0.27, 0.33, 0.1, 0.3, 0.0)
    assert any("negative fibre length" in p for p in negative.problems)
    wide = range_from_architecture("m", 0.2, 0.5, 0.1, 0.15, 0.0)
    assert any("outside the plausible" in p for p in wide.problems)
    assert range_from_architecture("m", 0.2, 0.5, math.nan, 0.15, 0.0) is None


@pytest.fixture(scope="module")
def tiny_run():
    return run(CalibrateConfig(**TINY))


def test_stage_calibrates_every_muscle(tiny_run):
    ranges = tiny_run.ranges
    assert len(ranges) == 120 and set(ranges.status) == {"ok"}
    # each extreme is reproduced by MuJoCo at the pose the table prints (other joints at 0),
    # within the 1 um the range is widened by (floor / ceil to RESOLUTION_M)
    model = build_model("full")
    data = mujoco.MjData(model)
    for row in ranges.iloc[::15].itertuples():
        tendon = model.actuator_trnid[model.actuator(row.muscle).id, 0]
        for pose, length, side in ((row.min_pose, row.min_length_m, 1),
                                   (row.max_pose, row.max_length_m, -1)):
            data.qpos[:] = 0.0
            for item in pose.split():
                name, value = item.split("=")
                data.qpos[model.joint(name).qposadr[0]] = float(value)
            mujoco.mj_fwdPosition(model, data)
            inside = side * (data.ten_length[tendon] - length)
            assert 0.0 <= inside <= 1e-6 + 1e-12, (row.muscle, pose)
    assert np.all(ranges.min_refined_by_m >= 0) and ranges.min_refined_by_m.max() > 1e-3
    assert set(ranges.group) == {"leg", "neck"}
    assert tiny_run.evaluations > 300 and "r_hip_y=" in ranges.set_index("muscle").loc["r_ic", "max_pose"]
    assert set(tiny_run.moment_arms.joint) >= {"r_knee_y", "v1_y"}


def test_write_back_then_rebuild_gives_the_calibrated_ranges(tiny_run, table_copy):
    diff = write_back(tiny_run.ranges, table_copy / "muscle_tables" / "muscles.csv")
    assert len(diff) > 100 and diff[0].startswith("r_ic: lengthrange_lo_m 0.1782 -> ")
    model = build_model("full", load_source(table_copy / "muscle_tables", table_copy / "specs"))
    ranges = tiny_run.ranges.set_index("muscle")
    for actuator in range(model.nu):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
        assert list(model.actuator_lengthrange[actuator]) == [ranges.loc[name, "min_length_m"],
                                                              ranges.loc[name, "max_length_m"]]
    assert write_back(tiny_run.ranges, table_copy / "muscle_tables" / "muscles.csv") == []


def _edit_points(folder, muscle, change):
    path = folder / "muscle_tables" / "path_points.csv"
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    mine = frame["muscle"] == muscle
    frame.loc[mine] = change(frame.loc[mine].copy())
    frame.to_csv(path, index=False)


def test_bad_muscles_are_named_and_the_others_calibrated(table_copy):
    joints = table_copy / "specs" / "joints.csv"
    frame = pd.read_csv(joints, dtype=str, keep_default_na=False)
    frame.loc[frame["name"] == "r_knee_z", "limited"] = "false"
    frame.to_csv(joints, index=False)

    def same_body(points):  # every point on the femur: the length never changes
        points["body"] = "r_femur"
        return points

    def same_place(points):  # every point at one place: zero length
        points[["body", "x_m", "y_m", "z_m"]] = ["r_femur", "0.01", "0.01", "0.01"]
        return points

    _edit_points(table_copy, "l_fmtm", same_body)
    _edit_points(table_copy, "l_amb1", same_place)
    result = run(CalibrateConfig(tables=table_copy / "muscle_tables", specs=table_copy / "specs",
                                 **TINY))
    status = result.ranges.set_index("muscle").status
    problems = " | ".join(result.problems)
    assert status["r_fmtm"] == "skipped" and "r_fmtm: crosses joint(s) without limits (r_knee_z)" in problems
    assert status["l_fmtm"] == "empty" and "l_fmtm: empty length range" in problems
    assert status["l_amb1"] == "degenerate" and "l_amb1: path length degenerates to zero" in problems
    assert status["l_ic"] == "ok" and (status == "ok").sum() > 90


def _set_architecture(path, muscle, values):
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    frame.loc[frame["name"] == muscle,
              ["optimal_fiber_length_m", "tendon_slack_length_m", "pennation_angle_rad"]] = values
    frame.to_csv(path, index=False)


def test_architecture_columns_reach_the_model(table_copy):
    path = table_copy / "muscle_tables" / "muscles.csv"
    config = CalibrateConfig(tables=table_copy / "muscle_tables", specs=table_copy / "specs", **TINY)
    lengths = run(config).ranges.set_index("muscle").loc["r_fmtm"]
    # architecture chosen by hand so that the muscle spans 0.8-1.4 L0 over its length range
    effective = (lengths.max_length_m - lengths.min_length_m) / 0.6
    slack, pennation = lengths.min_length_m - 0.8 * effective, 0.2
    _set_architecture(path, "r_fmtm", [repr(float(effective / math.cos(pennation))),
                                       repr(float(slack)), "0.2"])
    mine = run(config).ranges.set_index("muscle").loc["r_fmtm"]
    assert mine.range_lo == pytest.approx(0.8) and mine.range_hi == pytest.approx(1.4)
    assert mine.range_plausible
    # an implausible one (1.6 L0 exceeded) is reported, never written
    _set_architecture(path, "r_ic", ["0.02", "0.1", "0.0"])
    result = run(config)
    assert not result.ranges.set_index("muscle").loc["r_ic"].range_plausible
    assert any(p.startswith("r_ic: operating range") for p in result.problems)
    write_back(result.ranges, path)
    model = build_model("full", load_source(table_copy / "muscle_tables", table_copy / "specs"))
    actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "r_fmtm")
    assert list(model.actuator_gainprm[actuator, :2]) == [mine.range_lo, mine.range_hi]
    r_ic = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "r_ic")
    assert list(model.actuator_gainprm[r_ic, :2]) == [0.75, 1.05]  # the published range kept


def test_builtin_method_failure_is_recorded(models):
    model = models["full"]
    actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "r_ic")
    before = model.actuator_lengthrange[actuator].copy()
    outcome = builtin_length_range(model, actuator)
    assert outcome.muscle == "r_ic" and outcome.seconds > 0
    assert outcome.error and "lengthrange" in outcome.error.lower()
    assert np.array_equal(model.actuator_lengthrange[actuator], before)  # worked on a copy


def test_cli_writes_report_and_tables(table_copy, capsys):
    out = table_copy / "calibration"
    code = calibrate_main(["--variant", "neck", "--samples", "200", "--starts", "1",
                           "--max-iterations", "10", "--moment-arm-points", "5", "--out", str(out),
                           "--tables", str(table_copy / "muscle_tables"),
                           "--specs", str(table_copy / "specs"), "--write-tables",
                           "--builtin", "--builtin-muscles", "complexus", "--jump-poses", "2"])
    printed = capsys.readouterr().out
    assert code == 0 and "calibrated 52 of 52 muscles" in printed
    assert "longus_colli_dorsali: lengthrange_lo_m 1.029 -> " in printed
    assert (out / "length_ranges.csv").is_file() and (out / "report.html").is_file()
    assert (out / "figures" / "length_ranges.png").is_file()
    assert (out / "figures" / "moment_arms" / "v1_y.png").is_file()
    written = pd.read_csv(out / "length_ranges.csv")
    assert len(written) == 52 and written.min_length_m.notna().all()
    comparison = pd.read_csv(out / "builtin_comparison.csv", keep_default_na=False)
    assert list(comparison.muscle) == ["complexus"]
    assert {"min_length_m", "table_min_m", "builtin_min_m", "builtin_seconds",
            "builtin_error"} <= set(comparison.columns)
    assert "mj_setLengthRange failed on" in (out / "report.html").read_text()
    jumps = pd.read_csv(out / "path_jumps.csv")
    assert list(jumps.columns) == COLUMNS and (jumps.jump_m.abs() >= MIN_JUMP_M).all()
    assert "Muscle-length jumps within the joint limits" in (out / "report.html").read_text()


def test_write_back_keeps_the_files_bom_and_line_endings(tiny_run, table_copy):
    path = table_copy / "muscle_tables" / "muscles.csv"
    lines = path.read_text().splitlines()
    path.write_bytes(b"\xef\xbb\xbf" + "\r\n".join(lines).encode() + b"\r\n")
    diff = write_back(tiny_run.ranges, path)
    raw = path.read_bytes()
    assert raw.startswith(b"\xef\xbb\xbf") and raw.count(b"\r\n") == len(lines)
    new_lines = raw[3:].decode().split("\r\n")[:-1]
    assert new_lines[0] == lines[0]  # header unchanged
    changed = {line.split(",")[0] for old, line in zip(lines, new_lines) if old != line}
    assert changed == {entry.split(":")[0] for entry in diff}  # only rows with a diff line

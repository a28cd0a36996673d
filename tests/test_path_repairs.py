"""``ostrich-repair-paths``: jumps found in the published wrapping are removed, checked with
MuJoCo's own tendon lengths on fine sweeps, and the original variant stays whole."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import exit_status

from workbench.build import build_model, compare_models
from workbench.build.fidelity import random_poses
from workbench.calibrate.path_repairs import repair_paths
from workbench.calibrate.repair_output import split_variant

KEPT = ("r_ila", "r_gl")


def _only(source, muscles):
    """``source`` with only ``muscles`` (their path points and wraps)."""
    small = source.copy()
    for name in ("muscles", "path_points", "wrapping"):
        table = small.tables[name]
        key = "name" if name == "muscles" else "muscle"
        small.tables[name] = table[table[key].isin(muscles)].reset_index(drop=True)
    return small


@pytest.fixture(scope="module")
def repaired(source):
    small = _only(source, KEPT)
    return small, repair_paths(small, "published", jump_poses=3, rounds=2, verify_poses=4)


def _largest_step(model, muscle: str, pose, joint: str, points: int = 4001) -> float:
    """Largest change of MuJoCo's tendon length between neighbours of a fine sweep (m)."""
    index = model.joint(joint).id
    data, tendon, lengths = mujoco.MjData(model), model.actuator(muscle).trnid[0], []
    for angle in np.linspace(*model.jnt_range[index], points):
        data.qpos[:] = pose
        data.qpos[model.jnt_qposadr[index]] = angle
        mujoco.mj_fwdPosition(model, data)
        lengths.append(data.ten_length[tendon])
    return float(np.abs(np.diff(lengths)).max())


def test_the_published_jumps_are_gone_on_fine_sweeps(repaired):
    """Where the scan found each jump, a 4,000-step sweep of MuJoCo's own length steps by
    centimetres before the repair and by less than a millimetre after it."""
    small, result = repaired
    assert set(result.before.muscle) == set(KEPT) and len(result.after) == 0
    before, after = build_model("published", small), build_model("published", result.source)
    for row in result.before.drop_duplicates("muscle").itertuples():
        pose = before.qpos0.copy()
        for item in row.pose_before.split():
            name, value = item.split("=")
            pose[before.joint(name).qposadr[0]] = float(value)
        assert _largest_step(before, row.muscle, pose, row.joint) > 0.02
        assert _largest_step(after, row.muscle, pose, row.joint) < 1e-3


def test_repairs_are_what_their_names_say(repaired):
    """The iliotibialis's hip cylinder becomes a sphere at the hip joint centre (MuJoCo puts it
    on the femur's origin at random poses), alike on both sides; the gastrocnemius's side site
    turns about the ankle cylinder's axis (its distance to the axis is kept)."""
    small, result = repaired
    kinds = {r.geom: r.kind for r in result.repairs}
    assert kinds["r_il_hip"] == "sphere at joint"
    assert kinds["r_gastroc_ankle"] == "turn side site"
    model = build_model("published", result.source)
    data = mujoco.MjData(model)
    sphere, femur = model.geom("r_il_hip").id, model.body("r_femur").id
    assert model.geom_type[sphere] == mujoco.mjtGeom.mjGEOM_SPHERE
    for pose in random_poses(model, 20, seed=4):
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        assert np.allclose(data.geom_xpos[sphere], data.xpos[femur], atol=1e-12)
    original = build_model("published", small)
    distances = []
    for m in (original, model):
        cylinder, site = m.geom("r_gastroc_ankle").id, m.site("r_gastroc_ankle").id
        offset = m.site_pos[site] - m.geom_pos[cylinder]
        axis = np.zeros(9)
        mujoco.mju_quat2Mat(axis, m.geom_quat[cylinder])
        axis = axis.reshape(3, 3)[:, 2]
        distances.append(np.linalg.norm(offset - axis * (offset @ axis)))
    assert distances[0] == pytest.approx(distances[1], abs=1e-12)
    assert not np.allclose(original.site_pos[original.site("r_gastroc_ankle").id],
                           model.site_pos[model.site("r_gastroc_ankle").id])


def test_the_original_variant_is_kept_whole_beside_the_repaired(repaired):
    """The published wrapping repaired and split: ``original`` builds exactly the published
    paths and ``published`` now the repaired ones; a repaired row equal to another but for its
    variants is merged with it."""
    small, result = repaired
    split = split_variant(small, result, "original")
    kept = compare_models(build_model("original", split), build_model("published", small),
                          poses=50, seconds=0)
    assert kept.tendon_length_max_diff_m == 0 and kept.moment_arm_max_diff_m == 0
    new = compare_models(build_model("published", split),
                         build_model("published", result.source), poses=50, seconds=0)
    assert new.tendon_length_max_diff_m == 0
    geoms = split.tables["geoms"]
    rows = geoms[(geoms.name == "r_il_hip") &
                 geoms.variants.map(lambda v: bool({"original", "published"} & set(v.split())))]
    assert sorted(rows.type) == ["cylinder", "sphere"]
    assert "original" in rows[rows.type == "cylinder"].variants.iloc[0].split()
    # the same repair as the committed ``full`` one: merged into its row
    assert rows[rows.type == "sphere"].variants.iloc[0].split() == ["full", "published"]
    with pytest.raises(ValueError, match="exists already"):
        split_variant(split, result, "original")


def test_the_command_writes_tables_that_build_both_variants(source, tmp_path, capsys, refused):
    """``ostrich-repair-paths --repair published=original`` on two muscles' tables: new tables
    where ``original`` is the published wrapping and ``published`` the repaired one, and the
    report; a used --out or a bad --repair is refused."""
    from workbench.build.source import load_source
    from workbench.build.writer import source_files
    from workbench.calibrate.cli import repair_main

    small = _only(source, KEPT)
    written = tmp_path / "small"
    for path, content in source_files(small, written / "muscle_tables",
                                      written / "specs").items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content.encode() if isinstance(content, str) else content)
    out = tmp_path / "out"
    argv = ["--tables", str(written / "muscle_tables"), "--specs", str(written / "specs"),
            "--repair", "published=original", "--jump-poses", "2", "--rounds", "1",
            "--verify-poses", "2", "--out", str(out)]
    assert repair_main(argv) == 0
    printed = capsys.readouterr().out
    assert "published: " in printed and "r_il_hip: sphere at joint" in printed
    report = out / "path_repairs"
    assert {"repairs.csv", "published_moment_arms.png", "published_path_jumps_before.csv",
            "published_path_jumps_after.csv"} <= {p.name for p in report.iterdir()}
    new = load_source(out / "muscle_tables", out / "specs")
    assert {"original", "published"} <= set(new.variants)
    assert (out / "specs" / "markers.csv").is_file()  # the specs folder's other files too
    kept = compare_models(build_model("original", new), build_model("published", small),
                          poses=30, seconds=0)
    assert kept.tendon_length_max_diff_m == 0
    assert build_model("published", new).geom("r_il_hip").type == mujoco.mjtGeom.mjGEOM_SPHERE
    refused(exit_status(repair_main, argv), "--out")
    other = argv[:-1] + [str(tmp_path / "other")]
    refused(exit_status(repair_main, other + ["--repair", "published"]), "VARIANT=KEEP_AS")
    refused(exit_status(repair_main, other + ["--repair", "published=neck"]), "exists already")
    # a variant model.yaml derives (flexion-first) has no rows to repair, nor is its name free
    refused(exit_status(repair_main, other + ["--repair", "flexion-first=ff"]), "with rows of its own")
    refused(exit_status(repair_main, other[:-4] + ["--repair", "published=flexion-first", "--out",
                                      str(tmp_path / "other")]), "exists already")
    assert not (tmp_path / "other").exists()


def test_the_project_full_model_has_no_jump_and_published_keeps_them(models):
    """The committed tables: a scan of ``full`` from base poses the repair never used finds no
    jump; ``published`` still gives the published l_ila jump (golden lengths of the published
    model's scan, 0.4124 m and 0.5187 m either side of l_hip_y = -0.71797), which ``full``
    bridges continuously."""
    from workbench.calibrate.anatomy import muscle_joints, parse_pose
    from workbench.calibrate.jumps import dedupe, scan_jumps

    full = models["full"]
    assert dedupe(scan_jumps(full, muscle_joints(full), base_poses=4, steps=100,
                             seed=2024)).empty
    text = ("l_hip_x=-0.11122802841712659 l_hip_z=-0.5048573574394584 "
            "l_knee_y=0.7615410166217789 l_knee_z=-0.07022593882142336")
    lengths = {}
    for name in ("published", "full"):
        model = models[name]
        data, tendon = mujoco.MjData(model), model.actuator("l_ila").trnid[0]
        for hip in (-0.7179713973999022, -0.7179713287353514):
            data.qpos[:] = parse_pose(model, f"{text} l_hip_y={hip}")
            mujoco.mj_fwdPosition(model, data)
            lengths[name, hip] = data.ten_length[tendon]
    assert lengths["published", -0.7179713973999022] == pytest.approx(0.4123904534, abs=1e-9)
    assert lengths["published", -0.7179713287353514] == pytest.approx(0.5186992544, abs=1e-9)
    assert abs(lengths["full", -0.7179713973999022] - lengths["full", -0.7179713287353514]) < 1e-5

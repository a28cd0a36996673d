"""Another hinge order for a body (workbench.build.hinge_order) and clips converted to it."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from workbench.build import build_model, load_source
from workbench.build.hinge_order import with_hinge_order
from workbench.clips import check_clip_joints, load_clip, reordered_clip
from workbench.kinematics import reordered_qpos

ROOT = Path(__file__).resolve().parents[1]
RANKIN = ROOT / "models" / "rankin2016"
FLEXION_FIRST = {f"{side}_femur": (f"{side}_hip_y", f"{side}_hip_x", f"{side}_hip_z")
                 for side in "rl"}


@pytest.fixture(scope="module")
def models():
    return build_model("full"), build_model("full", with_hinge_order(load_source(), FLEXION_FIRST))


def joint_names(model):
    return [model.joint(j).name for j in range(model.njnt)]


def test_the_reordered_model_differs_only_in_the_hips_order(models):
    published, reordered = models
    names = joint_names(reordered)
    start = names.index("r_hip_y")
    assert names[start:start + 3] == ["r_hip_y", "r_hip_x", "r_hip_z"]
    assert sorted(names) == sorted(joint_names(published))
    assert (reordered.nbody, reordered.nu, reordered.ntendon) == \
        (published.nbody, published.nu, published.ntendon)
    for name in names:  # every joint keeps its axis and limits
        assert np.array_equal(reordered.joint(name).axis, published.joint(name).axis)
        assert np.array_equal(reordered.joint(name).range, published.joint(name).range)
    a, b = mujoco.MjData(published), mujoco.MjData(reordered)
    mujoco.mj_forward(published, a)
    mujoco.mj_forward(reordered, b)
    assert np.array_equal(a.actuator_length, b.actuator_length)  # same paths at the zero pose


def test_new_limits_are_applied_and_bad_orders_refused():
    source = load_source()
    model = build_model("full", with_hinge_order(source, FLEXION_FIRST, {"r_hip_x": (-0.8, 0.8)}))
    assert np.allclose(model.joint("r_hip_x").range, (-0.8, 0.8))
    assert model.joint("r_hip_x").limited[0]
    with pytest.raises(ValueError, match="must name each once"):
        with_hinge_order(source, {"r_femur": ("r_hip_y", "r_hip_x", "r_hip_x")})
    with pytest.raises(ValueError, match="no joints on body 'femur'"):
        with_hinge_order(source, {"femur": ("r_hip_y",)})
    with pytest.raises(ValueError, match="no joint 'r_hip_w'"):
        with_hinge_order(source, {}, {"r_hip_w": (0.0, 1.0)})
    with pytest.raises(ValueError, match="range 1.0…0.0 is empty"):
        with_hinge_order(source, {}, {"r_hip_x": (1.0, 0.0)})
    assert joint_names(build_model("full", source))[6:9] == ["r_hip_x", "r_hip_y", "r_hip_z"]


def test_a_converted_clip_puts_every_body_where_the_original_does(models):
    """MuJoCo's own kinematics and velocities of both models, frame by frame of a published
    clip (hip angles across their range): body poses, spatial velocities and muscle lengths
    agree to rounding; converted back, the clip is the original."""
    published, reordered = models
    clip = load_clip("0012")
    moved = reordered_clip(published, reordered, clip)
    assert moved.joint_names == tuple(joint_names(reordered))
    hips = [reordered.joint(n).qposadr[0] for n in FLEXION_FIRST["r_femur"]]
    assert not np.allclose(moved.qpos[:, hips], clip.qpos[:, hips])  # other angles, same pose
    a, b = mujoco.MjData(published), mujoco.MjData(reordered)
    for frame in range(clip.frames):
        a.qpos[:], a.qvel[:] = clip.qpos[frame], clip.qvel[frame]
        b.qpos[:], b.qvel[:] = moved.qpos[frame], moved.qvel[frame]
        mujoco.mj_forward(published, a)
        mujoco.mj_forward(reordered, b)
        assert np.allclose(a.xmat, b.xmat, atol=1e-12) and np.allclose(a.xpos, b.xpos, atol=1e-12)
        assert np.allclose(a.cvel, b.cvel, atol=1e-10)
        assert np.allclose(a.actuator_length, b.actuator_length, atol=1e-12)
    back, speeds = reordered_qpos(reordered, published, moved.qpos, moved.qvel)
    assert np.allclose(back, clip.qpos, atol=1e-12) and np.allclose(speeds, clip.qvel, atol=1e-10)


def test_a_clip_of_the_other_order_is_refused(models):
    from workbench.inverse.static_optimization import static_optimization

    published, reordered = models
    clip = load_clip("0012")
    check_clip_joints(published, clip)
    with pytest.raises(ValueError, match=r"column 6: r_hip_x, the model's r_hip_y"):
        check_clip_joints(reordered, clip)
    with pytest.raises(ValueError, match="another hinge order"):
        static_optimization(reordered, clip)
    with pytest.raises(ValueError, match="not a clip of this model"):
        check_clip_joints(published, load_clip("rankin2016_run", "Rankin2016_Ostrich"))


def test_the_flexion_first_variant_is_full_with_its_hips_reordered(models):
    published, _ = models
    variant = build_model("flexion-first")
    entry = load_source().settings["variants"]["flexion-first"]
    assert variant.names.split(b"\0")[0] == b"ostrich"
    expected = build_model("full", with_hinge_order(
        load_source(), FLEXION_FIRST, {k: tuple(v) for k, v in entry["joint_ranges_rad"].items()}))
    assert joint_names(variant) == joint_names(expected)
    assert np.array_equal(variant.jnt_range, expected.jnt_range)
    assert np.array_equal(variant.body_pos, published.body_pos) and variant.nu == published.nu


def _pelvis_to_trunk() -> np.ndarray:
    """Rankin's pelvis frame (its own axes) to our trunk's: the rigid fit (Kabsch, computed here)
    of the right leg's shared pelvis attachments, the axes renamed first."""
    from tests.conftest import rankin_pelvis_pairs
    from workbench.kinematics import Y_UP_TO_Z_UP

    source, target = (side - side.mean(axis=0) for side in rankin_pelvis_pairs())
    u, _, vt = np.linalg.svd(target.T @ source)
    return u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt @ Y_UP_TO_Z_UP


def test_the_flexion_first_hip_is_rankins_hip():
    """Rankin et al.'s OpenSim hip (the imported model, models/rankin2016) at random
    coordinates turns his femur in his pelvis as our flexion-first hip turns ours in the trunk
    with hip_y = -extension - 0.5 rad, hip_x = abduction, hip_z = rotation (the left mirrored);
    and the variant's limits are his ranges so mapped."""
    from workbench.kinematics import Y_UP_TO_Z_UP

    ours = build_model("flexion-first")
    rankin = build_model("full", load_source(RANKIN / "tables", RANKIN / "specs"))
    to_trunk = _pelvis_to_trunk()
    rng = np.random.default_rng(0)

    def relative(model, qpos, parent, child):
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        return data.xmat[model.body(parent).id].reshape(3, 3).T @ \
            data.xmat[model.body(child).id].reshape(3, 3)

    for side, their_side, sign in (("r", "R", 1.0), ("l", "L", -1.0)):
        coordinates = [rankin.joint(f"{their_side}_hip_{n}")
                       for n in ("extension", "abduction", "rotation")]
        mine = [ours.joint(f"{side}_hip_{axis}") for axis in "yxz"]
        for _ in range(5):
            theirs, q = rankin.qpos0.copy(), ours.qpos0.copy()
            values = [rng.uniform(*joint.range) for joint in coordinates]
            for joint, value in zip(coordinates, values):
                theirs[joint.qposadr[0]] = value
            for joint, value in zip(mine, (-values[0] - 0.5, sign * values[1], sign * values[2])):
                q[joint.qposadr[0]] = value
            wanted = to_trunk @ relative(rankin, theirs, "pelvis", f"{their_side}_femur") \
                @ Y_UP_TO_Z_UP.T
            assert np.allclose(relative(ours, q, "ostrich", f"{side}_femur"), wanted, atol=1e-4)
        assert np.allclose(mine[0].range, -coordinates[0].range[::-1] - 0.5, atol=2e-4)
        assert np.allclose(mine[1].range, coordinates[1].range, atol=2e-4)
        assert np.allclose(mine[2].range, coordinates[2].range, atol=2e-4)


def test_a_bad_derived_variant_is_named(tmp_path):
    from workbench.build.hinge_order import derived_variant
    from workbench.errors import TableError

    source = load_source()
    entry = source.settings["variants"]["flexion-first"]
    for change, message in (({"mirror": True}, "unknown key"), ({"base": "fulll"}, "base 'fulll'"),
                            ({"hinge_order": {"r_femur": ["r_hip_y"]}}, "must name each once"),
                            ({"joint_ranges_rad": {"r_hip_y": [1.0]}}, "variant flexion-first")):
        bad = source.copy()
        bad.settings["variants"]["flexion-first"] = dict(entry, **change)
        with pytest.raises(TableError, match=message) as error:
            derived_variant(bad, "flexion-first")
        assert "model.yaml" in str(error.value)


def test_ostrich_mocap_ik_fits_markers_to_the_flexion_first_variant(models, tmp_path):
    """Markers of a published clip's frames, fitted to ``--variant flexion-first``, give a clip
    of that variant's joints whose femurs turn as the truth's do (within 3 degrees RMS), which
    static optimisation of the variant accepts and of ``full`` refuses."""
    import dataclasses

    from workbench.mocap.cli import main
    from workbench.mocap.marker_files import MarkerData, marker_csv_text
    from workbench.mocap.markers import load_markers, synthetic_markers

    published, reordered = models
    markers = load_markers()
    truth = load_clip("0047")
    truth = dataclasses.replace(truth, qpos=truth.qpos[:16], qvel=truth.qvel[:16],
                                xipos=truth.xipos[:16], ximat=truth.ximat[:16])
    positions = synthetic_markers(published, truth.qpos, markers, 0.0, 0.002, seed=0)[0]
    (tmp_path / "0047.csv").write_text(marker_csv_text(
        MarkerData(tuple(markers.name), positions, 40.0)))
    out = tmp_path / "clips"
    assert main(["ik", "--files", str(tmp_path / "0047.csv"), "--variant", "flexion-first",
                 "--no-ground", "--out", str(out)]) == 0
    clip = load_clip(str(out / "0047.npz"))
    variant = build_model("flexion-first")
    assert clip.joint_names == tuple(joint_names(variant))
    check_clip_joints(variant, clip)
    with pytest.raises(ValueError, match="another hinge order"):
        check_clip_joints(published, clip)
    for femur in ("r_femur", "l_femur"):
        body = truth.body_names.index(femur)
        turns = [np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1)))
                 for a, b in zip(truth.ximat[:, body], clip.ximat[:, clip.body_names.index(femur)])]
        assert np.sqrt(np.mean(np.square(turns))) < 3.0
    assert main(["ik", "--files", str(tmp_path / "0047.csv"), "--variant", "fulll",
                 "--out", str(tmp_path / "other")]) == 2


def test_the_shipped_flexion_first_copies_of_rankins_run(models, tmp_path, capsys):
    """clips/ostrich/rankin2016_run_flexion_first(_cyclic): Rankin's run fitted to flexion-first
    (ostrich-study rankin-retarget --variant flexion-first) and made cyclic by the command;
    the cyclic command without --variant refuses it instead of posing it in full's chain."""
    from workbench.mocap.cli import main as mocap_main
    from workbench.mocap.cyclic import cyclic_clip

    variant = build_model("flexion-first")
    run = load_clip("rankin2016_run_flexion_first")
    check_clip_joints(variant, run)
    cyclic, _ = cyclic_clip(variant, run, 0, 30, repeats=3)
    assert np.allclose(load_clip("rankin2016_run_flexion_first_cyclic").qpos, cyclic.qpos,
                       atol=1e-12)
    argv = ["cyclic", "--clip", "rankin2016_run_flexion_first", "--frames", "0:30",
            "--out-file", str(tmp_path / "c.npz")]
    assert mocap_main(argv) == 2 and "another hinge order" in capsys.readouterr().err
    assert mocap_main([*argv, "--variant", "flexion-first"]) == 0
    assert load_clip(str(tmp_path / "c.npz")).joint_names == tuple(joint_names(variant))
    from workbench.clips import list_clips

    ours, theirs = list_clips(model=variant), list_clips(model=models[0])
    assert "rankin2016_run_flexion_first" in ours and "cyclic" not in ours
    assert "cyclic" in theirs and "rankin2016_run_flexion_first" not in theirs

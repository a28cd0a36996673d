"""The exported OpenSim model against MuJoCo: OpenSim's own kinematics and path lengths, and a
re-import."""

from __future__ import annotations

import mujoco
import numpy as np
import opensim
import pytest
from conftest import exit_status

from workbench.build import build_model, load_source
from workbench.opensim.cli import export_main, import_main
from workbench.opensim.validation import compare, random_poses, summarise
from workbench.osim_files import load_osim

opensim.Logger.removeFileSink()


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export")
    assert export_main(["osim", "--out-file", str(folder / "ostrich.osim")]) == 0
    return folder / "ostrich.osim"


def test_opensim_reproduces_the_exported_model(exported, models):
    model = models["full"]
    osim_model = load_osim(exported)
    assert osim_model.getMuscles().getSize() == model.nu == 120
    assert osim_model.getTotalMass(osim_model.initSystem()) == pytest.approx(
        model.body_mass.sum(), rel=1e-9)
    joints = [model.joint(i).name for i in range(model.njnt)]
    poses = random_poses(osim_model, joints, 4, seed=3)
    bodies, muscles = compare(osim_model, model, poses)
    assert bodies.error_m.max() < 1e-9
    summary = summarise(muscles)
    legs = summary[summary.muscle.str.match(r"^[rl]_")]
    # the goal for wrapped paths, 5 mm RMS, for every leg muscle; measured over 20
    # poses: all 68 within 1 mm (61 before the quadrants were fitted to MuJoCo's wrap rule)
    assert len(legs) == 68 and legs.length_rms_mm.max() < 5.0
    assert (legs.length_rms_mm < 1.0).sum() >= 66
    neck = summary[~summary.muscle.str.match(r"^[rl]_")]
    # every wrapped neck path within 5 mm but longus_colli_dorsali (34 joints; 3.7 mm over 20
    # poses, 5.4 over these 4); before side sites turned the wraps, 17 of 52 missed, by up to 0.3 m
    assert len(neck) == 52 and (neck.length_rms_mm < 5.0).sum() >= 51
    assert neck.length_rms_mm.max() < 10.0
    straight = summary[summary.crossed_coordinates > 0]
    assert len(straight) == 120


def test_reimport_gives_back_the_paths(exported, models, tmp_path):
    tables, specs = tmp_path / "tables", tmp_path / "specs"
    assert import_main(["osim", str(exported), "--out-tables", str(tables), "--out-specs", str(specs),
                        "--length-samples", "20"]) == 0
    again = build_model("full", load_source(tables, specs))
    model = models["full"]
    rng = np.random.default_rng(0)
    first, second = mujoco.MjData(model), mujoco.MjData(again)
    names = [model.joint(i).name for i in range(model.njnt)]
    for _ in range(3):
        for name in names:
            low, high = model.joint(name).range if model.joint(name).limited else (-0.3, 0.3)
            value = rng.uniform(low, high)
            first.qpos[model.joint(name).qposadr[0]] = value
            second.qpos[again.joint(name).qposadr[0]] = value
        mujoco.mj_kinematics(model, first)
        mujoco.mj_kinematics(again, second)
        for body in ("r_pes", "head"):
            assert np.allclose(first.xpos[model.body(body).id], second.xpos[again.body(body).id],
                               atol=1e-9)


def test_export_refuses_an_existing_file_and_missing_out(exported, refused):
    before = exported.read_bytes()
    refused(exit_status(export_main, ["osim", "--out-file", str(exported)]), "exists")
    refused(exit_status(export_main, ["osim"]), "required: --out-file")
    refused(exit_status(export_main, ["osim", "--out-file", str(exported.with_name("x.osim")), "--clip",
                         "cyclic"]), "give --report")
    refused(exit_status(export_main, ["osim", "--out-file", str(exported.with_name("y.osim")), "--clip",
                         "no_such_clip", "--report", str(exported.with_name("check"))]),
            "no_such_clip")
    assert exported.read_bytes() == before


def test_report_clip_poses_are_the_clips_own_frames(models):
    """The report's clip poses: at most 50 evenly spaced frames, each the clip's own qpos."""
    from workbench.clips import load_clip
    from workbench.opensim.stage import _clip_poses

    poses = _clip_poses(models["full"], ["cyclic"])["clip cyclic"]
    clip = load_clip("cyclic", "ostrich")
    assert len(poses) == 50 and list(poses.columns) == list(clip.joint_names)
    assert np.array_equal(poses.iloc[-1].to_numpy(), clip.qpos[-1])
    assert np.array_equal(poses.iloc[1].to_numpy(), clip.qpos[round((clip.frames - 1) / 49)])

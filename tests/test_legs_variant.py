"""The legs variant: the neck welded at a pose, the leg muscles only, checked against the full
bird through MuJoCo's own kinematics."""

from fnmatch import fnmatch

import mujoco
import numpy as np
import pytest
import yaml

from workbench.build import build_model, load_source
from workbench.clips import clip_of_fewer_joints, load_clip
from workbench.control.suite import load
from workbench.errors import TableError


@pytest.fixture(scope="module")
def models():
    return build_model("full"), build_model("legs")


def _neck(full):
    return [j for j in range(full.njnt)
            if fnmatch(full.body(full.jnt_bodyid[j]).name, "vertebra*")
            or full.body(full.jnt_bodyid[j]).name == "head"]


def test_legs_bodies_and_muscle_paths_are_fulls_with_the_neck_at_its_pose(models):
    full, legs = models
    pose = load_source().settings["variants"]["legs"]["fixed_pose_rad"]
    neck = _neck(full)
    assert legs.njnt == full.njnt - len(neck) == 20 and legs.nu == 68
    clip = load_clip("cyclic")
    qpos = clip.qpos[400].copy()
    for j in neck:
        qpos[j] = pose[full.joint(j).name]
    ours, theirs = mujoco.MjData(legs), mujoco.MjData(full)
    theirs.qpos[:] = qpos
    ours.qpos[:] = np.delete(qpos, neck)
    mujoco.mj_forward(full, theirs), mujoco.mj_forward(legs, ours)
    assert np.abs(ours.xpos - theirs.xpos).max() < 1e-10
    assert np.abs(np.abs((ours.xquat * theirs.xquat).sum(axis=1)) - 1).max() < 1e-10
    names = [legs.actuator(a).name for a in range(legs.nu)]
    lengths = {full.actuator(a).name: theirs.actuator_length[a] for a in range(full.nu)}
    assert np.allclose(ours.actuator_length, [lengths[n] for n in names], atol=1e-10)


def test_legs_keeps_the_bodys_mass():
    full, legs = build_model("full"), build_model("legs")
    assert mujoco.mj_getTotalmass(legs) == pytest.approx(mujoco.mj_getTotalmass(full))


def test_tracking_and_running_on_legs(models):
    full, legs = models
    env = load("ostrich", "mocap_tracking", {"random": 0, "mode": "test", "variant": "legs"})
    env.reset()
    assert env.action_spec().shape == (68,)
    clip = load_clip("cyclic")
    np.testing.assert_array_equal(env.task.clip.qpos, np.delete(clip.qpos, _neck(full), axis=1))
    assert load("ostrich", "run", {"random": 0, "variant": "legs"}).action_spec().shape == (68,)
    with pytest.raises(ValueError, match="unknown variant"):
        load("ostrich", "run", {"random": 0, "variant": "neck"})
    with pytest.raises(ValueError, match="another order"):  # the hips' hinges reordered
        clip_of_fewer_joints(build_model("flexion-first"), clip)


@pytest.mark.parametrize("change, message", [
    ({"fixed_bodies": ["nosuch*"]}, "matches no body"),
    ({"muscle_groups": ["wing"]}, "no muscle group wing"),
    ({"fixed_pose_rad": {"r_knee_y": 0.1}}, "not a joint of a fixed body"),
])
def test_bad_legs_entries_name_model_yaml(tmp_path, change, message):
    import shutil

    specs = tmp_path / "specs"
    shutil.copytree(load_source().origin["settings"].rsplit("/", 1)[0], specs)
    path = specs / "model.yaml"
    settings = yaml.safe_load(path.read_text())
    settings["variants"]["legs"].update(change)
    path.write_text(yaml.safe_dump(settings, sort_keys=False))
    with pytest.raises(TableError, match=f"model.yaml.*{message}"):
        build_model("legs", load_source(specs_dir=specs))

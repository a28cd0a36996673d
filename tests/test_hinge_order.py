"""Another hinge order for a body (workbench.build.hinge_order) and clips converted to it."""

import mujoco
import numpy as np
import pytest

from workbench.build import build_model, load_source
from workbench.build.hinge_order import with_hinge_order
from workbench.kinematics import reordered_qpos
from workbench.mocap.clips import check_clip_joints, load_clip, reordered_clip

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
    from workbench.control.static_optimization import static_optimization

    published, reordered = models
    clip = load_clip("0012")
    check_clip_joints(published, clip)
    with pytest.raises(ValueError, match=r"column 6: r_hip_x, the model's r_hip_y"):
        check_clip_joints(reordered, clip)
    with pytest.raises(ValueError, match="another hinge order"):
        static_optimization(reordered, clip)
    with pytest.raises(ValueError, match="not a clip of this model"):
        check_clip_joints(published, load_clip("rankin2016_run", "Rankin2016_Ostrich"))

"""The built variants: golden counts and masses, the muscle control range."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from workbench.build import MUSCLE_CTRLRANGE, build_model

MUSCLE = mujoco.mjtDyn.mjDYN_MUSCLE


def _names(model, kind, count):
    return {mujoco.mj_id2name(model, kind, i) for i in range(count)}


def test_full_has_the_published_layout(models):
    full = models["full"]
    assert (full.nq, full.nv, full.njnt) == (56, 56, 56)
    assert full.nu == 120 and int(np.sum(full.actuator_dyntype == MUSCLE)) == 120
    assert full.ntendon == 120 and full.nbody == 32
    hinges = int(np.sum(full.jnt_type == mujoco.mjtJoint.mjJNT_HINGE))
    assert hinges == 53  # 50 leg/neck hinges + 3 root rotations
    joint_names = [mujoco.mj_id2name(full, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(6)]
    assert joint_names == ["root_x", "root_y", "root_z", "root_rot_x", "root_rot_y", "root_rot_z"]
    assert full.body_mass.sum() == pytest.approx(78.64266604077167, abs=1e-9)
    assert full.opt.timestep == 0.0025


def test_golden_values_of_one_muscle_and_one_joint(models):
    full = models["full"]
    muscle = mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_ACTUATOR, "r_ic")
    assert full.actuator_gainprm[muscle, 2] == 1389.44
    assert list(full.actuator_lengthrange[muscle]) == [0.1782, 0.5241]
    knee = mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_JOINT, "r_knee_y")
    assert list(full.jnt_range[knee]) == [0.0, 2.0]
    assert full.jnt_stiffness[knee] == 10.0 and full.dof_damping[full.jnt_dofadr[knee]] == 5.0


def test_neck_variant_fixes_the_rib_cage(models):
    neck = models["neck"]
    torso = mujoco.mj_name2id(neck, mujoco.mjtObj.mjOBJ_BODY, "ostrich")
    assert neck.body_jntnum[torso] == 0 and neck.body_parentid[torso] == 0
    assert neck.nu == 52 and neck.nq == 36
    sites = _names(neck, mujoco.mjtObj.mjOBJ_SITE, neck.nsite)
    assert {"target", "allowed_sphere", "forbidden_sphere"} <= sites
    assert "r_femur" not in _names(neck, mujoco.mjtObj.mjOBJ_BODY, neck.nbody)


def test_legs_torque_has_motors_and_no_neck(models):
    legs = models["legs-torque"]
    assert legs.nu == 12 and legs.ntendon == 0
    assert not np.any(legs.actuator_dyntype == MUSCLE)
    assert list(legs.actuator_gear[:, 0]) == [120, 120, 120, 90, 60, 30] * 2
    assert "vertebra1" not in _names(legs, mujoco.mjtObj.mjOBJ_BODY, legs.nbody)


@pytest.mark.parametrize("variant", ["full", "neck"])
def test_muscles_use_the_control_range_mujoco_applies(models, variant):
    model = models[variant]
    assert np.all(model.actuator_ctrlrange == np.array(MUSCLE_CTRLRANGE))
    assert np.all(model.actuator_ctrllimited == 1)


def test_a_negative_control_does_nothing_more_than_zero(models):
    """Why [0, 1]: MuJoCo's muscle dynamics clamps control to [0, 1] anyway."""
    model = models["neck"]
    results = []
    for control in (-1.0, 0.0):
        data = mujoco.MjData(model)
        model.actuator_ctrlrange[:] = [-1.0, 1.0]
        data.ctrl[:] = control
        for _ in range(20):
            mujoco.mj_step(model, data)
        results.append(data.qpos.copy())
    model.actuator_ctrlrange[:] = MUSCLE_CTRLRANGE
    assert np.array_equal(results[0], results[1])


def test_mesh_derived_inertia_is_kept(models):
    """Bodies without an explicit inertial get theirs from the bone meshes."""
    full = models["full"]
    humerus = mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_BODY, "humerusr")
    # Golden value: the published model's humerus, from its mesh volume at 1000 kg/m^3.
    assert full.body_mass[humerus] == pytest.approx(0.47234950280649807, rel=1e-12)
    assert full.body_inertia[humerus][0] == pytest.approx(5.55751448e-03, rel=1e-6)


def test_unknown_variant_is_refused(source):
    with pytest.raises(ValueError, match="unknown variant 'wings'"):
        build_model("wings", source)

"""Rankin et al.'s (2016) bird retargeted: virtual markers located by OpenSim, and the vendored
clips ``rankin2016_walk``/``rankin2016_run`` in the tracking task and in static optimisation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from workbench.clips import load_clip
from workbench.mocap.marker_files import read_marker_csv

RANKIN = Path(__file__).resolve().parents[1] / "reference_data" / "rankin2016"


def test_virtual_markers_move_rigidly_with_rankins_bones(tmp_path):
    """``ostrich-mocap virtual-markers`` on the walk: each leg segment's two joint-centre
    markers stay as far apart as the OpenSim model's joint offsets say (read from its joints,
    not from the positions), z is up (hips above toes, toes near the floor in stance)."""
    from workbench.mocap.cli import main
    from workbench.osim_files import load_osim, vec3

    out = tmp_path / "walk.csv"
    assert main(["virtual-markers", "--model", str(RANKIN / "Rankin2016_Ostrich.osim"),
                 "--motion", str(RANKIN / "Ostrich_Walk.mot"), "--placements",
                 str(RANKIN / "virtual_markers.csv"), "--out-file", str(out)]) == 0
    data = read_marker_csv(out)
    assert data.frames == 271 and round(data.rate_hz) == 200 and "head" not in data.names
    model = load_osim(RANKIN / "Rankin2016_Ostrich.osim")
    for near, far, joint in (("r_hip", "r_knee", "knee"), ("r_knee", "r_ankle", "R_ankle"),
                             ("l_ankle", "l_mtp", "L_mtp")):
        parent = model.getJointSet().get(joint).getParentFrame()
        state = model.initSystem()
        length = np.linalg.norm(vec3(parent.findTransformBetween(state, parent.findBaseFrame()).p()))
        gap = data.positions[:, data.names.index(near)] - data.positions[:, data.names.index(far)]
        assert np.allclose(np.linalg.norm(gap, axis=1), length, atol=1e-6)
    heights = data.positions[..., 2]
    assert (heights[:, data.names.index("r_hip")] > heights[:, data.names.index("r_toe")] + 0.8).all()
    assert heights[:, data.names.index("r_toe")].min() < 0.06


def _lowest_foot_vertex(model, clip) -> float:
    """Height (m) of the lowest mesh vertex of the feet's collision geoms over the clip."""
    import mujoco

    data = mujoco.MjData(model)
    feet = {model.body("r_pes").id, model.body("l_pes").id}
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in feet
             and model.geom_contype[g] and model.geom_dataid[g] >= 0]
    lowest = np.inf
    for qpos in clip.qpos:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        for g in geoms:
            mesh = model.geom_dataid[g]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            vertices = model.mesh_vert[start:start + count] @ data.geom_xmat[g].reshape(3, 3).T
            lowest = min(lowest, float((vertices[:, 2] + data.geom_xpos[g, 2]).min()))
    return lowest


def test_the_retargeted_clips_load_in_the_task_and_in_static_optimisation(models):
    from workbench.control.suite import load
    from workbench.inverse.static_optimization import static_optimization

    for name in ("rankin2016_walk", "rankin2016_run"):
        clip = load_clip(name)
        assert clip.timestep_s == 0.025 and clip.qpos.shape[1] == models["full"].nq
        env = load("ostrich", "mocap_tracking", {"clip": name, "mode": "play"})
        env.reset()
        rewards = [env.step(np.zeros(env.action_spec().shape)).reward for _ in range(20)]
        assert min(rewards) > 0.99
        assert abs(_lowest_foot_vertex(models["full"], clip)) < 1e-4  # grounded, not floating
    walk = load_clip("rankin2016_walk")
    part = dataclasses.replace(walk, qpos=walk.qpos[:16], qvel=walk.qvel[:16], xipos=walk.xipos[:16],
                               ximat=walk.ximat[:16])
    result = static_optimization(models["full"], part, stance_from_clip=True)
    assert np.isfinite(result.activations).all() and not result.infeasible.any()
    assert result.stance.any()  # the walk starts in double support


def test_virtual_markers_name_a_body_the_model_lacks(tmp_path):
    from workbench.mocap.cli import main

    placements = pd.read_csv(RANKIN / "virtual_markers.csv")
    placements.loc[0, "body"] = "torso"
    placements.to_csv(tmp_path / "p.csv", index=False)
    assert main(["virtual-markers", "--model", str(RANKIN / "Rankin2016_Ostrich.osim"),
                 "--motion", str(RANKIN / "Ostrich_Run.mot"), "--placements",
                 str(tmp_path / "p.csv"), "--out-file", str(tmp_path / "m.csv")]) == 2
    assert not (tmp_path / "m.csv").exists()


def test_rigid_fit_recovers_a_rigid_motion():
    from scipy.spatial.transform import Rotation

    from workbench.kinematics import rigid_fit

    rng = np.random.default_rng(3)
    points = rng.normal(size=(12, 3))
    turn = Rotation.from_rotvec([0.3, -1.1, 0.5]).as_matrix()
    rotation, shift, residual = rigid_fit(points, points @ turn.T + [0.1, -0.2, 0.3])
    assert np.allclose(rotation, turn, atol=1e-12) and np.allclose(shift, [0.1, -0.2, 0.3])
    assert residual < 1e-12


def test_the_virtual_trunk_markers_are_ours_through_the_pelvis_fit():
    """reference_data/rankin2016/virtual_markers.csv puts the spine and breast markers where our
    markers table puts them on our trunk, carried into Rankin's pelvis frame by the rigid fit of
    the two models' shared pelvis attachments (fitted here from the path-point tables): the same
    points of the bird, though the frames are pitched 28.65 degrees apart."""
    from tests.conftest import rankin_pelvis_pairs
    from workbench.kinematics import Y_UP_TO_Z_UP, rigid_fit
    from workbench.mocap.markers import load_markers

    pairs = rankin_pelvis_pairs()
    rotation, shift, residual = rigid_fit(*pairs)
    assert residual < 1e-4 and len(pairs[0]) >= 20
    pitch = np.degrees(np.arccos((np.trace(rotation) - 1) / 2))
    assert pitch == pytest.approx(28.65, abs=0.05)
    placed = load_markers(RANKIN / "virtual_markers.csv").set_index("name")
    mine = load_markers().set_index("name")
    for name in ("spine", "r_breast", "l_breast"):
        columns = ["pos_x_m", "pos_y_m", "pos_z_m"]
        on_ours = rotation @ (Y_UP_TO_Z_UP @ placed.loc[name, columns].to_numpy(float)) + shift
        assert np.allclose(on_ours, mine.loc[name, columns].to_numpy(float), atol=2e-6)
    # and placements_from_osim, given that fit as the trunk frame, writes those rows
    from workbench.mocap.virtual_markers import placements_from_osim

    rows = placements_from_osim(RANKIN / "Rankin2016_Ostrich.osim", {}, "pelvis", {},
                                trunk_frame=(rotation @ Y_UP_TO_Z_UP, shift)).set_index("name")
    for name in ("spine", "r_breast", "l_breast"):
        assert np.allclose(rows.loc[name, columns].to_numpy(float),
                           placed.loc[name, columns].to_numpy(float), atol=1e-6)

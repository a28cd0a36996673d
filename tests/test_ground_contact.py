"""Ground contact placed from measured ground forces (``ostrich-import contact``), and the
imported Rankin model tracking its OpenSim motions in the tracking task."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest

from workbench.build import build_model, load_source
from workbench.clips import load_clip
from workbench.control import load
from workbench.kinematics import quat_matrix
from workbench.opensim.cli import import_main
from workbench.opensim.ground_contact import FootLoad, floor_quaternion, foot_contacts, stance_events
from workbench.osim_files import read_mot

ROOT = Path(__file__).resolve().parents[1]

RANKIN = ROOT / "reference_data" / "rankin2016"
MODEL = ROOT / "models" / "rankin2016"

SLIDER = """<mujoco><worldbody><body name="foot"><joint name="x" type="slide" axis="1 0 0"/>
<geom type="sphere" size="0.05" mass="10"/></body></worldbody></mujoco>"""


def test_stance_events_by_hand():
    stance = np.array([1, 1, 0, 0, 1, 1, 1, 0, 1, 0, 0, 1], bool)
    touchdowns, toe_offs = stance_events(stance)
    assert touchdowns.tolist() == [4, 8, 11]  # the stance under way at frame 0 has none
    assert toe_offs.tolist() == [1, 6, 8]  # the one still under way at the end has none


@pytest.mark.parametrize("up", [(0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 0, -1), (0.6, 0, 0.8)])
def test_floor_normal_points_up(up):
    up = np.asarray(up, float)
    assert np.allclose(quat_matrix(floor_quaternion(up)) @ [0, 0, 1], up, atol=1e-12)


def test_spheres_sit_where_the_force_acted_by_hand():
    """A 10 kg foot sliding along x, loaded from frame 2 to 5: heel where the COP is at
    touch-down, toe where it is at toe-off, each R above the floor, in the foot's frame."""
    model = mujoco.MjModel.from_xml_string(SLIDER)
    frames, radius = 8, 0.02
    qpos = 0.1 * np.arange(frames)[:, None]  # foot origin at x = 0.1 * frame
    load_n = np.where((np.arange(frames) >= 2) & (np.arange(frames) <= 5), 100.0, 0.0)
    cop_x = np.array([0, 0, 0.25, 0.3, 0.5, 0.6, 0, 0])
    forces = pd.DataFrame({"fx": 0.0, "fy": 0.0, "fz": load_n, "px": cop_x, "py": 0.0,
                           "pz": -0.3})  # the floor below the foot's origin
    [foot] = foot_contacts(model, qpos, forces, [FootLoad("foot", "f", "p")], radius, "test")
    assert np.allclose(foot.heel_m, [0.25 - 0.2, 0, -0.3 + radius])
    assert np.allclose(foot.toe_m, [0.6 - 0.5, 0, -0.3 + radius])
    assert foot.cop_travel_m == pytest.approx(0.35) and foot.events == 2


@pytest.fixture(scope="module")
def rankin_with_contact():
    model = build_model("full", load_source(MODEL / "tables", MODEL / "specs"))
    return model, model.body_mass.sum() * np.linalg.norm(model.opt.gravity)


@pytest.mark.parametrize("clip,grf", [("rankin2016_walk", "Walk"), ("rankin2016_run", "Run")])
def test_shipped_feet_touch_the_floor_in_measured_stance(rankin_with_contact, clip, grf):
    """The spheres were placed from the walk's touch-downs and toe-offs. Over every frame of
    the walk and of the run (not used to place them), where the force plate carries the foot
    (> 20 % of body weight) its lowest sphere is near the floor, and in swing well above."""
    model, weight = rankin_with_contact
    motion = load_clip(clip, "Rankin2016_Ostrich")
    forces = read_mot(RANKIN / f"Ostrich_{grf}_GRF_ground.mot", angles=False)
    times = forces.time_s.iloc[0] + motion.timestep_s * np.arange(motion.frames)
    data = mujoco.MjData(model)
    for foot, column in (("R_pes", "ground_force_vy"), ("L_pes", "1_ground_force_vy")):
        vertical = np.interp(times, forces.time_s, forces[column])
        spheres = [model.geom(f"{foot}_{part}").id for part in ("heel", "toe")]
        gaps = []
        for qpos in motion.qpos:
            data.qpos[:] = qpos
            mujoco.mj_kinematics(model, data)
            gaps.append(min(data.geom_xpos[spheres, 1] - model.geom_size[spheres, 0]))
        gaps = np.array(gaps)
        assert np.median(np.abs(gaps[vertical > 0.2 * weight])) < 0.03, foot  # measured 11-28 mm
        assert np.median(gaps[vertical < 1.0]) > 0.08, foot  # measured 110-230 mm


def test_contact_cli_writes_a_copy_and_refuses_to_replace_it(tmp_path, capsys):
    specs = MODEL / "specs"
    work = tmp_path / "specs"  # the shipped specs without their contact geoms
    work.mkdir()
    for source in specs.iterdir():
        text = source.read_text()
        if source.name == "geoms.csv":
            text = "".join(line for line in text.splitlines(keepends=True)
                           if not line.startswith(("floor,", "R_pes_", "L_pes_")))
        (work / source.name).write_text(text)
    before = (work / "geoms.csv").read_text()
    args = ["contact", str(RANKIN / "Ostrich_Walk_GRF_ground.xml"),
            "--motion", str(RANKIN / "Ostrich_Walk.mot"), "--tables", str(MODEL / "tables"),
            "--specs", str(work), "--out", str(tmp_path / "with_contact")]
    assert import_main(args) == 0
    assert "R_pes: heel at" in capsys.readouterr().out
    assert (work / "geoms.csv").read_text() == before  # the input is left alone
    written = pd.read_csv(tmp_path / "with_contact" / "geoms.csv")
    shipped = pd.read_csv(specs / "geoms.csv")
    assert written.name.tolist() == shipped.name.tolist()
    assert np.allclose(written.select_dtypes("number"), shipped.select_dtypes("number"),
                       atol=1e-9, equal_nan=True)
    assert import_main(args) == 2  # an existing --out is not replaced
    assert "exists" in capsys.readouterr().err
    again = args[:-1] + [str(tmp_path / "twice")]
    again[again.index("--specs") + 1] = str(tmp_path / "with_contact")
    assert import_main(again) == 2  # contact added twice is refused
    assert "already has geoms" in capsys.readouterr().err
    assert not (tmp_path / "twice").exists()


def test_bad_loads_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "loads.xml"
    bad.write_text("<OpenSimDocument><ExternalLoads/></OpenSimDocument>")
    assert import_main(["contact", str(bad), "--motion", str(RANKIN / "Ostrich_Walk.mot"),
                        "--tables", str(MODEL / "tables"), "--specs", str(MODEL / "specs"),
                        "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err.strip()
    assert "not an ExternalLoads file" in error and len(error.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_the_opensim_walk_drives_the_tracking_task():
    """play: the walk replayed in the imported model scores the reward's maximum, and MuJoCo's
    collisions find floor contact under the foot the force plate loads (> 20 % of body
    weight) and not under a foot in swing; test: the episode starts on the clip's first frame."""
    env = load("rankin2016", "mocap_tracking", {"mode": "play"})
    forces = read_mot(RANKIN / "Ostrich_Walk_GRF_ground.mot", angles=False)
    weight = env.physics.model.body_mass.sum() * 9.80665
    timestep, rewards, measured, simulated = env.reset(), [], [], []
    while not timestep.last():
        timestep = env.step(np.zeros(env.action_spec().shape))
        rewards.append(timestep.reward)
        time = forces.time_s.iloc[0] + env.physics.data.time
        measured.append([np.interp(time, forces.time_s, forces[c])
                         for c in ("ground_force_vy", "1_ground_force_vy")])  # R, L
        simulated.append(env.physics.feet_contact_forces())  # FEET order: R_pes, L_pes
    assert len(rewards) == load_clip("rankin2016_walk", "Rankin2016_Ostrich").frames - 1
    assert min(rewards) > 0.999
    measured, simulated = np.array(measured), np.array(simulated)
    assert (simulated[measured > 0.2 * weight] > 0).mean() > 0.7  # measured 0.74
    assert (simulated[measured < 1.0] > 0).mean() < 0.05  # measured 0.03
    env = load("rankin2016", "mocap_tracking", {"mode": "test", "clip": "rankin2016_run"})
    env.reset()
    clip = load_clip("rankin2016_run", "Rankin2016_Ostrich")
    assert np.allclose(env.physics.data.qpos, clip.qpos[0])
    assert env.physics.up() == pytest.approx([0, 1, 0])
    assert env.physics.pelvis_height() == pytest.approx(clip.qpos[0][1], abs=1e-9)

"""Measured ground loads (OpenSim ExternalLoads) in static optimisation, on Rankin et al.'s own
model, run and force-plate record; and ``ostrich-mocap cyclic`` on that model's clips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import file_imbalance, mujoco_root_rows
from workbench.build import build_model, load_source
from workbench.clips import load_clip
from workbench.inverse.cli import static_opt_main
from workbench.mocap.cli import main as mocap_main
from workbench.mocap.cyclic import cyclic_clip
from workbench.opensim.ground_contact import measured_ground_loads
from workbench.osim_files import OsimError

ROOT = Path(__file__).resolve().parents[1]
RANKIN = ROOT / "reference_data" / "rankin2016"
MODEL = ROOT / "models" / "rankin2016"
LOADS = RANKIN / "Ostrich_Run_GRF_ground.xml"
FEET = ("R_pes", "L_pes")
MODEL_ARGS = ["--tables", str(MODEL / "tables"), "--specs", str(MODEL / "specs")]


@pytest.fixture(scope="module")
def rankin():
    return build_model("full", load_source(MODEL / "tables", MODEL / "specs"))


def _record_rows():
    """The force record's rows (time first), read from the text directly: the data file
    that the ExternalLoads file names, its points in ground."""
    lines = (RANKIN / "Ostrich_Run_GRF_ground.mot").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    header = lines[start + 1].split()
    return header, np.loadtxt(lines[start + 2:])


def test_loads_at_the_records_own_times_are_its_rows():
    """Clip frames 25 ms apart from the record's first time fall on its 5 ms rows: each foot
    gets its own columns (the XML names R_pes 'ground_force_*', L_pes '1_ground_force_*')."""
    header, rows = _record_rows()
    loads = measured_ground_loads(LOADS, FEET, 20, 0.025)
    for frame in (0, 9, 13, 19):
        row = rows[np.argmin(np.abs(rows[:, 0] - (rows[0, 0] + 0.025 * frame)))]
        for foot, prefix in ((0, ""), (1, "1_")):
            columns = {name: row[header.index(f"{prefix}ground_{name}")]
                       for name in ("force_vx", "force_vy", "force_vz", "force_px",
                                    "force_py", "force_pz", "torque_x", "torque_y", "torque_z")}
            assert np.allclose(loads.forces[frame, foot], [columns["force_vx"],
                               columns["force_vy"], columns["force_vz"]])
            assert np.allclose(loads.points[frame, foot], [columns["force_px"],
                               columns["force_py"], columns["force_pz"]])
            assert np.allclose(loads.moments[frame, foot], [columns["torque_x"],
                               columns["torque_y"], columns["torque_z"]])
    assert loads.forces[:, 0, 1].max() > 1800  # the right foot's peak, about 2.4 body weights


def test_loads_refuse_a_clip_beyond_the_record_and_feet_it_does_not_name():
    with pytest.raises(OsimError, match="the forces cover"):
        measured_ground_loads(LOADS, FEET, 200, 0.025)
    with pytest.raises(OsimError, match="not among the feet"):
        measured_ground_loads(LOADS, ("R_pes",), 20, 0.025)


def test_static_opt_applies_the_record_and_its_file_balances(rankin, tmp_path):
    """``--ground-forces``: the file's ground forces are the record's, at its centres of
    pressure with its free torques; a foot stands where it carries > 5 % of body weight; the
    balance recomputes from the file with MuJoCo alone."""
    out = tmp_path / "run.npz"
    assert static_opt_main(["--clip", "rankin2016_run", *MODEL_ARGS, "--feet", "R_pes",
                            "--feet", "L_pes", "--ground-forces", str(LOADS),
                            "--out-file", str(out)]) == 0
    result = dict(np.load(out))
    loads = measured_ground_loads(LOADS, FEET, len(result["time_s"]), 0.025)
    assert np.array_equal(result["contact_forces"], loads.forces)
    assert np.array_equal(result["contact_points"], loads.points)
    weight = rankin.body_mass.sum() * np.linalg.norm(rankin.opt.gravity)
    assert np.array_equal(result["stance"], loads.forces[..., 1] > 0.05 * weight)  # y is up
    assert 0 < result["stance"][:, 0].mean() < 1
    assert file_imbalance(rankin, result, range(len(result["time_s"]))) < 1e-6


def test_cyclic_clips_of_another_model(rankin, tmp_path, capsys):
    """Rankin's run, one stride, repeated: its forward translation (pelvis_tx, not the
    ostrich's root_x) advances by the stride each repeat; the clip needs its model's tables."""
    source = load_clip("rankin2016_run", "Rankin2016_Ostrich")
    clip, _ = cyclic_clip(rankin, source, 0, 30, repeats=3)
    forward = source.joint_names.index("pelvis_tx")
    stride = source.qpos[30, forward] - source.qpos[0, forward]
    assert clip.qpos[60, forward] - clip.qpos[30, forward] == pytest.approx(stride)
    assert np.all(np.diff(clip.qpos[:, forward]) > 0)  # running forward throughout
    shipped = load_clip("rankin2016_run_cyclic", "Rankin2016_Ostrich")
    assert np.allclose(shipped.qpos, clip.qpos, atol=1e-12)  # scripts/import_rankin2016.sh
    assert mocap_main(["cyclic", "--clip", "rankin2016_run", "--model", "Rankin2016_Ostrich",
                       "--frames", "0:30", "--out-file", str(tmp_path / "c.npz")]) == 2
    assert "need that model's --tables and --specs" in capsys.readouterr().err
    assert mocap_main(["cyclic", "--clip", "rankin2016_run", "--model", "Rankin2016_Ostrich",
                       *MODEL_ARGS, "--frames", "0:30", "--repeats", "2",
                       "--out-file", str(tmp_path / "c.npz")]) == 0
    assert np.load(tmp_path / "c.npz")["qpos"].shape == (60, rankin.nq)


def test_the_shipped_ostrich_copy_of_the_cyclic_run_is_the_commands(models):
    """clips/ostrich/rankin2016_run_cyclic: the retargeted run, 0:30 repeated three times."""
    clip, _ = cyclic_clip(models["full"], load_clip("rankin2016_run"), 0, 30, repeats=3)
    assert np.allclose(load_clip("rankin2016_run_cyclic").qpos, clip.qpos, atol=1e-12)


def test_an_ostrich_clip_takes_a_y_up_record_turned(models):
    """``up="y"``: every vector of the record turned a quarter turn about x (y up becomes
    z up, z becomes -y), feet matched ignoring case (R_pes loads r_pes)."""
    as_recorded = measured_ground_loads(LOADS, FEET, 20, 0.025)
    turned = measured_ground_loads(LOADS, ("r_pes", "l_pes"), 20, 0.025, up="y")
    for name in ("forces", "points", "moments"):
        x, y, z = np.moveaxis(getattr(as_recorded, name), -1, 0)
        assert np.array_equal(getattr(turned, name), np.stack([x, -z, y], axis=-1))
    assert turned.forces[..., 2].max() > 1800  # vertical, now along z


def test_static_opt_on_our_ostrich_takes_the_y_up_record(models, tmp_path):
    """The retargeted run on our z-up ostrich with ``--ground-forces-up y``: the plates' loads
    land on r_pes / l_pes turned to z up, and the file balances with MuJoCo alone."""
    out = tmp_path / "ours.npz"
    assert static_opt_main(["--clip", "rankin2016_run", "--ground-forces", str(LOADS),
                            "--ground-forces-up", "y", "--out-file", str(out)]) == 0
    result = dict(np.load(out))
    assert list(result["contact_bodies"]) == ["r_pes", "l_pes"]
    vertical = result["contact_forces"][..., 2]
    assert vertical.max() > 1800 and vertical.min() >= 0  # up is z now, and pushes only
    weight = models["full"].body_mass.sum() * np.linalg.norm(models["full"].opt.gravity)
    assert np.array_equal(result["stance"], vertical > 0.05 * weight)
    assert file_imbalance(models["full"], result, range(len(result["time_s"]))) < 1e-6


def test_the_root_balance_with_measured_loads_is_mujocos_after_a_translation(rankin):
    """With the plates' loads fixed at their world points, the linearised root rows after a
    root translation equal MuJoCo's own (inverse dynamics less the loads) on the moved clip."""
    from workbench.clips import with_qpos
    from workbench.inverse.root_problem import frame_residuals, root_problem

    clip = load_clip("rankin2016_run", "Rankin2016_Ostrich")
    loads = measured_ground_loads(LOADS, FEET, clip.frames, clip.timestep_s)
    problem = root_problem(rankin, clip, np.zeros((clip.frames, 2), bool), feet=FEET,
                           measured=(loads.forces, loads.points, loads.moments))
    assert np.allclose(problem.bias / problem.scale, mujoco_root_rows(rankin, clip, loads, FEET),
                       atol=1e-6)
    time = np.arange(clip.frames) * clip.timestep_s
    delta = np.sin(2 * np.pi * 2.0 * time)[:, None] * np.array([0.01, 0.005, -0.008, 0, 0, 0])
    qpos = clip.qpos.copy()
    qpos[:, :6] += delta
    expected = mujoco_root_rows(rankin, with_qpos(rankin, clip, qpos), loads, FEET)
    predicted = frame_residuals(problem, delta) / problem.scale
    change = np.abs(expected - problem.bias / problem.scale).max()
    assert change > 1.0 and np.abs(predicted - expected).max() < 1e-6 * change + 1e-6


def test_residual_reduction_moves_the_root_against_the_plates(rankin, tmp_path):
    """``--ground-forces`` with ``--residual-passes``: the record stays as measured, the root
    residuals fall, and the file balances on the moved model with MuJoCo alone."""
    from workbench.inverse.com_adjustment import shifted_model

    out = tmp_path / "rra.npz"
    assert static_opt_main(["--clip", "rankin2016_run", *MODEL_ARGS, "--feet", "R_pes",
                            "--feet", "L_pes", "--ground-forces", str(LOADS),
                            "--residual-passes", "2", "--out-file", str(out)]) == 0
    result = dict(np.load(out))
    loads = measured_ground_loads(LOADS, FEET, len(result["time_s"]), 0.025)
    assert np.array_equal(result["contact_forces"], loads.forces)
    assert np.abs(result["root_shift"]).max() > 0
    before = static_opt_main(["--clip", "rankin2016_run", *MODEL_ARGS, "--feet", "R_pes",
                              "--feet", "L_pes", "--ground-forces", str(LOADS),
                              "--out-file", str(tmp_path / "before.npz")])
    assert before == 0
    first = np.load(tmp_path / "before.npz")["residuals"]
    assert np.sqrt((result["residuals"][:, :3] ** 2).sum(1)).mean() < \
        0.6 * np.sqrt((first[:, :3] ** 2).sum(1)).mean()
    moved = shifted_model(rankin, result["com_shift"])
    assert file_imbalance(moved, result, range(len(result["time_s"]))) < 1e-6

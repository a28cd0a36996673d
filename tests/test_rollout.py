"""ostrich-rollout: excitations recorded, video and strip rendered offscreen."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
from PIL import Image

from workbench.control.cli import rollout_main
from workbench.control.rollout import RolloutConfig, run


def test_rollout_records_excitations_within_the_muscle_range(tmp_path):
    out = tmp_path / "run.npz"
    result = run(RolloutConfig(task="ostrich/neck_reach", steps=30, record=out))
    record = np.load(out)
    assert record["excitations"].shape == (30, 52) and record["qpos"].shape == (30, 36)
    assert record["excitations"].min() >= 0.0 and record["excitations"].max() <= 1.0
    assert np.allclose(np.diff(record["time_s"])[:5], 0.025)
    assert record["actuator_names"][0] == "longus_colli_dorsali"
    assert np.array_equal(record["rewards"], result.rewards) and result.unstable_steps == 0


def test_rollout_cli_writes_video_and_strip(tmp_path, capsys):
    video, strip = tmp_path / "run.mp4", tmp_path / "run.png"
    code = rollout_main(["--task", "ostrich/mocap_tracking", "--mode", "play", "--steps", "4",
                         "--video", str(video), "--strip", str(strip), "--width", "160",
                         "--height", "128", "--strip-frames", "2"])
    assert code == 0 and "4 steps" in capsys.readouterr().out
    assert Image.open(strip).size == (320, 128)
    frames = imageio.mimread(video)
    assert len(frames) == 4 and frames[0].shape == (128, 160, 3)


def test_the_clip_reference_is_drawn_beside_the_model():
    from workbench.control import load
    from workbench.control.rollout import _Painter

    env = load("ostrich", "mocap_tracking", {"mode": "test", "random": 0})
    env.reset()
    painter = _Painter(env, RolloutConfig(width=160, height=120))
    with_reference = painter(env.physics).astype(int)
    painter.reference = None
    alone = painter(env.physics).astype(int)
    changed = np.abs(with_reference - alone).sum(axis=2) > 30
    assert changed.sum() > 200
    columns = np.flatnonzero(changed.any(axis=0))
    assert columns.mean() > 80  # ahead of the model (right half, seen from the side camera)


def test_rollout_cli_rejects_unknown_task(capsys):
    assert rollout_main(["--task", "ostrich/fly", "--steps", "1"]) == 2
    assert "unknown task ostrich/fly" in capsys.readouterr().err


def test_rollout_file_is_what_the_emg_report_reads(tmp_path, capsys):
    from workbench.emg.cli import main as report_main
    from workbench.emg.compare import load_excitations

    path = tmp_path / "run.npz"
    run(RolloutConfig(task="ostrich/run", policy="zero", steps=8, record=path))
    arrays = load_excitations(path)  # same keys as static optimisation's file
    assert arrays["foot_forces"].shape == (8, 2) and arrays["foot_forces"].min() >= 0
    assert arrays["stance"].any()  # the bird lands on its feet
    carried = np.median(arrays["foot_forces"].sum(axis=1))
    assert 0.5 * 771 < carried < 2.0 * 771  # about its weight, 78.6 kg * 9.81
    # simulated with the published damping: 5 N m s/rad on every degree of freedom (56)
    assert arrays["joint_damping"].shape == (56,) and np.all(arrays["joint_damping"] == 5.0)
    # 0.2 s of standing holds no complete stride: a clear message, no report.
    assert report_main(["--excitations", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "no complete stride" in capsys.readouterr().err and not (tmp_path / "r").exists()


def test_first_episode_stops_the_recording_where_the_episode_ends():
    result = run(RolloutConfig(task="ostrich/run", policy="zero", steps=400, first_episode=True))
    # without excitation the bird collapses well within 10 s: one episode, cut where it fell
    assert result.episodes == 1 and 0 < len(result.rewards) < 400
    assert np.all(np.diff(result.record["time_s"]) > 0)

"""ostrich-mocap cyclic: a section repeated into a cyclic clip, checked by hand on a periodic
motion and on a real clip's section."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.clips import Clip, load_clip
from workbench.mocap.cli import main as mocap_main
from workbench.mocap.cyclic import cyclic_qpos


def _periodic(frames=200, period=40, dt=0.025):
    t = np.arange(frames) * dt
    phase = 2 * np.pi * np.arange(frames) / period
    qpos = np.column_stack([1.2 * t, 0.3 * np.sin(phase), 0.2 * np.cos(2 * phase)])
    return Clip("synthetic", qpos, np.gradient(qpos, dt, axis=0), ("root_x", "a", "b"),
                ("body",), np.zeros((frames, 1, 3)), np.zeros((frames, 1, 3, 3)), dt)


def test_a_whole_period_repeats_the_motion_itself():
    """A section of exactly one period has no mismatch: the cyclic clip is the motion going on
    (root_x advancing 1.2 m/s x 1 s per repeat), to within the blend's Hermite curve."""
    clip = _periodic()
    qpos, joins = cyclic_qpos(clip, 20, 60, repeats=3, blend=2)
    assert qpos.shape == (120, 3) and joins.position_mismatch == pytest.approx(0, abs=1e-12)
    expected = clip.qpos[20:140] - clip.qpos[20, 0] * np.array([1, 0, 0]) + \
        np.array([clip.qpos[20, 0], 0, 0])
    # a cubic Hermite over h = 0.1 s errs by up to h**4 / 384 max|d4q/dt4| = 1.3e-3 rad on b
    assert np.abs(qpos - expected).max() < 2e-3


def test_a_real_section_becomes_periodic_and_smooth():
    clip = load_clip("cyclic")
    qpos, joins = cyclic_qpos(clip, 100, 160, repeats=3, blend=4)
    length = 60
    away = np.r_[10:50]  # frames away from the blends
    step = qpos[away + length] - qpos[away]
    forward = clip.joint_names.index("root_x")
    assert np.allclose(np.delete(step, forward, axis=1), 0, atol=1e-12)  # periodic
    assert np.allclose(step[:, forward], clip.qpos[160, forward] - clip.qpos[100, forward])
    jumps = np.abs(np.diff(qpos, axis=0))
    at_join = jumps[length - 4:length + 4].max(axis=0)
    elsewhere = np.delete(jumps, np.r_[length - 4:length + 4, 2 * length - 4:2 * length + 4],
                          axis=0).max(axis=0)
    assert np.all(at_join <= 1.5 * elsewhere + 1e-9)  # no step at the join
    assert joins.position_mismatch > 0


def test_cli_writes_a_clip_and_refuses_bad_sections(tmp_path, capsys):
    out = tmp_path / "c.npz"
    assert mocap_main(["cyclic", "--clip", "cyclic", "--frames", "100:160", "--repeats", "2",
                       "--out-file", str(out)]) == 0
    assert "join mismatch" in capsys.readouterr().out
    made = np.load(out)
    assert made["qpos"].shape[0] == 120
    assert mocap_main(["cyclic", "--clip", "cyclic", "--frames", "100", "--out-file",
                       str(tmp_path / "d.npz")]) == 2
    assert "--frames must be START:STOP" in capsys.readouterr().err
    assert mocap_main(["cyclic", "--clip", "cyclic", "--frames", "100:105", "--out-file",
                       str(tmp_path / "d.npz")]) == 2
    assert "at least 16 frames" in capsys.readouterr().err
    assert mocap_main(["cyclic", "--clip", "cyclic", "--frames", "100:160", "--out-file",
                       str(out)]) == 2  # not overwritten
    assert not (tmp_path / "d.npz").exists()

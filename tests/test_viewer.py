"""ostrich-view: keys and muscle colours by hand, the offscreen frame, and a real window under
Xvfb whose screenshot shows the bird."""

import os
import signal
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from workbench.build import build_model
from workbench.control.cli import view_main
from workbench.control.viewer import KEYS, Motion, Player, colour_muscles


def test_keys_play_pause_step_and_speed():
    player = Player(Motion(np.zeros((10, 3)), 0.1), frame=2, speed=1.0)
    player.advance(0.25)
    assert player.frame == 4  # 0.2 + 0.25 s at 0.1 s a frame
    player.key(KEYS["pause"])
    player.advance(5.0)
    assert player.frame == 4
    player.key(KEYS["forward"]), player.key(KEYS["forward"]), player.key(KEYS["back"])
    assert player.frame == 5
    player.key(KEYS["faster"]), player.key(KEYS["pause"])
    player.advance(0.1)
    assert player.frame == 7 and player.speed == 2.0
    player.key(KEYS["slower"]), player.key(KEYS["slower"])
    assert player.speed == 0.5


def test_muscles_are_coloured_by_excitation_by_hand():
    model = build_model("legs")
    excitations = np.linspace(0, 1, model.nu)
    colour_muscles(model, excitations)
    for actuator in (0, model.nu // 2, model.nu - 1):
        tendon = model.actuator_trnid[actuator, 0]
        e = excitations[actuator]
        assert np.allclose(model.tendon_rgba[tendon], (e, 0.15, 1 - e, 1.0))


def test_out_file_renders_the_clips_frame(tmp_path, capsys):
    from PIL import Image

    first, later = tmp_path / "a.png", tmp_path / "b.png"
    for frame, path in ((0, first), (300, later)):
        assert view_main(["--variant", "legs", "--clip", "cyclic", "--frame", str(frame),
                          "--out-file", str(path), "--width", "160", "--height", "120"]) == 0
    a, b = (np.asarray(Image.open(p), dtype=float) for p in (first, later))
    assert a.shape == (120, 160, 3) and a.std() > 5 and np.abs(a - b).mean() > 1
    assert view_main(["--variant", "legs", "--clip", "cyclic", "--frame", "5000",
                      "--out-file", str(tmp_path / "c.png")]) == 2
    assert "--frame 5000 is outside" in capsys.readouterr().err


def _bird_pixels(shot: np.ndarray) -> int:
    """Bone (beige) and muscle (red) pixels: warm, where the viewer's sky and floor are blue
    and its loading text white (``shot``: BGR, as mss grabs)."""
    red, green, blue = shot[..., 2], shot[..., 1], shot[..., 0]
    return int(((red > blue + 25) & (red > 110) & (green < red)).sum())


def test_a_real_window_shows_the_bird_under_xvfb(tmp_path):
    """Xvfb and Mesa's GL come from Debian's packages (scripts/install_system_deps.sh)."""
    import mss

    server = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "1024x768x24",
                               "-nolisten", "tcp"], stdout=subprocess.PIPE, text=True)
    try:
        display = f":{server.stdout.readline().strip()}"  # Xvfb says its display once ready
        with mss.MSS(display=display) as screen:
            before = np.array(screen.grab(screen.monitors[0]))[..., :3]
        env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw"}
        viewer = subprocess.Popen(
            [sys.executable, "-c", "import sys; from workbench.control.cli import view_main; "
             "sys.exit(view_main(sys.argv[1:]))", "--variant", "legs", "--clip", "cyclic",
             "--frame", "300"], env=env, stderr=subprocess.PIPE, text=True,
            # a suite started in the background (CI, nohup ... &) ignores SIGINT, and a child
            # inherits that: give the viewer Ctrl-C's default, as a terminal would
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            lines = []
            for line in viewer.stderr:  # the handshake: the window shows its first frame
                lines.append(line)
                if line.strip() == "viewer open":
                    break
            assert lines and lines[-1].strip() == "viewer open", "".join(lines)
            # the window then draws in its own thread: grab until the bird is on the screen
            with mss.MSS(display=display) as screen:
                for _ in range(20000):  # bounded: about 2 minutes of grabs
                    shot = np.array(screen.grab(screen.monitors[0]))[..., :3].astype(float)
                    if _bird_pixels(shot) > 2000 or viewer.poll() is not None:
                        break
        finally:
            viewer.send_signal(signal.SIGINT)
            viewer.communicate(timeout=300)  # a bound, not a wait: it exits on the signal
    finally:
        server.terminate()
        server.wait(timeout=30)
    assert before.std() == pytest.approx(0.0)  # an empty screen
    assert shot.std() > 20  # the viewer's scene: floor, sky and the bird
    assert _bird_pixels(shot) > 2000
    from PIL import Image

    Image.fromarray(shot[..., ::-1].astype(np.uint8)).save(tmp_path / "screen.png")


def test_a_rollout_record_is_replayed_with_its_muscles_coloured(tmp_path, capsys):
    from PIL import Image

    from workbench.control.rollout import RolloutConfig
    from workbench.control.rollout import run as rollout
    from workbench.control.viewer import ViewConfig, load_motion, pose

    record = tmp_path / "neck.npz"
    rollout(RolloutConfig(task="ostrich/neck_reach", policy="random", steps=20, record=record))
    model = build_model("neck")
    motion = load_motion(ViewConfig(variant="neck", rollout=record), model)
    assert motion.qpos.shape == (20, model.nq) and motion.excitations.shape == (20, model.nu)
    data = mujoco.MjData(model)
    pose(model, data, motion, 7)  # frame 7: its qpos, its excitations as colours
    assert np.allclose(data.qpos, np.load(record)["qpos"][7])
    tendon = model.actuator_trnid[3, 0]
    assert model.tendon_rgba[tendon][0] == pytest.approx(np.load(record)["excitations"][7, 3])
    assert view_main(["--variant", "neck", "--rollout", str(record), "--frame", "7",
                      "--out-file", str(tmp_path / "f.png"), "--width", "120",
                      "--height", "90"]) == 0
    assert np.asarray(Image.open(tmp_path / "f.png")).shape == (90, 120, 3)
    assert view_main(["--variant", "full", "--rollout", str(record),
                      "--out-file", str(tmp_path / "g.png")]) == 2
    assert "--variant full has" in capsys.readouterr().err

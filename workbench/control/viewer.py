"""``ostrich-view``: a built model, a clip or a rollout in MuJoCo's interactive viewer.

``run(ViewConfig(...))`` poses the model (``--variant``) frame by frame from a motion clip
(``--clip``, at its own frame rate) or a rollout record (``--rollout``, the ``.npz`` of
``ostrich-rollout --record``, 0.025 s a step), or shows the model at rest when given neither.
With a rollout its muscles are coloured by the excitation MuJoCo received at each step (blue
0 -> red 1). Keys in the viewer: space plays and pauses, ``.`` and ``,`` step a frame forward
and back (paused), ``+``/``=`` and ``-`` double and halve the speed; MuJoCo's own keys work too
(Tab and Shift-Tab show its panels). With ``--out-file
FILE.png`` one frame (``--frame``) is rendered offscreen instead, with no window.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from workbench.build import build_model
from workbench.build.render import offscreen_renderer, scene_camera, write_png
from workbench.clips import clip_of_fewer_joints, load_clip
from workbench.config import option, path_field
from workbench.errors import WorkbenchError
from workbench.npz_files import read_npz
from workbench.outputs import FORCE_HELP, check_new_output

KEYS = {"pause": 32, "forward": 46, "back": 44, "faster": 61, "faster_shift": 334,
        "slower": 45}
"""GLFW key codes: space, period, comma, equal (and keypad +), minus."""
ROLLOUT_STEP_S = 0.025


@dataclass
class ViewConfig:
    """What ``ostrich-view`` shows."""

    variant: str = option("model variant to show (a name in model.yaml)", "full")
    clip: str | None = option("motion clip to play (a name from list_clips)", None)
    rollout: Path | None = path_field("rollout record to play (.npz of ostrich-rollout --record)")
    frame: int = option("first frame (and the one --out-file renders)", 0)
    speed: float = option("playback speed, 1 = real time", 1.0)
    frames: int = option("stop after showing this many frames (0: until the window closes)", 0)
    out_file: Path | None = path_field("render one frame offscreen into this PNG instead")
    force: bool = option(FORCE_HELP, False)
    camera: str = option("camera of --out-file: a model camera or 'free'", "free")
    width: int = option("--out-file width in pixels", 960)
    height: int = option("--out-file height in pixels", 720)


@dataclass
class Motion:
    """Joint positions per frame, the frame time step (s) and, for rollouts, excitations."""

    qpos: np.ndarray
    timestep_s: float
    excitations: np.ndarray | None = None


def load_motion(config: ViewConfig, model: mujoco.MjModel) -> Motion:
    """The frames to show (ValueError naming the option for a file that does not fit)."""
    if config.clip and config.rollout:
        raise WorkbenchError("give --clip or --rollout, not both")
    if config.clip:
        clip = load_clip(config.clip)
        if len(clip.joint_names) > model.njnt:  # e.g. legs: the neck's joints welded
            clip = clip_of_fewer_joints(model, clip)
        motion = Motion(clip.qpos, clip.timestep_s)
    elif config.rollout:
        motion = _rollout_motion(Path(config.rollout), model)
    else:
        motion = Motion(model.qpos0[None].copy(), ROLLOUT_STEP_S)
    if motion.qpos.shape[1] != model.nq:
        raise WorkbenchError(f"--{'clip' if config.clip else 'rollout'} has {motion.qpos.shape[1]} "
                             f"joint positions per frame; --variant {config.variant} has {model.nq}")
    if not 0 <= config.frame < len(motion.qpos):
        raise WorkbenchError(f"--frame {config.frame} is outside 0..{len(motion.qpos) - 1}")
    return motion


def _rollout_motion(path: Path, model: mujoco.MjModel) -> Motion:
    if not path.is_file():
        raise FileNotFoundError(f"--rollout {path}: no such file")
    data = read_npz(path, ["qpos", "excitations"], "a rollout record (ostrich-rollout --record)")
    qpos, excitations = data["qpos"], data["excitations"]
    if excitations.shape[1:] != (model.nu,):
        excitations = None  # another model's actuators: show the motion uncoloured
    return Motion(qpos, ROLLOUT_STEP_S, excitations)


def colour_muscles(model: mujoco.MjModel, excitations: np.ndarray | None) -> None:
    """Each muscle's tendon from blue (excitation 0) to red (1)."""
    if excitations is None:
        return
    for actuator, value in enumerate(np.clip(excitations, 0.0, 1.0)):
        if model.actuator_trntype[actuator] == mujoco.mjtTrn.mjTRN_TENDON:
            model.tendon_rgba[model.actuator_trnid[actuator, 0]] = (value, 0.15, 1.0 - value, 1.0)


def pose(model, data, motion: Motion, frame: int) -> None:
    data.qpos[:] = motion.qpos[frame]
    mujoco.mj_forward(model, data)
    colour_muscles(model, None if motion.excitations is None else motion.excitations[frame])


class Player:
    """Playback state driven by the viewer's keys (module docstring)."""

    def __init__(self, motion: Motion, frame: int, speed: float):
        self.motion, self.time_s, self.speed, self.paused = motion, frame * motion.timestep_s, \
            speed, False

    @property
    def frame(self) -> int:
        return int(self.time_s / self.motion.timestep_s) % len(self.motion.qpos)

    def key(self, code: int) -> None:
        step = self.motion.timestep_s
        if code == KEYS["pause"]:
            self.paused = not self.paused
        elif code in (KEYS["forward"], KEYS["back"]) and self.paused:
            self.time_s += step if code == KEYS["forward"] else -step
        elif code in (KEYS["faster"], KEYS["faster_shift"]):
            self.speed *= 2.0
        elif code == KEYS["slower"]:
            self.speed /= 2.0

    def advance(self, seconds: float) -> None:
        if not self.paused:
            self.time_s += seconds * self.speed


def check(config: ViewConfig) -> None:
    check_new_output(config.out_file, option="--out-file", force=config.force)
    if not (np.isfinite(config.speed) and config.speed > 0):
        raise WorkbenchError(f"--speed must be a positive number, got {config.speed}")
    for name in ("width", "height"):
        if getattr(config, name) < 1:
            raise WorkbenchError(f"--{name} must be at least 1, got {getattr(config, name)}")
    if config.frames < 0:
        raise WorkbenchError(f"--frames must be 0 or more, got {config.frames}")


def run(config: ViewConfig, on_open=None) -> int:
    """Show the motion (module docstring); returns the frames shown. ``on_open`` is called
    once the window shows its first frame (the CLI says so, for scripts and tests)."""
    check(config)
    model = build_model(config.variant)
    motion = load_motion(config, model)
    data = mujoco.MjData(model)
    if config.out_file:
        pose(model, data, motion, config.frame)
        renderer = offscreen_renderer(model, config.width, config.height)
        camera = -1 if config.camera == "free" else config.camera
        renderer.update_scene(data, camera=scene_camera(model, data, camera))
        write_png(renderer.render().copy(), config.out_file)
        renderer.close()
        return 1
    return _interactive(config, model, data, motion, on_open)


def _interactive(config: ViewConfig, model, data, motion: Motion, on_open) -> int:
    import mujoco.viewer

    player, shown = Player(motion, config.frame, config.speed), 0
    with mujoco.viewer.launch_passive(model, data, key_callback=player.key, show_left_ui=False,
                                      show_right_ui=False) as viewer:  # Tab shows the panels
        clock = time.perf_counter()
        while viewer.is_running() and (not config.frames or shown < config.frames):
            with viewer.lock():
                pose(model, data, motion, player.frame)
                if shown == 0:  # follow the bird from its side (the mouse still turns it)
                    viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                    viewer.cam.trackbodyid, viewer.cam.distance = 1, 3.5
                    viewer.cam.azimuth, viewer.cam.elevation = 90.0, -10.0
            viewer.sync()
            shown += 1
            if shown == 1 and on_open:
                on_open()
            time.sleep(max(0.0, 1 / 60 - (time.perf_counter() - clock)))
            now = time.perf_counter()
            player.advance(now - clock)
            clock = now
    return shown

"""Rollouts: run a policy on a task, record excitations, render video and a strip.

``run(RolloutConfig(...)) -> RolloutResult``. The recorded excitations file
(``.npz``: ``time_s``, ``qpos``, ``qvel``, ``excitations`` (the controls
applied), ``activations``, ``rewards``, ``foot_forces`` (N) and ``stance`` per
foot, ``muscle_forces_n``, ``muscle_lengths_m``, ``muscle_velocities_m_s``, ``pelvis_height_m``,
``actuator_names``, ``joint_names``) is per control step, the format ``ostrich-emg-report`` reads.
Rendering is offscreen on the CPU (about 0.5 s per 640x480 frame of the full
model without shadows); in mocap tracking the clip's reference pose is drawn
beside the model (``reference_offset_m`` ahead of it).
"""

from __future__ import annotations

import io
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from tqdm.auto import tqdm

from workbench.build.render import offscreen_renderer, scene_camera
from workbench.config import option, path_field
from workbench.control.policy import load_policy, run_config
from workbench.control.suite import load
from workbench.control.tracking_goals import STANCE_FORCE_N
from workbench.control.training_config import ACTION_OPTIONS, trained_task_kwargs
from workbench.control.workers import flat_observation
from workbench.errors import WorkbenchError
from workbench.outputs import FORCE_HELP, check_new_output, write_files_atomically

REFERENCE_RGBA = (0.35, 0.55, 0.95, 0.6)


@dataclass
class RolloutConfig:
    """What ``ostrich-rollout`` runs and records."""

    task: str = option("task as DOMAIN/TASK, e.g. ostrich/run, ostrich/mocap_tracking", "ostrich/run")
    policy: str = option("policy: random (uniform in [-1, 1]), zero, or the directory of a "
                         "trained policy (ostrich-train --out)", "random")
    steps: int = option("control steps (0.025 s each)", 200)
    seed: int = option("seed of the task and of the random policy", 0)
    clip: str | None = option("clip for ostrich/mocap_tracking", None)
    mode: str | None = option("mode for ostrich/mocap_tracking: train, test or play", None)
    action_mapping: str | None = option("action mapping of the task: affine or published "
                                        "(default: a trained policy's own, else affine)", None)
    feedforward: Path | None = path_field(
        "mocap tracking: play this static-optimisation file's excitations of the clip, the "
        "policy's actions a correction around them (--policy zero: the solution open-loop; "
        "workbench.control.feedforward)")
    video: Path | None = path_field("write an MP4 video here")
    strip: Path | None = path_field("write a PNG strip of frames here")
    record: Path | None = path_field("per-step record to write (.npz: time, qpos, qvel, excitations, "
                                     "activations, muscle forces ...)")
    force: bool = option(FORCE_HELP, False)
    camera: str = option("camera name of the model, or 'free' for a free side view", "side")
    width: int = option("frame width in pixels", 640)
    height: int = option("frame height in pixels", 480)
    strip_frames: int = option("frames in the PNG strip", 6)
    reference_offset_m: float = option("forward offset of the drawn clip reference (mocap tasks)", 1.2)
    full_quality: bool = option("render shadows and reflections (about 3x slower)", False)
    first_episode: bool = option("stop when the first episode ends (one continuous "
                                 "recording, as the EMG report needs)", False)
    progress: bool = option("show a progress bar", False)


@dataclass
class RolloutResult:
    rewards: np.ndarray
    episodes: int
    unstable_steps: int
    record: dict[str, np.ndarray] = field(repr=False)
    frames: list[np.ndarray] = field(default_factory=list, repr=False)


def _task_kwargs(config: RolloutConfig) -> dict:
    kwargs = {"random": config.seed}
    if config.clip is not None:
        kwargs["clip"] = config.clip
    if config.mode is not None:
        kwargs["mode"] = config.mode
    trained_space = None
    if Path(config.policy).is_dir() and (Path(config.policy) / "config.json").is_file():
        trained = trained_task_kwargs(run_config(Path(config.policy)), config.policy)  # its actions
        kwargs |= {k: v for k, v in trained.items() if k in ACTION_OPTIONS}
        trained_space = trained.get("action_space", "excitation")
    if config.action_mapping:
        kwargs["action_mapping"] = config.action_mapping
    if config.feedforward is not None:
        if trained_space not in (None, "feedforward"):
            raise WorkbenchError(f"--feedforward: policy {config.policy} was trained with the "
                                 f"{trained_space} action space, not feedforward")
        kwargs["action_space"], kwargs["feedforward"] = "feedforward", str(config.feedforward)
    return kwargs


class _Painter:
    """Offscreen frames of an environment's physics, with the clip reference in play mode."""

    def __init__(self, env, config: RolloutConfig):
        self.model, self.data = env.physics.model.ptr, env.physics.data.ptr
        self.renderer = offscreen_renderer(self.model, config.width, config.height)
        self.camera = -1 if config.camera == "free" else config.camera
        task = env.task
        self.reference = None
        if getattr(task, "clip", None) is not None:
            self.task, self.offset = task, config.reference_offset_m
            self.reference = mujoco.MjData(self.model)
        self.option = mujoco.MjvOption()
        self.full_quality = config.full_quality

    def __call__(self, physics) -> np.ndarray:
        camera = self.camera
        if camera == -1:
            camera = scene_camera(self.model, self.data, -1)
        self.renderer.update_scene(self.data, camera=camera, scene_option=self.option)
        if not self.full_quality:  # shadows and reflections cost ~3x per frame on the CPU
            self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        if self.reference is not None:
            frame = self.task.frame(physics)
            self.reference.qpos[:] = self.task.clip.qpos[frame]
            self.reference.qpos[0] += self.offset  # root_x: beside the model, seen from the side
            mujoco.mj_forward(self.model, self.reference)
            scene, first = self.renderer.scene, self.renderer.scene.ngeom
            mujoco.mjv_addGeoms(self.model, self.reference, self.option, mujoco.MjvPerturb(),
                                mujoco.mjtCatBit.mjCAT_DYNAMIC, scene)
            for index in range(first, scene.ngeom):  # the reference in translucent blue
                scene.geoms[index].rgba[:] = REFERENCE_RGBA
        return self.renderer.render().copy()


def render_frame(env, width: int = 640, height: int = 480, camera: str = "side") -> np.ndarray:
    """One RGB frame of a task environment now (the clip reference too, for tracking)."""
    return _Painter(env, RolloutConfig(width=width, height=height, camera=camera))(env.physics)


def choose_policy(config: RolloutConfig, spec):
    """A function of the time step giving the action: random, zero or a trained policy."""
    if config.policy == "random":
        rng = np.random.default_rng(config.seed)
        return lambda timestep: rng.uniform(-1, 1, spec.shape)
    if config.policy == "zero":
        return lambda timestep: np.zeros(spec.shape)
    if not Path(config.policy).is_dir():
        raise WorkbenchError(f"unknown policy {config.policy!r}; use random, zero or the directory "
                             "of a trained policy")

    policy = load_policy(Path(config.policy))
    if policy.action_size != spec.shape[0]:
        raise WorkbenchError(f"policy {config.policy} has {policy.action_size} actions; "
                             f"{config.task} has {spec.shape[0]}")
    return lambda timestep: policy(flat_observation(timestep.observation)[None])[0]


def _record_step(record: dict, physics, reward) -> None:
    for key, value in (("time_s", physics.data.time), ("qpos", physics.data.qpos),
                       ("qvel", physics.data.qvel), ("excitations", physics.data.ctrl),
                       ("activations", physics.data.act), ("rewards", reward or 0.0),
                       ("foot_forces", physics.feet_contact_forces()),
                       ("pelvis_height_m", _pelvis_height(physics)),
                       ("muscle_forces_n", physics.muscle_forces()),
                       ("muscle_lengths_m", physics.muscle_lengths()),
                       ("muscle_velocities_m_s", physics.muscle_velocities())):
        record.setdefault(key, []).append(np.array(value, dtype=float, copy=True))


def _pelvis_height(physics) -> float:
    """The pelvis height (m), NaN for a model without one (the neck's)."""
    site = physics.PELVIS_SITE
    if site is not None and site not in physics.named.data.site_xpos.axes.row.names:
        return float("nan")
    return physics.pelvis_height()


def check(config: RolloutConfig) -> None:
    """ValueError naming the option for a count or size that cannot work."""
    for option_name in ("video", "strip", "record"):
        check_new_output(getattr(config, option_name), option=f"--{option_name}",
                         force=config.force)
    for name in ("steps", "width", "height", "strip_frames"):
        if getattr(config, name) < 1:
            raise WorkbenchError(f"--{name.replace('_', '-')} must be at least 1, got "
                                 f"{getattr(config, name)}")


def run(config: RolloutConfig) -> RolloutResult:
    """Run ``config.policy`` on ``config.task`` for ``config.steps`` control steps."""
    check(config)
    domain, _, task = config.task.partition("/")
    env = load(domain, task, _task_kwargs(config))
    act = choose_policy(config, env.action_spec())
    painter = _Painter(env, config) if config.video or config.strip else None
    record: dict[str, list] = {}
    frames, episodes = [], 1
    timestep = env.reset()
    for _ in tqdm(range(config.steps), desc=config.task, disable=not config.progress):
        timestep = env.step(act(timestep))
        physics = env.physics
        _record_step(record, physics, timestep.reward)
        if painter:
            frames.append(painter(physics))
        if timestep.last():
            if config.first_episode:
                break
            episodes += 1
            timestep = env.reset()
    arrays = {k: np.array(v) for k, v in record.items()}
    arrays["stance"] = arrays["foot_forces"] > STANCE_FORCE_N  # as the EMG report expects
    arrays["actuator_names"] = np.array([env.physics.model.id2name(i, "actuator")
                                         for i in range(env.physics.model.nu)])
    arrays["joint_names"] = np.array([env.physics.model.id2name(i, "joint")
                                      for i in range(env.physics.model.njnt)])
    arrays["joint_damping"] = env.physics.model.dof_damping.copy()  # what it was simulated with
    result = RolloutResult(arrays["rewards"], episodes, env.unstable_steps, arrays, frames)
    _write(result, config)
    return result


def strip_image(frames: list[np.ndarray], count: int) -> np.ndarray:
    """``count`` evenly spaced frames side by side."""
    chosen = np.linspace(0, len(frames) - 1, min(count, len(frames))).round().astype(int)
    return np.concatenate([frames[i] for i in chosen], axis=1)


def _mp4(frames: list[np.ndarray], fps: int = 40) -> bytes:
    """H.264 video of ``frames`` (ffmpeg from the imageio-ffmpeg package)."""
    import imageio.v2 as imageio

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "video.mp4"
        imageio.mimwrite(path, frames, fps=fps, codec="libx264", macro_block_size=16)
        return path.read_bytes()


def _write(result: RolloutResult, config: RolloutConfig) -> None:
    files: dict[Path, bytes] = {}
    if config.record:
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **result.record)
        files[config.record] = buffer.getvalue()
    if config.strip and result.frames:
        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(strip_image(result.frames, config.strip_frames)).save(buffer, format="PNG")
        files[config.strip] = buffer.getvalue()
    if config.video and result.frames:
        files[config.video] = _mp4(result.frames)
    write_files_atomically(files)

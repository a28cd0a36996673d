"""Mocap tracking: follow a motion clip with the muscles.

Reward per step: the product over the clip's bodies (matched by name) of
exp(-0.2 * |p_ref - p|) * exp(-0.1 * theta), p the inertial-frame position
(m) and theta the angle (rad) between reference and simulated inertial-frame
orientations. The episode ends when the reward falls below 0.01 (terminal)
or the clip runs out (time limit); a residual cost (``residual``, see
``workbench.control.residuals``) is subtracted from the reward but not from
the termination test, and so is an effort cost (``effort`` x the sum of squared
excitations; default 0, the published reward). Modes: ``train`` starts at a uniformly
drawn frame (not among the last 20) with Gaussian noise of 0.02 on the joint
positions and the clip's joint velocities; ``test`` starts at frame 0 without
noise; ``play`` replays the clip (actions are ignored).

With ``observe_reference`` the observation also holds where the clip goes next:
``reference_offsets``, the clip's joint positions at the next frame less the bird's (the root's
slides in m, hinges in rad; the frame the step's reward is scored at), and
``reference_velocities``, the clip's joint velocities there less the bird's, as DeepMimic-style
trackers observe their target beside a phase (here ``time_left``).

With ``action_space="feedforward"`` and ``feedforward`` a static-optimisation file of the clip,
actions are corrections around the solution's excitations (``workbench.control.feedforward``).
"""

from __future__ import annotations

import collections
from typing import Literal

import mujoco
import numpy as np

from workbench.clips import Clip
from workbench.control.actions import Mapping
from workbench.control.feedforward import DEFAULT_SPAN, Feedforward
from workbench.control.tasks import OstrichTask
from workbench.errors import WorkbenchError

Mode = Literal["train", "test", "play"]


def rotation_angles(reference: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """Angles (rad) between pairs of rotation matrices, shapes (B, 3, 3)."""
    relative = np.einsum("bji,bjk->bik", reference, actual)
    cosine = (np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arccos(np.clip(cosine, -1.0, 1.0))


def tracking_terms(ref_pos, ref_mat, pos, mat) -> np.ndarray:
    """Each body's term of the reward's exponent, 0.2 |p_ref - p| + 0.1 theta (m, rad)."""
    distances = np.linalg.norm(np.asarray(ref_pos) - np.asarray(pos), axis=1)
    return 0.2 * distances + 0.1 * rotation_angles(np.asarray(ref_mat), np.asarray(mat))


def tracking_reward(ref_pos, ref_mat, pos, mat) -> float:
    """The tracking reward for bodies at ``pos``/``mat`` against the reference."""
    return float(np.exp(-tracking_terms(ref_pos, ref_mat, pos, mat).sum()))


class MocapTracking(OstrichTask):
    """Track ``clip`` (see module docstring)."""

    reward_range = (0.0, 1.0)
    min_reward, noise, tail = 0.01, 0.02, 20

    def __init__(self, clip: Clip, mode: Mode = "train", action_mapping: Mapping = "affine",
                 random=None, residual=None, action_space: str = "excitation", feedback=None,
                 effort: float = 0.0, observe_reference: bool = False,
                 feedforward: str | None = None, feedforward_span: float = DEFAULT_SPAN):
        super().__init__(action_mapping, random, residual, action_space, feedback, effort)
        if (action_space == "feedforward") != (feedforward is not None):
            raise WorkbenchError("the feedforward action space needs a static-optimisation file "
                                 "of the clip (feedforward), and such a file needs that space")
        self.feedforward = Feedforward(feedforward, clip.frames, feedforward_span) \
            if feedforward is not None else None
        self._muscle_names: list[str] | None = None
        if not isinstance(observe_reference, bool):
            raise WorkbenchError(f"observe_reference must be True or False, got {observe_reference!r}")
        self.observe_reference = observe_reference
        self._reference = None
        if mode not in ("train", "test", "play"):
            raise WorkbenchError(f"unknown mode {mode!r}; use train, test or play")
        self.clip, self.mode, self.start = clip, mode, 0
        self._bodies = None

    def _body_ids(self, physics) -> np.ndarray:
        if self._bodies is None:
            names = physics.named.data.xipos.axes.row.names
            missing = [b for b in self.clip.body_names if b not in names]
            if missing:
                raise WorkbenchError(f"clip {self.clip.name!r} has bodies the model lacks: {missing[:5]}")
            self._bodies = np.array([names.index(b) for b in self.clip.body_names])
        return self._bodies

    def frame(self, physics) -> int:
        return min(self.start + int(round(physics.data.time / self.clip.timestep_s)),
                   self.clip.frames - 1)

    def _set_frame(self, physics, frame: int, noise: float = 0.0) -> None:
        qpos = self.clip.qpos[frame].copy()
        if noise:  # clips hold hinge and slide joints only: joint j is qpos[j]
            hinge = ~physics.root_joints()
            qpos[hinge] += self.random.normal(0.0, noise, int(hinge.sum()))
        physics.data.qpos[:] = qpos
        physics.data.qvel[:] = self.clip.qvel[frame]

    def initialize_episode(self, physics):
        self._body_ids(physics)
        if self.mode == "train":
            self.start = int(self.random.randint(0, max(1, self.clip.frames - self.tail)))
        else:
            self.start = 0
        with physics.reset_context():
            self._set_frame(physics, self.start, self.noise if self.mode == "train" else 0.0)
        super().initialize_episode(physics)

    def after_step(self, physics):
        if self.mode == "play":  # keep the clock running: no reset, just the clip's state
            self._set_frame(physics, self.frame(physics))
            physics.forward()

    def reference_muscles(self, physics) -> tuple[np.ndarray, np.ndarray]:
        """The clip's muscle lengths (m) and velocities (m/s) per frame, (frames, muscles)."""
        if self._reference is None:
            model, muscles = physics.model.ptr, physics.muscle_ids()
            data = mujoco.MjData(model)
            lengths, velocities = [], []
            for frame in range(self.clip.frames):
                data.qpos[:], data.qvel[:] = self.clip.qpos[frame], self.clip.qvel[frame]
                mujoco.mj_forward(model, data)
                lengths.append(data.actuator_length[muscles].copy())
                velocities.append(data.actuator_velocity[muscles].copy())
            self._reference = np.array(lengths), np.array(velocities)
        return self._reference

    def feedforward_controls(self, physics, action):
        """``feedforward``: static optimisation's excitations at the next frame + span x a."""
        muscles = physics.muscle_ids()
        if len(muscles) != physics.model.nu:
            raise WorkbenchError("the feedforward action space needs a model whose actuators "
                                 "are all muscles")
        if self._muscle_names is None:
            self._muscle_names = [physics.model.id2name(i, "actuator") for i in muscles]
        controls = np.zeros(physics.model.nu)
        controls[muscles] = self.feedforward.excitations_at(self.frame(physics), action,
                                                            self._muscle_names)
        return controls

    def length_targets(self, physics, action):
        """``reference``: l* = the clip's length at the next frame + a x span x range."""
        if self.action_space != "reference":
            return super().length_targets(physics, action)
        lengths, velocities = self.reference_muscles(physics)
        frame = min(self.frame(physics) + 1, self.clip.frames - 1)
        low, high = physics.model.actuator_lengthrange[physics.muscle_ids()].T
        span = self.feedback.reference_span * (high - low)
        return lengths[frame] + np.clip(action, -1.0, 1.0) * span, velocities[frame]

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["pelvis_height"] = np.array([physics.pelvis_height()])
        obs["feet_heights"] = physics.feet_heights()
        obs["joint_positions"] = physics.joint_positions()
        obs["joint_velocities"] = physics.joint_velocities()
        self.muscle_observations(physics, obs)
        remaining = (self.clip.frames - 1 - self.frame(physics)) * self.clip.timestep_s
        obs["time_left"] = np.array([remaining])
        if self.observe_reference:
            following = min(self.frame(physics) + 1, self.clip.frames - 1)
            obs["reference_offsets"] = self.clip.qpos[following] - physics.data.qpos
            obs["reference_velocities"] = self.clip.qvel[following] - physics.data.qvel
        return obs

    def tracking_terms(self, physics) -> np.ndarray:
        """Each of the clip's bodies' term of the reward's exponent now (:func:`tracking_terms`)."""
        frame, ids = self.frame(physics), self._body_ids(physics)
        return tracking_terms(self.clip.xipos[frame], self.clip.ximat[frame],
                              physics.data.xipos[ids], physics.data.ximat[ids].reshape(-1, 3, 3))

    def tracking(self, physics) -> float:
        """The tracking reward in [0, 1] (module docstring), before any residual cost."""
        return float(np.exp(-self.tracking_terms(physics).sum()))

    def get_reward(self, physics):
        return self.tracking(physics) - self.costs(physics)

    def success(self, physics) -> bool:
        """The episode reached the clip's last frame (it did not fall off the clip)."""
        return self.frame(physics) >= self.clip.frames - 1

    def get_termination(self, physics):
        if self.mode != "play" and self.tracking(physics) < self.min_reward:
            return 0.0
        if self.frame(physics) >= self.clip.frames - 1:
            return 1.0
        return None

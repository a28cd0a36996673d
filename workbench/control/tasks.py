"""The ostrich tasks: running (muscles or motors) and neck reaching.

Control step 0.025 s over a physics step of 0.0025 s, as in the paper.
Rewards and terminations read :class:`OstrichPhysics` quantities only.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from workbench.control.actions import Mapping, to_controls
from workbench.control.muscle_feedback import ACTION_SPACES, LengthFeedback, target_lengths
from workbench.control.physics import OstrichPhysics
from workbench.control.residuals import ACTIONS as RESIDUAL_ACTIONS
from workbench.control.residuals import RootResidual, residual_options
from workbench.errors import WorkbenchError

CONTROL_TIMESTEP = 0.025


@dataclass(frozen=True)
class Goal:
    """A goal task's observation entries: the achieved position, the goal, goal minus achieved
    (or None), and the distance (m) within which an episode ends in success."""

    achieved: str
    desired: str
    difference: str | None
    success_distance: float


class OstrichTask(base.Task):
    """Actions in [-1, 1] mapped onto the actuators (see ``workbench.control.actions``), then,
    with ``residual`` (a :class:`RootResidual` or its fields as a dict), 6 residual root
    actions (see ``workbench.control.residuals``)."""

    reward_range: tuple[float, float] = (-np.inf, np.inf)
    """Documented bounds of the per-step reward."""
    may_diverge = False
    """Whether random actions are known to make the simulation diverge at times."""
    locomotion = True
    """Whether the bird moves over the ground (forward speed is reported)."""

    def __init__(self, action_mapping: Mapping = "affine", random=None,
                 residual: RootResidual | dict | None = None, action_space: str = "excitation",
                 feedback: LengthFeedback | dict | None = None, effort: float = 0.0):
        if action_mapping not in ("affine", "published"):
            raise WorkbenchError(f"unknown action mapping {action_mapping!r}; use 'affine' or "
                                 "'published'")
        if random is not None and not isinstance(random, (int, np.integer, np.random.RandomState)):
            raise WorkbenchError(f"random must be an integer seed or a numpy RandomState, got "
                                 f"{random!r}")
        super().__init__(random=random)
        self.action_mapping = action_mapping
        if isinstance(residual, dict):
            residual = residual_options(**residual)
        self.residual = residual if residual is not None and residual.active else None
        self.residual_actions: np.ndarray | None = None
        if action_space not in ACTION_SPACES:
            raise WorkbenchError(f"unknown action space {action_space!r}; use "
                                 f"{', '.join(ACTION_SPACES)}")
        self.action_space = action_space
        if not (isinstance(effort, (int, float)) and np.isfinite(effort) and effort >= 0):
            raise WorkbenchError(f"effort must be a finite weight >= 0, got {effort!r}")
        self.effort = float(effort)
        self.feedback = LengthFeedback(**feedback) if isinstance(feedback, dict) else \
            (feedback or LengthFeedback())

    def action_size(self, physics) -> int:
        return physics.model.nu + (RESIDUAL_ACTIONS if self.residual else 0)

    def action_spec(self, physics):
        return specs.BoundedArray((self.action_size(physics),), np.float64, -1.0, 1.0,
                                  name="action")

    def set_training_step(self, step: int) -> None:
        """Where the residual bound's schedule stands (control steps of this environment)."""
        if self.residual:
            self.residual.steps = int(step)

    def residual_penalty(self) -> float:
        return self.residual.penalty(self.residual_actions) if self.residual else 0.0

    def costs(self, physics) -> float:
        """What the reward pays for help and effort: the residual cost plus ``effort`` x the sum
        over muscles of the squared excitations MuJoCo received."""
        effort = 0.0
        if self.effort:
            effort = self.effort * float(np.sum(physics.data.ctrl[physics.muscle_ids()] ** 2))
        return self.residual_penalty() + effort

    def initialize_episode(self, physics):
        self.residual_actions = None
        super().initialize_episode(physics)

    def before_step(self, action, physics):
        action = np.asarray(action, dtype=float)
        if action.shape != (self.action_size(physics),):
            raise WorkbenchError(f"action has shape {action.shape}, expected "
                                 f"({self.action_size(physics)},)")
        if self.residual:
            action, self.residual_actions = action[:physics.model.nu], action[physics.model.nu:]
            self.residual.apply(physics, physics.ROOT_BODY, self.residual_actions)
        if self.action_space == "feedforward":
            physics.set_control(self.feedforward_controls(physics, action))
            return
        if self.action_space != "excitation":
            physics.set_control(self.feedback_controls(physics, action))
            return
        muscles = np.zeros(physics.model.nu, dtype=bool)
        muscles[physics.muscle_ids()] = True
        limited = physics.model.actuator_ctrllimited.astype(bool)
        ranges = np.where(limited[:, None], physics.model.actuator_ctrlrange, [-1.0, 1.0])
        physics.set_control(to_controls(action, muscles, self.action_mapping, ranges))

    def feedback_controls(self, physics, action: np.ndarray) -> np.ndarray:
        """Excitations of the muscle-length feedback law (``workbench.control.muscle_feedback``)."""
        muscles = physics.muscle_ids()
        if len(muscles) != physics.model.nu:
            raise WorkbenchError(f"the {self.action_space} action space needs a model whose "
                                 "actuators are all muscles")
        targets, velocities = self.length_targets(physics, action)
        return self.feedback.excitations(physics.model, physics.data, muscles, targets, velocities)

    def feedforward_controls(self, physics, action: np.ndarray) -> np.ndarray:
        """Excitations around a static-optimisation solution (``workbench.control.feedforward``)."""
        raise WorkbenchError("the feedforward action space is for mocap tracking only")

    def length_targets(self, physics, action: np.ndarray):
        """Target lengths (m) of the muscles, and reference velocities (m/s) or None."""
        if self.action_space != "muscle_length":
            raise WorkbenchError(f"the {self.action_space} action space is for mocap tracking only")
        return target_lengths(physics.model, physics.muscle_ids(), action), None

    def muscle_observations(self, physics, obs: dict) -> None:
        if physics.muscle_ids().size:
            obs["muscle_forces"] = physics.muscle_forces()
            obs["muscle_activations"] = physics.muscle_activations()
            obs["muscle_lengths"] = physics.muscle_lengths()
            obs["muscle_velocities"] = physics.muscle_velocities()


def perturb_pose(physics: OstrichPhysics, random: np.random.RandomState, fraction: float,
                 skip_prefix: str = "root", joints=None) -> None:
    """Every limited joint (or those in ``joints``) uniform in ``fraction`` of its
    interval around ``qpos0``."""
    model = physics.model
    for joint in range(model.njnt) if joints is None else joints:
        name = model.id2name(joint, "joint")
        if name.startswith(skip_prefix) or not model.jnt_limited[joint]:
            continue
        low, high = model.jnt_range[joint]
        adr = model.jnt_qposadr[joint]
        half = fraction * (high - low) / 2
        centre = model.qpos0[adr]
        physics.data.qpos[adr] = np.clip(random.uniform(centre - half, centre + half), low, high)


class Run(OstrichTask):
    """Run forward: reward = centre-of-mass forward velocity (m/s).

    Ends when the head falls below 0.9 m, the pelvis below 0.6 m or the torso
    pitches beyond ±0.8 rad (the head test is skipped for models without a head).
    """

    reward_range = (-50.0, 50.0)
    min_head_height, min_pelvis_height, max_pitch = 0.9, 0.6, 0.8

    def initialize_episode(self, physics):
        with physics.reset_context():
            perturb_pose(physics, self.random, 0.2, joints=self.perturbed_joints(physics))
        super().initialize_episode(physics)

    def perturbed_joints(self, physics):
        """Joints of the initial-pose perturbation (None: every limited joint)."""
        return None

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        if "head" in physics.named.data.xpos.axes.row.names:
            obs["head_height"] = np.array([physics.head_height()])
        obs["pelvis_height"] = np.array([physics.pelvis_height()])
        obs["feet_heights"] = physics.feet_heights()
        obs["joint_positions"] = physics.joint_positions(skip=("root_x",))
        obs["joint_velocities"] = physics.joint_velocities()
        self.muscle_observations(physics, obs)
        obs["com_forward_velocity"] = np.array([physics.forward_velocity()])
        return obs

    def get_reward(self, physics):
        return physics.forward_velocity() - self.costs(physics)

    def fallen(self, physics) -> bool:
        has_head = "head" in physics.named.data.xpos.axes.row.names
        return bool((has_head and physics.head_height() < self.min_head_height)
                    or physics.pelvis_height() < self.min_pelvis_height
                    or abs(physics.torso_pitch()) > self.max_pitch)

    def get_termination(self, physics):
        return 0.0 if self.fallen(physics) else None


class CassieRun(Run):
    """Run forward with Cassie: as ``Run``, perturbing only the motor-driven joints.

    Cassie's passive spring joints are tied by equality constraints, so moving
    them alone would start the episode in a violated constraint. The published
    Cassie task's thresholds are not available; the ostrich's pelvis (0.6 m)
    and pitch (0.8 rad) limits are used (Cassie's pelvis stands near 1 m).
    Under uniformly random torques the published Cassie model diverges about
    once per 130 control steps (measured over 800); such steps end the episode
    (see ``SafeEnvironment``).
    """

    may_diverge = True

    def perturbed_joints(self, physics):
        return sorted(set(int(j) for j in physics.model.actuator_trnid[:, 0]))


class NeckReach(OstrichTask):
    """Bring the beak to a target: reward = -distance (m); ends within 0.05 m.

    The neck starts in its default S shape on the first episode and every
    100th; otherwise it keeps the final state of the previous episode.
    Targets are drawn inside the ``allowed_sphere`` site and outside the
    ``forbidden_sphere`` site (0.8 m and 0.6 m radii in the published model).
    """

    reward_range = (-5.0, 0.0)
    success_distance, reset_every = 0.05, 100
    goal = Goal("beak_position", "target_position", "beak_to_target", success_distance)
    """Where the observation holds the goal, for hindsight relabelling (``--hindsight-fraction``):
    the reward is -|target - beak| (m), terminal within ``success_distance``."""

    def __init__(self, action_mapping: Mapping = "affine", random=None, residual=None,
                 action_space: str = "excitation", feedback=None):
        super().__init__(action_mapping, random, residual, action_space, feedback)
        self.episodes = 0
        self._last_state = None

    def sample_target(self, physics) -> np.ndarray:
        named = physics.named.model
        centre, radius = named.site_pos["allowed_sphere"], named.site_size["allowed_sphere", 0]
        avoid, avoid_radius = named.site_pos["forbidden_sphere"], named.site_size["forbidden_sphere", 0]
        while True:
            point = centre + self.random.uniform(-radius, radius, 3)
            if np.linalg.norm(point - centre) <= radius and np.linalg.norm(point - avoid) > avoid_radius:
                return point

    def initialize_episode(self, physics):
        keep = self._last_state is not None and self.episodes % self.reset_every != 0
        with physics.reset_context():
            if keep:
                physics.set_state(self._last_state[0])
                physics.data.act[:] = self._last_state[1]
            physics.named.model.site_pos["target"] = self.sample_target(physics)
        self.episodes += 1
        super().initialize_episode(physics)

    def after_step(self, physics):
        self._last_state = (physics.get_state().copy(), physics.data.act.copy())

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["joint_positions"] = physics.joint_positions()
        obs["joint_velocities"] = physics.joint_velocities()
        self.muscle_observations(physics, obs)
        obs["beak_position"] = physics.beak_position()
        obs["target_position"] = physics.target_position()
        obs["beak_to_target"] = physics.beak_to_target()
        return obs

    def get_reward(self, physics):
        return -float(np.linalg.norm(physics.beak_to_target()))

    locomotion = False

    def success(self, physics) -> bool:
        """The beak is within ``success_distance`` (0.05 m) of the target."""
        return bool(np.linalg.norm(physics.beak_to_target()) < self.success_distance)

    def get_termination(self, physics):
        return 0.0 if self.success(physics) else None


def make_environment(physics: OstrichPhysics, task: OstrichTask, time_limit: float,
                     environment_class=control.Environment, **environment_kwargs):
    if not (isinstance(time_limit, (int, float)) and np.isfinite(time_limit) and time_limit > 0):
        raise WorkbenchError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    return environment_class(physics, task, time_limit=time_limit,
                             control_timestep=CONTROL_TIMESTEP, **environment_kwargs)

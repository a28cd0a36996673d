"""The task registry: ``load(domain, task, **task_kwargs)`` -> dm_control Environment.

One parametrised factory per task family; every task is registered in a
dm_control ``TaggedTasks`` container of this package's own (nothing is added
to dm_control's suite).
"""

from __future__ import annotations

import functools
import inspect
from pathlib import Path

import mujoco
import numpy as np
from dm_control.utils import containers

from workbench.build import build_model, load_source
from workbench.clips import clip_of_fewer_joints, load_clip
from workbench.control.environment import SafeEnvironment
from workbench.control.physics import CassiePhysics, OstrichPhysics, physics_class
from workbench.control.tasks import CassieRun, NeckReach, Run, make_environment
from workbench.control.tracking import MocapTracking
from workbench.errors import WorkbenchError

DOMAINS: dict[str, containers.TaggedTasks] = {"ostrich": containers.TaggedTasks(),
                                               "cassie": containers.TaggedTasks()}
OSTRICH, CASSIE = DOMAINS["ostrich"], DOMAINS["cassie"]
MODELS = Path(__file__).resolve().parents[2] / "models"
CASSIE_XML = MODELS / "cassie" / "cassie.xml"
PHYSICS_TIMESTEP = 0.0025
"""s: the paper's physics step, given to imported models whose own does not divide the
control step (MuJoCo's default 0.002 does not divide 0.025)."""
JOINT_DAMPING, JOINT_ARMATURE = 5.0, 0.01
"""N m s/rad and kg m²: the published ostrich's settings on every joint, given to the joints
of an imported model that has none (OpenSim models rarely do). Without them, random actions
make Rankin's model diverge within a few steps (its distal segments' long-axis moments of
inertia are 1e-8 kg m²)."""


@functools.cache
def _built(variant: str) -> mujoco.MjModel:
    return build_model(variant)


@functools.cache
def _cassie() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(CASSIE_XML))


def _physics(variant: str, joint_damping: float | None = None) -> OstrichPhysics:
    """The ``variant``'s physics; with ``joint_damping`` (N m s/rad) every joint but the root's
    gets that damping instead of the model's own (the published 5 on every joint)."""
    physics = OstrichPhysics.from_built(_built(variant))
    if joint_damping is not None:
        if not (isinstance(joint_damping, (int, float)) and np.isfinite(joint_damping)
                and joint_damping >= 0):
            raise WorkbenchError(f"joint_damping must be a finite N m s/rad >= 0, got "
                                 f"{joint_damping!r}")
        model = physics.model
        joints = np.flatnonzero(~physics.root_joints())
        model.dof_damping[model.jnt_dofadr[joints]] = joint_damping
    return physics


def _environment(variant: str, task_class, time_limit: float, random=None,
                 action_mapping="affine", environment_kwargs=None, residual=None,
                 joint_damping=None, **actions):
    physics = _physics(variant, joint_damping)
    task = task_class(action_mapping=action_mapping, random=random, residual=residual, **actions)
    return make_environment(physics, task, time_limit, SafeEnvironment, **(environment_kwargs or {}))


MUSCLE_VARIANTS = ("full", "legs")
"""Model variants of the muscle-driven run and tracking tasks."""


def _muscle_variant(variant: str) -> str:
    if variant not in MUSCLE_VARIANTS:
        raise WorkbenchError(f"unknown variant {variant!r} for a muscle task; use "
                             f"{' or '.join(MUSCLE_VARIANTS)}")
    return variant


@OSTRICH.add("benchmark", "muscles")
def run(time_limit: float = 25.0, random=None, action_mapping="affine", environment_kwargs=None,
        residual=None, variant: str = "full", action_space: str = "excitation", feedback=None,
        effort: float = 0.0, joint_damping: float | None = None):
    """Run forward with 120 muscles (``variant`` ``full``) or the 68 leg muscles, neck welded
    (``legs``); ``action_space`` excitation or muscle_length (``feedback``: the gains of
    ``workbench.control.muscle_feedback.LengthFeedback``); ``joint_damping`` (N m s/rad) on
    every joint but the root's instead of the model's own."""
    return _environment(_muscle_variant(variant), Run, time_limit, random, action_mapping,
                        environment_kwargs, residual, joint_damping, action_space=action_space,
                        feedback=feedback, effort=effort)


@OSTRICH.add("benchmark", "torque")
def run_torque(time_limit: float = 25.0, random=None, action_mapping="affine",
               environment_kwargs=None, residual=None):
    """Run forward with motors on the leg joints (``legs-torque``)."""
    return _environment("legs-torque", Run, time_limit, random, action_mapping, environment_kwargs,
                        residual)


@OSTRICH.add("benchmark", "muscles")
def neck_reach(time_limit: float = 10.0, random=None, action_mapping="affine",
               environment_kwargs=None, action_space: str = "excitation", feedback=None):
    """Reach targets with the beak, rib cage fixed (``neck``); ``action_space`` excitation or
    muscle_length."""
    return _environment("neck", NeckReach, time_limit, random, action_mapping, environment_kwargs,
                        action_space=action_space, feedback=feedback)


def _tracking(physics, model_name: str, clip: str, mode: str, time_limit, random,
              action_mapping, environment_kwargs, residual=None, **actions):
    motion = load_clip(clip, model_name)
    if len(motion.joint_names) > physics.model.njnt:  # e.g. the legs variant: neck welded
        motion = clip_of_fewer_joints(physics.model.ptr, motion)
    task = MocapTracking(motion, mode, action_mapping, random, residual, **actions)
    limit = time_limit if time_limit is not None else motion.duration_s + 1.0
    return make_environment(physics, task, limit, SafeEnvironment, **(environment_kwargs or {}))


@OSTRICH.add("benchmark", "muscles", "mocap")
def mocap_tracking(clip: str = "cyclic", mode: str = "train", time_limit: float | None = None,
                   random=None, action_mapping="affine", environment_kwargs=None, residual=None,
                   variant: str = "full", action_space: str = "excitation", feedback=None,
                   effort: float = 0.0, observe_reference: bool = False,
                   joint_damping: float | None = None, feedforward: str | None = None,
                   feedforward_span: float = 0.5):
    """Track a motion clip (``clip``: a name from ``workbench.mocap.list_clips()``) with the
    ``variant`` model: ``full`` (120 muscles) or ``legs`` (68 leg muscles, neck welded);
    ``action_space`` excitation, muscle_length, reference (lengths around the clip's own) or
    feedforward (excitations of the static-optimisation file ``feedforward`` of the clip,
    plus ``feedforward_span`` x the action; ``workbench.control.feedforward``);
    ``observe_reference``: the observation also holds the clip's next frame less the bird's
    joint positions and velocities (``workbench.control.tracking``); ``joint_damping`` (N m
    s/rad) on every joint but the root's instead of the model's own."""
    return _tracking(_physics(_muscle_variant(variant), joint_damping), "ostrich", clip,
                     mode, time_limit, random, action_mapping, environment_kwargs, residual,
                     action_space=action_space, feedback=feedback, effort=effort,
                     observe_reference=observe_reference, feedforward=feedforward,
                     feedforward_span=feedforward_span)


def _register_cassie() -> None:
    """Cassie's tasks, registered under the same task names as the ostrich's."""

    @CASSIE.add("benchmark", "torque")
    def run(time_limit: float = 25.0, random=None, action_mapping="affine",
            environment_kwargs=None):
        """Cassie runs forward (the paper's comparison biped, motors)."""
        physics = CassiePhysics.from_built(_cassie())
        task = CassieRun(action_mapping=action_mapping, random=random)
        return make_environment(physics, task, time_limit, SafeEnvironment,
                                **(environment_kwargs or {}))

    @CASSIE.add("benchmark", "torque", "mocap")
    def mocap_tracking(clip: str = "0001", mode: str = "train", time_limit: float | None = None,
                       random=None, action_mapping="affine", environment_kwargs=None):
        """Cassie tracks a clip retargeted from the ostrich (``list_clips("cassie")``)."""
        return _tracking(CassiePhysics.from_built(_cassie()), "cassie", clip, mode, time_limit,
                         random, action_mapping, environment_kwargs)


_register_cassie()


@functools.cache
def _imported(tables: Path, specs: Path) -> mujoco.MjModel:
    model = build_model("full", load_source(tables, specs))
    steps = 0.025 / model.opt.timestep
    if abs(steps - round(steps)) > 1e-9:
        model.opt.timestep = PHYSICS_TIMESTEP
    moving = model.dof_bodyid != model.body(0).id  # every dof; roots included, as the ostrich
    if not model.dof_damping.any() and not model.dof_armature.any():
        model.dof_damping[moving], model.dof_armature[moving] = JOINT_DAMPING, JOINT_ARMATURE
    return model


def register_imported_model(domain: str, folder: Path, clips: str, default_clip: str,
                            root_body: str, feet: tuple[str, ...]) -> containers.TaggedTasks:
    """Register ``domain/mocap_tracking`` for a model kept as ``folder/tables`` and
    ``folder/specs`` (e.g. imported from OpenSim with a floor from ``ostrich-import contact``),
    tracking clips of ``clips/<clips>/``. Its physics reads heights against gravity."""
    tasks = DOMAINS.setdefault(domain, containers.TaggedTasks())
    physics = physics_class(root_body, feet, name=f"{domain.title()}Physics")

    @tasks.add("muscles", "mocap", "imported")
    def mocap_tracking(clip: str = default_clip, mode: str = "train",
                       time_limit: float | None = None, random=None, action_mapping="affine",
                       environment_kwargs=None):
        return _tracking(physics.from_built(_imported(folder / "tables", folder / "specs")),
                         clips, clip, mode, time_limit, random, action_mapping,
                         environment_kwargs)

    mocap_tracking.__doc__ = (f"Track a clip of clips/{clips}/ with the {domain} model's "
                              f"muscles and motors (``clip``: e.g. {default_clip!r}).")
    return tasks


register_imported_model("rankin2016", MODELS / "rankin2016", "Rankin2016_Ostrich",
                        "rankin2016_walk", "pelvis", ("R_pes", "L_pes"))


def registered() -> list[tuple[str, str]]:
    """Every (domain, task) pair."""
    return [(domain, task) for domain, tasks in DOMAINS.items() for task in tasks]


def task_parameters(domain: str, task: str) -> list[str]:
    """The keyword arguments ``domain/task`` takes (ValueError for an unknown task)."""
    if domain not in DOMAINS or task not in DOMAINS[domain]:
        known = ", ".join(f"{d}/{t}" for d, t in registered())
        raise WorkbenchError(f"unknown task {domain}/{task}; known: {known}")
    return [name for name in inspect.signature(DOMAINS[domain][task]).parameters
            if name != "environment_kwargs"]


def load(domain: str, task: str, task_kwargs: dict | None = None,
         environment_kwargs: dict | None = None):
    """A dm_control Environment of ``domain/task`` (e.g. ``ostrich``, ``run``).

    ``task_kwargs``: ``random`` (seed or RandomState), ``time_limit`` (s),
    ``action_mapping`` ('affine' or 'published'); for the run and ostrich tracking tasks
    ``residual`` (a dict of :class:`workbench.control.residuals.RootResidual`'s fields:
    residual root forces as 6 extra actions) and ``effort`` (reward cost per summed squared
    excitation, default 0).
    """
    accepted = task_parameters(domain, task)
    factory = DOMAINS[domain][task]
    unknown = sorted(set(task_kwargs or {}) - set(accepted))
    if unknown:
        raise WorkbenchError(f"task {domain}/{task} takes no {', '.join(map(repr, unknown))}; it "
                             f"takes {', '.join(accepted)}")
    return factory(environment_kwargs=environment_kwargs, **(task_kwargs or {}))

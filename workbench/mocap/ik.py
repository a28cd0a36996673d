"""Inverse kinematics through differentiable forward kinematics, all frames in one batch.

Joint positions per frame and one offset per marker (shared by every clip) are
fitted to observed markers (missing ones, NaN, are left out) as a maximum a
posteriori estimate with Gaussian terms, each with a physical scale in
``IKConfig``:

* markers: distance of each observed marker from the model's, noise ``marker_noise_m``;
* the neck's S shape: each vertebral joint's deviation from the model's default
  pose, ``neck_sigma_rad`` (14 markers cannot pin 34 neck joints);
* smoothness: each joint's deviation from the mean of its neighbouring frames,
  its acceleration scale × timestep² / 2 (a joint accelerating at that rate
  deviates that much; per joint from recorded clips, ``joint_acceleration_scales``),
  which carries frames whose markers are hidden (each frame is pulled towards its
  neighbours' current mean, so at the fixed point this penalises frame-to-frame changes, a
  first-difference prior; a true second-difference one fitted worse on held-out clips);
* the legs' pose: a Gaussian over the leg joints learnt from recorded clips, its precision
  tempered by ``pose_prior_weight`` (``ik_priors``), which carries a joint whose markers
  are hidden towards where the other joints put it;
* the floor: the feet's collision geoms below each clip's floor, ``floor_noise_m``;
* the markers' offsets: distance from the table's positions, ``offset_prior_m``.

The poses are solved by batched Levenberg–Marquardt: the markers' Jacobian
with respect to every frame's joints comes from the PyTorch kinematics (its joint
axes and anchors, as MuJoCo's ``mj_jac``; equal to autograd's, tested), each frame takes
its own damped Gauss–Newton step, clipped into the joint limits, and keeps it
only if its cost falls. Between steps the offsets are solved exactly (the
markers are linear in them). The first guess is the default pose with its root
placed by a rigid fit of the trunk's markers. Units: m, rad; frames keep the
observed rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from workbench.errors import WorkbenchError
from workbench.gait import clip_floor
from workbench.kinematics import collision_geoms, rigid_fit
from workbench.mocap.ik_priors import PosePrior, load_joint_accelerations, load_pose_prior
from workbench.mocap.markers import fill_gaps, marker_positions

TRUNK_MARKERS = ("spine", "r_breast", "l_breast")
FEET = ("r_pes", "l_pes")
"""The bodies whose subtrees' collision geoms the floor prior keeps above the floor."""


@dataclass
class IKConfig:
    iterations: int = 40
    """Levenberg–Marquardt steps."""
    marker_noise_m: float = 0.005
    """Standard deviation of a marker's measured position about the model's."""
    neck_sigma_rad: float = 0.3
    """How far a vertebral joint strays from the default S-shaped neck."""
    acceleration_scale: float = 1000.0
    """Joint acceleration (rad/s², m/s² for the root's slides) that running reaches: the
    toes swing about 2 rad in 0.1 s (4 × 2 / 0.1² = 800 rad/s²); for joints that
    ``joint_accelerations`` does not name."""
    joint_accelerations: dict[str, float] | None = None
    """Per joint name, its own acceleration scale (e.g. ``load_joint_accelerations()``: the
    99th percentile of each joint's acceleration over recorded clips)."""
    offset_prior_m: float = 0.02
    """How far a marker's fitted offset may be from the table's position."""
    offsets_from: float = 0.5
    """Fraction of the final stage's steps after which the offsets are fitted too (before:
    the table's), so that the poses first settle from the rough first guess."""
    gap_guess: str = "cubic"
    """A first stage fits markers with their gaps interpolated (``cubic``, ``linear``; ``""``:
    none), so that a frame missing a marker starts near its neighbours' pose, not in the
    mirror-image knee or hip the default pose may lead to."""
    gap_guess_fraction: float = 0.4
    """Share of ``iterations`` spent on that first stage."""
    floor_noise_m: float = 0.005
    """The feet's collision geoms may not sink below each clip's floor (the 5th percentile
    over its frames of the lowest geom centre, once the poses have settled, when the offsets
    start to be fitted): a geom below it costs as a marker that far off with this noise (the
    markers' own). 0: no floor (uneven ground)."""
    pose_prior: PosePrior | None = None
    """A Gaussian over the legs' joints learnt from recorded clips (e.g.
    ``ik_priors.load_pose_prior()``); None: no pose prior."""
    pose_prior_weight: float = 0.3
    """The pose prior's precision is multiplied by this: 1 takes the recorded clips' spread as
    it is, less widens it for motions unlike theirs. 0.3 was chosen on held-out selection clips
    (0068, 0082; leg error 2.78 degrees without the prior, 2.72 at 0.1, 2.70 at 0.3, 2.78 at
    0.5, 3.07 at 1)."""
    filled_noise_m: float = 0.0
    """If > 0, the final stage keeps the filled samples as observations this noisy (about the
    filling's own RMS error, e.g. 0.04 for the trained BLSTM); 0: observed samples only."""


def default_ik_config():
    """``IKConfig`` with the committed per-joint accelerations and leg pose prior."""
    return IKConfig(joint_accelerations=load_joint_accelerations(),
                    pose_prior=load_pose_prior())


@dataclass
class IKResult:
    qpos: list[np.ndarray]
    """Per clip, (frames, nq) joint positions."""
    offsets: np.ndarray
    """(markers, 3) fitted offsets in the body frames, m."""
    marker_rmse_m: list[float]
    """Per clip, RMS distance of the observed markers from the fitted ones."""
    loss: list[float]
    """Cost (the negative log posterior, up to a constant) after each step."""


def _interpolate_missing(values: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Rows of ``values`` (frames, k) where ``known`` is False, linearly interpolated."""
    frames = np.arange(len(values))
    if not known.any():
        return values
    return np.column_stack([np.interp(frames, frames[known], values[known, k])
                            for k in range(values.shape[1])])


def first_guess(model, observed: np.ndarray, markers: pd.DataFrame) -> np.ndarray:
    """Per frame, the default pose with its root placed by a rigid fit of the markers fixed
    to the trunk (``TRUNK_MARKERS`` and the hips) onto the observed ones; frames with fewer
    than three of them seen take the root interpolated from their neighbours."""
    from scipy.spatial.transform import Rotation

    names = list(markers.name)
    fixed = [names.index(n) for n in TRUNK_MARKERS + ("r_hip", "l_hip") if n in names]
    default = marker_positions(model, model.qpos0[None], markers)[0, fixed]
    turns = np.zeros((len(observed), 3))
    known = np.zeros(len(observed), dtype=bool)
    unwrapped = np.zeros(3)
    for frame, points in enumerate(observed[:, fixed]):
        seen = ~np.isnan(points[:, 0])
        if seen.sum() < 3:
            continue
        angles = Rotation.from_matrix(rigid_fit(default[seen], points[seen])[0]).as_euler("XYZ")
        unwrapped = angles + 2 * np.pi * np.round((unwrapped - angles) / (2 * np.pi))
        turns[frame] = unwrapped
        known[frame] = True
    qpos = np.repeat(model.qpos0[None], len(observed), axis=0)
    rotations = [model.joint(n).qposadr[0] for n in ("root_rot_x", "root_rot_y", "root_rot_z")]
    slides = [model.joint(n).qposadr[0] for n in ("root_x", "root_y", "root_z")]
    qpos[:, rotations] += _interpolate_missing(turns, known)
    # the hinges turn about the joint's anchor: the slides then match the fixed markers' centroid
    turned = marker_positions(model, qpos, markers)[:, fixed]
    seen = ~np.isnan(observed[:, fixed, 0])
    shift = np.where(seen[..., None], observed[:, fixed] - turned, 0).sum(axis=1)
    shift /= np.maximum(seen.sum(axis=1), 1)[:, None]
    qpos[:, slides] += _interpolate_missing(shift, known)
    return qpos


class _Problem:
    """The batched fit's fixed tensors, its cost per frame and its Jacobians."""

    def __init__(self, model, observed: list[np.ndarray], markers: pd.DataFrame,
                 config: IKConfig, timestep_s: float, filled: list[np.ndarray] | None = None):
        """``filled``: the markers with their gaps filled; the filled samples then count too,
        as observations with noise ``config.filled_noise_m``."""
        import torch

        from workbench.mocap.kinematics_torch import TorchKinematics

        self.fk, self.config = TorchKinematics(model), config
        self.starts = np.cumsum([0] + [len(o) for o in observed])
        observed = np.concatenate(observed)
        seen = ~np.isnan(observed)
        self.seen = torch.as_tensor(seen.reshape(len(observed), -1), dtype=torch.float64)
        self.weight = self.seen.clone()  # marker noise / the sample's noise; 0 where unseen
        if filled is not None:
            observed = np.where(seen, observed, np.concatenate(filled))
            guessed = (~seen & ~np.isnan(observed)).reshape(len(observed), -1)
            self.weight[torch.as_tensor(guessed)] = config.marker_noise_m / config.filled_noise_m
        self.target = torch.nan_to_num(torch.as_tensor(observed)).reshape(len(observed), -1)
        self.table = torch.as_tensor(markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float))
        self.bodies = [model.body(b).id for b in markers.body]
        feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in FEET]
        self.geoms = [g for f in feet if f >= 0 for g in collision_geoms(model, f)]
        self.geom_bodies = [int(model.geom_bodyid[g]) for g in self.geoms]
        self.geom_offsets = torch.as_tensor(model.geom_pos[self.geoms])
        self.floor = None  # (frames,) once set_floor has run
        neck = [model.jnt_qposadr[j] for j in range(model.njnt)
                if model.joint(j).name.startswith("v")]
        self.neck = torch.zeros(model.nq, dtype=torch.float64)
        self.neck[neck] = 1.0 / config.neck_sigma_rad ** 2
        scales = np.full(model.nq, config.acceleration_scale)
        for joint, scale in (config.joint_accelerations or {}).items():
            scales[model.joint(joint).qposadr[0]] = scale
        self.smooth = torch.as_tensor(1.0 / (scales * timestep_s ** 2 / 2) ** 2)
        self.pose = _pose_terms(model, config)
        limited = np.flatnonzero(model.jnt_limited)
        self.low = torch.full((model.nq,), -torch.inf, dtype=torch.float64)
        self.high = torch.full((model.nq,), torch.inf, dtype=torch.float64)
        self.low[model.jnt_qposadr[limited]] = torch.as_tensor(model.jnt_range[limited, 0])
        self.high[model.jnt_qposadr[limited]] = torch.as_tensor(model.jnt_range[limited, 1])

    def geom_heights(self, qpos):
        """Heights (frames, geoms) of the feet's collision geoms' centres, m."""
        return self.fk.points(qpos, self.geom_bodies, self.geom_offsets)[..., 2]

    def set_floor(self, qpos):
        """Each clip's floor from ``qpos`` (``workbench.gait.clip_floor`` of its frames' lowest
        geom)."""
        import torch

        lowest = self.geom_heights(qpos).min(dim=1).values.numpy()
        floor = np.concatenate([np.full(b - a, clip_floor(lowest[a:b]))
                                for a, b in zip(self.starts[:-1], self.starts[1:])])
        self.floor = torch.as_tensor(floor)

    def floor_error(self, qpos):
        """How far each geom is below its clip's floor (frames, geoms), scaled to marker noise;
        and its Jacobian (frames, geoms, nq)."""
        points, jacobian = self.fk.point_jacobian(qpos, self.geom_bodies, self.geom_offsets)
        scale = self.config.marker_noise_m / self.config.floor_noise_m
        depth = (self.floor[:, None] - points[..., 2]).clamp(min=0.0)
        active = (depth > 0).to(qpos.dtype)
        return depth * scale, -jacobian[..., 2, :] * (scale * active)[..., None]

    def clamp(self, qpos):
        """``qpos`` with the limited joints moved into their ranges."""
        import torch

        return torch.maximum(torch.minimum(qpos, self.high), self.low)

    def neighbours_mean(self, qpos):
        """Each frame's mean of its neighbouring frames within its clip (the end frames: their
        one neighbour)."""
        import torch

        mean = qpos.clone()
        for a, b in zip(self.starts[:-1], self.starts[1:]):
            if b - a < 2:
                continue
            clip = qpos[a:b]
            inner = (clip[:-2] + clip[2:]) / 2
            mean[a:b] = torch.cat([clip[1:2], inner, clip[-2:-1]])
        return mean

    def marker_error(self, qpos, offsets):
        """Fitted minus observed marker coordinates, (frames, 3 markers), zero where unseen."""
        points = self.fk.points(qpos, self.bodies, offsets).reshape(len(qpos), -1)
        return (points - self.target) * self.weight

    def cost(self, qpos, offsets, anchor, error=None):
        """Per frame (frames,): the negative log posterior's share of the frame (``error``:
        the marker errors at ``qpos`` where already known)."""
        error = self.marker_error(qpos, offsets) if error is None else error
        floor = 0.0
        if self.floor is not None:
            depth = (self.floor[:, None] - self.geom_heights(qpos)).clamp(min=0.0)
            floor = (depth ** 2).sum(dim=1) / self.config.floor_noise_m ** 2
        return (floor + (error ** 2).sum(dim=1) / self.config.marker_noise_m ** 2
                + (self.neck * (qpos - self.fk.qpos0) ** 2).sum(dim=1)
                + (self.smooth * (qpos - anchor) ** 2).sum(dim=1) + self.pose_cost(qpos))

    def pose_cost(self, qpos):
        """Per frame, the pose prior's share of the cost (0 without one)."""
        if self.pose is None:
            return 0.0
        columns, mean, precision = self.pose
        deviation = qpos[:, columns] - mean
        return ((deviation @ precision) * deviation).sum(dim=1)

    def jacobian(self, qpos, offsets):
        """Marker errors (frames, K) and their Jacobian (frames, K, nq), analytic from the
        kinematics' joint axes and anchors (``TorchKinematics.point_jacobian``)."""
        points, jacobian = self.fk.point_jacobian(qpos, self.bodies, offsets)
        frames = len(qpos)
        error = (points.reshape(frames, -1) - self.target) * self.weight
        return error, jacobian.reshape(frames, -1, qpos.shape[1]) * self.weight[..., None]


def _pose_terms(model, config: IKConfig):
    """(qpos columns, mean, tempered precision) of the pose prior as tensors; None without."""
    import torch

    prior = config.pose_prior
    if prior is None or config.pose_prior_weight <= 0:
        return None
    missing = [name for name in prior.joints
               if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) < 0]
    if missing:
        raise WorkbenchError(f"the pose prior names joints the model lacks: {', '.join(missing)}")
    columns = [model.joint(name).qposadr[0] for name in prior.joints]
    precision = config.pose_prior_weight * np.linalg.inv(prior.covariance)
    return (torch.as_tensor(columns), torch.tensor(prior.mean, dtype=torch.float64),
            torch.as_tensor(precision))


def _step(problem: _Problem, qpos, offsets, damping):
    """One Levenberg–Marquardt step for every frame; returns the new poses, costs and damping."""
    import torch

    noise = 1.0 / problem.config.marker_noise_m ** 2
    anchor = problem.neighbours_mean(qpos)
    error, jac = problem.jacobian(qpos, offsets)
    prior = problem.neck + problem.smooth
    hessian = noise * jac.transpose(1, 2) @ jac + torch.diag_embed(prior.expand_as(qpos))
    gradient = (noise * (jac.transpose(1, 2) @ error[..., None])[..., 0]
                + problem.neck * (qpos - problem.fk.qpos0) + problem.smooth * (qpos - anchor))
    if problem.floor is not None:
        depth, floor_jac = problem.floor_error(qpos)
        hessian = hessian + noise * floor_jac.transpose(1, 2) @ floor_jac
        gradient = gradient + noise * (floor_jac.transpose(1, 2) @ depth[..., None])[..., 0]
    if problem.pose is not None:
        columns, mean, precision = problem.pose
        hessian[:, columns[:, None], columns[None, :]] += precision
        gradient[:, columns] += (qpos[:, columns] - mean) @ precision
    diagonal = torch.diagonal(hessian, dim1=1, dim2=2)
    damped = hessian + torch.diag_embed(damping[:, None] * (diagonal + 1e-9))
    trial = qpos - torch.linalg.solve(damped, gradient[..., None])[..., 0]
    trial = problem.clamp(trial)
    before = problem.cost(qpos, offsets, anchor, error)
    after = problem.cost(trial, offsets, anchor)
    better = after < before
    qpos = torch.where(better[:, None], trial, qpos)
    damping = torch.where(better, damping / 3, damping * 4).clamp(1e-9, 1e9)
    return qpos, torch.minimum(before, after), damping


def _solve_offsets(problem: _Problem, qpos):
    """Offsets that minimise the cost for these poses: per marker, the noise-weighted mean of
    the observations brought into its body's frame, pulled towards the table."""
    import torch

    positions, rotations = problem.fk.bodies(qpos)
    index = torch.as_tensor(problem.bodies)
    target = problem.target.reshape(len(qpos), -1, 3)
    seen = problem.seen.reshape(len(qpos), -1, 3)[..., 0]
    relative = (target - positions[:, index])[..., None]
    local = (rotations[:, index].transpose(2, 3) @ relative)[..., 0]
    data = 1.0 / problem.config.marker_noise_m ** 2
    prior = 1.0 / problem.config.offset_prior_m ** 2
    total = (local * seen[..., None]).sum(dim=0) * data + problem.table * prior
    return total / (seen.sum(dim=0)[:, None] * data + prior)


def _fit(problem: _Problem, qpos, offsets, iterations: int, fit_offsets_after: int, progress):
    """Levenberg–Marquardt steps from ``qpos``; offsets solved after ``fit_offsets_after``."""
    import torch

    damping = torch.full((len(qpos),), 1e-3, dtype=torch.float64)
    history = []
    for step in range(iterations):
        if step == fit_offsets_after and problem.config.floor_noise_m > 0:
            problem.set_floor(qpos)  # once the poses have settled
        qpos, cost, damping = _step(problem, qpos, offsets, damping)
        if step >= fit_offsets_after:
            offsets = _solve_offsets(problem, qpos)
        history.append(float(cost.sum()))
        if progress:
            progress(1)
    return qpos, offsets, history


def solve_ik(model: mujoco.MjModel, observed: list[np.ndarray], markers: pd.DataFrame,
             config: IKConfig | None = None, timestep_s: float = 0.025,
             progress=None, gap_filler=None) -> IKResult:
    """Fit joint positions and marker offsets to ``observed`` markers (per clip, (frames,
    markers, 3) in m, NaN where missing; frames ``timestep_s`` apart); see the module
    docstring. ``gap_filler``: a function from observed to filled markers (e.g. a trained
    ``GapFiller.fill``) for the first stage instead of ``config.gap_guess``'s interpolation.
    ``progress(1)`` is called after each step (``IKConfig.iterations`` in all)."""
    import torch

    config = IKConfig() if config is None else config
    observed = [np.asarray(o, float) for o in observed]
    with torch.no_grad():
        offsets = torch.as_tensor(markers[["pos_x_m", "pos_y_m", "pos_z_m"]].to_numpy(float))
        qpos = torch.as_tensor(np.concatenate([first_guess(model, o, markers) for o in observed]))
        gaps = any(np.isnan(o).any() for o in observed)
        guess = gap_filler or (lambda o: fill_gaps(o, config.gap_guess))
        first = int(config.gap_guess_fraction * config.iterations) \
            if gaps and (config.gap_guess or gap_filler) else 0
        filled = [guess(o) for o in observed] if first else None
        if first:
            guessed = _Problem(model, filled, markers, config, timestep_s)
            qpos = guessed.clamp(qpos)
            qpos, _, history = _fit(guessed, qpos, offsets, first, first, progress)
        kept = filled if config.filled_noise_m > 0 else None
        problem = _Problem(model, observed, markers, config, timestep_s, kept)
        rest = config.iterations - first
        qpos, offsets, more = _fit(problem, problem.clamp(qpos), offsets, rest,
                                   int(config.offsets_from * rest), progress)
        history = (history if first else []) + more
        residual = (problem.marker_error(qpos, offsets) * problem.seen).reshape(len(qpos), -1, 3)
    splits = problem.starts[1:-1]
    seen = problem.seen.reshape(len(qpos), -1, 3)[..., 0].numpy()
    per_clip = [np.split(a, splits) for a in (qpos.numpy(), residual.numpy(), seen)]
    rmse = [float(np.sqrt((r ** 2).sum() / max(1, s.sum()))) for r, s in zip(per_clip[1],
                                                                             per_clip[2])]
    return IKResult(per_clip[0], offsets.numpy(), rmse, history)

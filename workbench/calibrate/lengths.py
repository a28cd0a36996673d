"""Muscle-tendon length extremes: random poses within the joint limits, then
bounded gradient refinement.

Sampling is the paper's method: every limited hinge and slide joint uniform in
its range, all muscle lengths recorded, global minimum and maximum kept. The
extremes of multi-joint muscles sit at corners and edges of the joint-limit
box, which random samples rarely reach, so each extreme is then refined with
L-BFGS-B over the joints the muscle crosses, using MuJoCo's analytic tendon
Jacobian (dL/dq, the negative moment arm) as the gradient. Lengths in metres,
joint positions in radians (hinge) or metres (slide).
"""

from __future__ import annotations

import copy
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import minimize

from workbench.kinematics import dense_tendon_jacobian


class LengthModel:
    """Tendon lengths and Jacobians of one model, one ``MjData`` per thread.

    ``evaluations`` counts the length evaluations (one per pose). Single-tendon
    evaluations run on a per-thread copy of the model in which every other
    tendon's path is emptied, because computing all 120 wrapped paths costs an
    order of magnitude more than the one being optimised.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self._local = threading.local()
        self._lock = threading.Lock()
        self.evaluations = 0

    def _data(self) -> mujoco.MjData:
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = mujoco.MjData(self.model)
        return data

    def _single(self, tendon: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        local = self._local
        if getattr(local, "single", None) is None:
            local.single = copy.deepcopy(self.model)
            local.single_data = mujoco.MjData(local.single)
            local.tendon = None
        if local.tendon != tendon:
            local.single.tendon_num[:] = 0
            local.single.tendon_num[tendon] = self.model.tendon_num[tendon]
            local.tendon = tendon
        return local.single, local.single_data

    def _position(self, qpos: np.ndarray, model=None, data=None) -> mujoco.MjData:
        model, data = (model, data) if model is not None else (self.model, self._data())
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        with self._lock:
            self.evaluations += 1
        return data

    def lengths(self, poses: np.ndarray) -> np.ndarray:
        """Tendon lengths at each pose: (n, nq) -> (n, ntendon), metres."""
        out = np.empty((len(poses), self.model.ntendon))
        for i, pose in enumerate(poses):
            out[i] = self._position(pose).ten_length
        return out

    def length_and_gradient(self, qpos: np.ndarray, tendon: int,
                            dofs: np.ndarray) -> tuple[float, np.ndarray]:
        """Length of one tendon (m) and its derivative along ``dofs``."""
        model, data = self._single(tendon)
        self._position(qpos, model, data)
        return float(data.ten_length[tendon]), dense_tendon_jacobian(model, data)[tendon, dofs]


def joint_box(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qpos indices of limited hinge/slide joints and their lower and upper limits."""
    scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    joints = [j for j in range(model.njnt) if model.jnt_limited[j] and int(model.jnt_type[j]) in scalar]
    return (np.array([model.jnt_qposadr[j] for j in joints], dtype=int),
            model.jnt_range[joints, 0].copy(), model.jnt_range[joints, 1].copy())


@dataclass
class SampledExtremes:
    """The ``keep`` shortest and longest samples of every tendon.

    ``shortest``/``longest``: (keep, ntendon) lengths, best first;
    ``shortest_pose``/``longest_pose``: (keep, ntendon, nq).
    """

    shortest: np.ndarray
    longest: np.ndarray
    shortest_pose: np.ndarray
    longest_pose: np.ndarray
    samples: int


def _merge(best: np.ndarray, best_pose: np.ndarray, lengths: np.ndarray, poses: np.ndarray,
           keep: int) -> tuple[np.ndarray, np.ndarray]:
    """Keep the ``keep`` smallest values per column of best ∪ lengths (a new batch)."""
    values = np.concatenate([best, lengths])
    pose_pool = np.concatenate([best_pose, np.broadcast_to(poses[:, None, :],
                                                           (len(poses),) + best_pose.shape[1:])])
    order = np.argsort(values, axis=0, kind="stable")[:keep]
    columns = np.arange(values.shape[1])
    return values[order, columns], pose_pool[order, columns]


def sample_extremes(lengths: LengthModel, samples: int, seed: int = 0, keep: int = 3,
                    batch: int = 256, threads: int = 1, progress=None) -> SampledExtremes:
    """Sample ``samples`` poses uniformly in the joint-limit box (see module doc).

    Batches are seeded independently, so the result does not depend on
    ``threads``. ``progress`` is called with the number of poses of each
    finished batch.
    """
    model = lengths.model
    index, low, high = joint_box(model)
    counts = [min(batch, samples - start) for start in range(0, samples, batch)]
    seeds = np.random.SeedSequence(seed).spawn(len(counts))

    def run(job):
        count, sequence = job
        poses = np.tile(model.qpos0, (count, 1))
        poses[:, index] = np.random.default_rng(sequence).uniform(low, high, (count, len(index)))
        return poses, lengths.lengths(poses)

    shape = (0, model.ntendon)
    short, long_ = np.empty(shape), np.empty(shape)
    short_pose = long_pose = np.empty(shape + (model.nq,))
    with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
        for poses, values in pool.map(run, zip(counts, seeds)):
            short, short_pose = _merge(short, short_pose, values, poses, keep)
            negative, long_pose = _merge(-long_, long_pose, -values, poses, keep)
            long_ = -negative
            if progress:
                progress(len(poses))
    return SampledExtremes(short, long_, short_pose, long_pose, samples)


def diverse_starts(poses: np.ndarray, model: mujoco.MjModel, joints: list[int], count: int,
                   spacing: float = 0.25) -> np.ndarray:
    """Up to ``count`` of ``poses`` (best first) that lie apart in the crossed joints.

    Taken greedily: the best pose, then each next pose whose distance from all
    taken ones, in units of the joints' ranges (RMS over joints), is at least
    ``spacing``; the best remaining ones fill up if too few are that far apart.
    Distinct starts reach distinct local extremes.
    """
    if not joints:
        return poses[:1]
    qidx = np.array([model.jnt_qposadr[j] for j in joints])
    width = np.ptp(model.jnt_range[joints], axis=1)
    scaled = poses[:, qidx] / np.where(width > 0, width, 1.0)
    taken = [0]
    for i in range(1, len(poses)):
        if len(taken) == count:
            break
        distance = np.sqrt(np.mean((scaled[taken] - scaled[i]) ** 2, axis=1)).min()
        if distance >= spacing:
            taken.append(i)
    rest = [i for i in range(len(poses)) if i not in taken][: count - len(taken)]
    return poses[taken + rest]


@dataclass
class Extreme:
    """One refined extreme of one muscle."""

    length_m: float
    pose: np.ndarray
    sampled_m: float
    evaluations: int

    @property
    def moved_m(self) -> float:
        """How far refinement moved the sampled extreme (>= 0), metres."""
        return abs(self.length_m - self.sampled_m)


def refine(lengths: LengthModel, tendon: int, joints: list[int], starts: np.ndarray,
           sign: float, max_iterations: int = 60) -> Extreme:
    """Minimise ``sign * length`` over ``joints`` from each start pose.

    ``sign`` is +1 for the minimum length and -1 for the maximum. Each start
    runs L-BFGS-B; the best result is then polished by a compass search that
    steps over kinks.
    """
    model = lengths.model
    qidx = np.array([model.jnt_qposadr[j] for j in joints], dtype=int)
    dofs = np.array([model.jnt_dofadr[j] for j in joints], dtype=int)
    bounds = [tuple(model.jnt_range[j]) for j in joints]
    sampled = [lengths.length_and_gradient(pose, tendon, dofs)[0] for pose in starts]
    first = int(np.argmin(sign * np.array(sampled)))
    best_pose, best = starts[first].copy(), sampled[first]
    evaluations = len(starts)
    for start in starts if len(joints) else []:
        pose = start.copy()

        def objective(x, pose=pose):
            pose[qidx] = x
            value, gradient = lengths.length_and_gradient(pose, tendon, dofs)
            return sign * value, sign * gradient

        result = minimize(objective, start[qidx], jac=True, method="L-BFGS-B", bounds=bounds,
                          options={"maxiter": max_iterations})
        evaluations += int(result.nfev)
        if result.fun < sign * best:  # both in objective units (sign * length)
            best, best_pose = sign * float(result.fun), start.copy()
            best_pose[qidx] = result.x
    if len(joints):
        best, best_pose, used = _compass_polish(lengths, tendon, best_pose, qidx, dofs, bounds,
                                                sign, best)
        evaluations += used
    return Extreme(float(best), best_pose, float(sampled[first]), evaluations)


def _compass_polish(lengths: LengthModel, tendon: int, pose: np.ndarray, qidx: np.ndarray,
                    dofs: np.ndarray, bounds: list, sign: float, value: float,
                    shrink_to: float = 1e-4) -> tuple[float, np.ndarray, int]:
    """Coordinate (compass) search from a gradient optimum.

    Wrapping makes the length non-smooth where a path starts or stops touching
    a wrap geom; a quasi-Newton method can stall on such a kink, a compass
    search steps over it. Each sweep tries, per joint, a step either way and
    both limits; steps start at half of each joint's range and halve until
    ``shrink_to`` of it.
    """
    low, high = np.array(bounds, dtype=float).T
    step = (high - low) / 2
    pose, used = pose.copy(), 0
    while np.any(step > shrink_to * (high - low)):
        improved = False
        for i, index in enumerate(qidx):
            # Both limits too: extremes often differ by one joint at its other limit.
            for target in (pose[index] + step[i], pose[index] - step[i], low[i], high[i]):
                trial = pose.copy()
                trial[index] = np.clip(target, low[i], high[i])
                if trial[index] == pose[index]:
                    continue
                length = lengths.length_and_gradient(trial, tendon, dofs)[0]
                used += 1
                if sign * length < sign * value - 1e-12:
                    pose, value, improved = trial, length, True
                    break
        if not improved:
            step /= 2
    return value, pose, used

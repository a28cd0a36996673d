"""Residual reduction in the spirit of OpenSim's RRA: the root trajectory changed, within
bounds, so that ground forces can carry the motion.

Static optimisation leaves root residuals (generalised forces on the root's three slides
and three hinges) wherever the motion's accelerations cannot come from gravity and the
ground: in flight no force exists at all, and marker noise puts accelerations where no
foot is down. The root rows of the balance hold no muscle (no muscle changes length when
the whole bird moves), so there the residual of frame t is

    r_t = b_t - C_t beta_t,

b_t the root rows of inverse dynamics (contacts off), C_t those of the pyramid forces
(weights beta_t >= 0 on the stance feet, none in flight). Changing the root's six
coordinates by delta changes the Savitzky-Golay accelerations by S'' delta and velocities by
S' delta (both linear), so to first order b_t changes by

    H_t (S'' delta)_t + P_t delta_t + V_t (S' delta)_t,

H_t the root block of the joint-space inertia matrix and P_t, V_t the derivatives of b_t by
the root's positions and velocities (central differences of MuJoCo's inverse dynamics).
Translating the whole bird changes nothing else, so for the slides this is exact; for a turn
the contact points' moment arms turn too, which a pass leaves out and the next pass,
linearised again at the moved pose, takes in. One pass solves

    min over delta   sum_t min over beta_t >= 0 of |W (b_t + change_t - C_t beta_t)|^2
                     + ROUGHNESS_COST^2 sum_t |W H_t (D delta)_t|^2
                     + SHIFT_COST_BW^2 sum_t |delta_t / bound|^2
    subject to       |delta_t,k| <= bound_k (translations in m, rotations in rad),

W dividing forces by body weight and moments by body weight x COM height, D the plain
second difference (so that the change itself is smooth). Each frame's
inner problem is non-negative least squares; its value is the squared distance of a point
to a convex cone, convex and differentiable in it, with gradient H^T times the frame's
residual, so the outer problem goes to L-BFGS-B with the bounds. Each pass's static
optimisation on the moved clip is reported; a pass that does not lower the residuals' RMS
is undone and ends the reduction. Joint angles are not touched. Where a force plate gave the
ground forces (``measured_forces`` and its points and moments among the options), they are
fixed: C_t beta_t becomes their root rows at the measured world points, which stay put while
the root moves (the derivatives P_t include that), as RRA applies them.

Stance is detected once, on the clip as given, and held in every pass: detected again on a
moved clip, a sinking root invented contact. A clip in which no foot is ever in stance gets
no pass: no ground force exists to agree with. The first pass also moves the trunk's centre
of mass fore-aft and sideways, within ``max_com_shift_m``, to take out the bias of the root
moments that the root change is linearised with (``com_adjustment``; RRA adjusts it in its
first pass too); later passes keep it. The mass is left as tabulated (``com_adjustment`` says
why).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from workbench.clips import Clip, with_qpos
from workbench.errors import WorkbenchError
from workbench.inverse.com_adjustment import MAX_COM_SHIFT_M, shifted_model, with_com_shift
from workbench.inverse.qp import ROOT_DOFS
from workbench.inverse.root_problem import RootProblem, frame_residuals, residual_scale, root_problem
from workbench.inverse.static_optimization import StaticOptimizationResult, static_optimization


@dataclass
class ResidualReduction:
    """The adjusted clip, the static optimisation on it and each pass's figures."""

    clip: Clip
    result: StaticOptimizationResult
    passes: pd.DataFrame
    """pass, the root residuals' RMS over frames of |(force / body weight, moment / (body
    weight x COM height))| (what a pass minimises), median/95th-percentile root residual force
    (body weights), median residual moment (body weight x COM height), largest root change
    so far (m, rad), and whether the pass was kept (it lowered the RMS)."""
    root_shift: np.ndarray
    """(frames, 6) change of the root's qpos (m for slides, rad for hinges)."""
    first: StaticOptimizationResult | None = None
    """Static optimisation of the clip as given (pass 0)."""
    note: str = ""
    """Why no pass was made, where none was."""
    com_shift_m: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    """(3,) how the trunk's centre of mass was moved, m, in the trunk's frame
    (``com_adjustment``); zero: as tabulated."""
    model: mujoco.MjModel | None = None
    """The model ``result`` was solved on (the trunk's centre of mass moved)."""


MAX_SHIFT_M = 0.02
"""Default bound on each root translation's change: Hicks et al. 2015 (and OpenSim's RRA
guidelines) accept peak changes of about 2 cm."""
MAX_TURN_RAD = np.deg2rad(2.0)
"""Default bound on each root rotation's change: 2 degrees, the same guidelines' figure."""
SHIFT_COST_BW = 0.01
"""A root coordinate moved by its whole bound costs as much as a residual of 1 % of body
weight in that frame: the smallest change that removes the residual is preferred."""
ROUGHNESS_COST = 0.1
"""The change's own accelerations (plain second differences), at the generalised forces they
need, cost as residuals this much smaller: a smooth change, whose plain and smoothed
accelerations agree, pays 1 % of the squared residual it removes; a frame-to-frame zigzag,
which the Savitzky-Golay smoothing hides from static optimisation, pays in full (without
this term the root zigzagged between its bounds at 40 Hz)."""
NO_STANCE = ("no foot is in stance in any frame, so no ground force can carry the motion; "
             "moving the root would only let the bird fall (metres on such clips): no pass made")


def root_change(problem: RootProblem, bound: np.ndarray, start: np.ndarray | None = None,
                dofs: int = ROOT_DOFS) -> np.ndarray:
    """(frames, 6) the root change (m, rad) from the clip after one pass: ``problem`` is
    linearised at the clip moved by ``start`` (the change so far); the result minimises the
    module docstring's objective with each coordinate within ``bound`` (6,) of the clip's.
    Only the first ``dofs`` root coordinates change."""
    from scipy.optimize import minimize

    frames = len(problem.bias)
    start = np.zeros((frames, ROOT_DOFS)) if start is None else start
    unit = np.asarray(bound, float)[:dofs]

    def objective(flat):
        change = start.copy()
        change[:, :dofs] = flat.reshape(frames, dofs) * unit
        residuals = frame_residuals(problem, change - start)  # the problem is linearised at start
        weights = change[:, :dofs] / unit
        rough, rough_gradient = problem.roughness(change)
        gradient = ((problem.change_gradient(residuals) + ROUGHNESS_COST ** 2 * rough_gradient)
                    [:, :dofs] * unit + SHIFT_COST_BW ** 2 * weights)
        value = (0.5 * (residuals ** 2).sum() + ROUGHNESS_COST ** 2 * rough
                 + 0.5 * SHIFT_COST_BW ** 2 * (weights ** 2).sum())
        return value, gradient.ravel()

    initial = (start[:, :dofs] / unit).ravel()
    solution = minimize(objective, initial, jac=True, method="L-BFGS-B",
                        bounds=[(-1.0, 1.0)] * initial.size,
                        options={"maxiter": 2000, "maxcor": 20})
    change = start.copy()
    change[:, :dofs] = solution.x.reshape(frames, dofs) * unit
    return change


def _figures(model, result: StaticOptimizationResult, shift: np.ndarray, number: int) -> dict:
    scale = residual_scale(model, result.feet)
    force = np.linalg.norm(result.residuals[:, :3], axis=1) * scale[0]
    moment = np.linalg.norm(result.residuals[:, 3:ROOT_DOFS], axis=1) * scale[3]
    return {"pass": number, "residual_rms": float(np.sqrt(np.mean(force ** 2 + moment ** 2))),
            "residual_force_median_bw": float(np.median(force)),
            "residual_force_p95_bw": float(np.percentile(force, 95)),
            "residual_moment_median_bw_h": float(np.median(moment)),
            "root_shift_max_m": float(np.abs(shift[:, :3]).max()),
            "root_shift_max_rad": float(np.abs(shift[:, 3:ROOT_DOFS]).max())}


def reduce_residuals(model: mujoco.MjModel, clip: Clip, passes: int = 2, progress=None,
                     max_root_shift_m: float = MAX_SHIFT_M,
                     max_root_turn_rad: float = MAX_TURN_RAD,
                     max_com_shift_m: float = MAX_COM_SHIFT_M, com_shift_m=None,
                     **options) -> ResidualReduction:
    """``passes`` rounds of root change and static optimisation (module docstring);
    ``options`` go to :func:`static_optimization`. Pass 0 is the clip as given. No root
    translation moves further than ``max_root_shift_m`` (m) from the clip's and no root
    rotation further than ``max_root_turn_rad`` (rad; 0: rotations stay as measured). The first
    pass also moves the trunk's centre of mass, each horizontal coordinate within
    ``max_com_shift_m`` (m; 0: as tabulated; ``com_adjustment``), or by ``com_shift_m`` (3,), m,
    trunk frame, where given (e.g. :func:`shared_com_shift` over many clips of the bird)."""
    if not (max_root_shift_m > 0 and max_root_turn_rad >= 0 and max_com_shift_m >= 0):
        raise WorkbenchError("the bounds must be a root translation > 0 m, a root rotation >= 0 rad "
                             "and a centre-of-mass shift >= 0 m")
    bound = np.r_[np.full(3, max_root_shift_m), np.full(3, max_root_turn_rad)]
    dofs = ROOT_DOFS if max_root_turn_rad > 0 else 3
    shift, com = np.zeros((clip.frames, ROOT_DOFS)), np.zeros(3)
    current, adjusted, rows = clip, model, []
    result = first = static_optimization(model, current, progress=progress, **options)
    rows.append(dict(_figures(model, result, shift, 0), kept=True, com_shift_m=0.0))
    if not first.stance.any():
        table = pd.DataFrame(rows)
        table.attrs["note"] = NO_STANCE  # for whoever prints the table
        return ResidualReduction(clip, result, table, shift, first, NO_STANCE, com, model)
    contact = {key: options[key] for key in ("feet", "contact_points", "model_damping")
               if key in options}
    if options.get("measured_forces") is not None:
        contact["measured"] = tuple(options.get(key) for key in
                                    ("measured_forces", "measured_points", "measured_moments"))
    again = {key: value for key, value in options.items() if key != "stance"}  # held below
    for number in range(1, passes + 1):
        problem = root_problem(adjusted, current, first.stance, **contact)
        trial_com = com
        if number == 1 and (max_com_shift_m > 0 or com_shift_m is not None):
            problem, trial_com = with_com_shift(adjusted, current, problem, max_com_shift_m,
                                                 contact.get("model_damping", False),
                                                 com_shift_m)
        trial_model = shifted_model(model, trial_com)
        trial = root_change(problem, bound, shift, dofs)
        moved = _moved_clip(model, clip, trial)
        attempt = static_optimization(trial_model, moved, progress=progress,
                                      stance=first.stance, **again)
        row = _figures(model, attempt, trial, number)
        row["com_shift_m"] = float(np.abs(trial_com).max())
        row["kept"] = row["residual_rms"] < rows[-1]["residual_rms"]
        rows.append(row)
        if not row["kept"]:  # a pass that does not lower the residuals is undone
            break
        shift, current, result, com, adjusted = trial, moved, attempt, trial_com, trial_model
    return ResidualReduction(current, result, pd.DataFrame(rows), shift, first, "", com, adjusted)


def _moved_clip(model, clip: Clip, change: np.ndarray) -> Clip:
    """``clip`` with its root's qpos changed by ``change`` (frames, 6)."""
    qpos = clip.qpos.copy()
    qpos[:, :ROOT_DOFS] += change
    return with_qpos(model, dataclasses.replace(clip, name=f"{clip.name}_rra"), qpos)

"""Joint loads of a static-optimisation result: the net joint torques and the reserves' share.

A joint's net torque is what its muscles and its reserve together supply: inverse dynamics of
the solved motion (as static optimisation computes it) less the generalised forces of the
ground's forces and free moments on the feet. Without the ground's part, a stance leg's torques
would be those that swing the leg alone, a fraction of what it carries.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd

from workbench.errors import WorkbenchError
from workbench.inverse.frame_balance import inverse_model
from workbench.inverse.qp import ROOT_DOFS


def joint_torques(model: mujoco.MjModel, result, model_damping: bool = False) -> np.ndarray:
    """(frames, nv - 6) net torques of the joints below the root, N m (N on slides), for a
    ``StaticOptimizationResult`` with its ground forces at their points (``contact_points``,
    world frame) and free moments (``contact_moments``; none: zero). ``model_damping`` as
    the result was solved with (static optimisation's default: no damping)."""
    if result.qacc is None or result.contact_points is None:
        raise WorkbenchError("the result has no accelerations or contact points (an older file): "
                             "solve it again with ostrich-static-opt")
    inverse = inverse_model(model, model_damping)
    data = mujoco.MjData(inverse)
    bodies = [mujoco.mj_name2id(inverse, mujoco.mjtObj.mjOBJ_BODY, f) for f in result.feet]
    moments = result.contact_moments if result.contact_moments is not None \
        else np.zeros_like(result.contact_forces)
    ground, out = np.zeros(inverse.nv), []
    for frame in range(len(result.qpos)):
        data.qpos[:], data.qvel[:] = result.qpos[frame], result.qvel[frame]
        data.qacc[:] = result.qacc[frame]
        mujoco.mj_inverse(inverse, data)
        torque = data.qfrc_inverse.copy()
        for foot, body in enumerate(bodies):
            ground[:] = 0.0
            mujoco.mj_applyFT(inverse, data, result.contact_forces[frame, foot],
                              moments[frame, foot], result.contact_points[frame, foot], body,
                              ground)
            torque -= ground
        out.append(torque[ROOT_DOFS:])
    return np.array(out)


def reserve_shares(model: mujoco.MjModel, result, frames=None,
                   model_damping: bool = False) -> pd.DataFrame:
    """Per joint below the root: its reserve's RMS, its net torque's RMS (N m) and their ratio
    ``share`` (NaN for a joint that carries no torque) over ``frames`` (an index; default
    every frame)."""
    torques = joint_torques(model, result, model_damping)
    reserves = np.asarray(result.reserves)
    if frames is not None:
        torques, reserves = torques[frames], reserves[frames]
    reserve = np.sqrt((reserves ** 2).mean(axis=0))
    torque = np.sqrt((torques ** 2).mean(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(torque > 0, reserve / torque, np.nan)
    return pd.DataFrame({"joint": list(result.joint_names[ROOT_DOFS:]),
                         "reserve_rms_nm": reserve, "torque_rms_nm": torque, "share": share})

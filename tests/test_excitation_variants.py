"""Static optimisation's volume weighting and activation-dynamics variant, against hand-computed
cases and MuJoCo's own activation dynamics."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from workbench.inverse.activation import (
    activation_after,
    activation_bounds,
    excitations_through_steps,
    volume_weights,
)
from workbench.inverse.static_optimization import static_optimization
from workbench.mocap import load_clip

TWO = """<mujoco><worldbody><body><joint name="q" axis="0 1 0" range="-1 1"/>
<geom type="capsule" size="0.02 0.2" mass="1"/><site name="a" pos="0.05 0 0.1"/></body>
<site name="b" pos="0.05 0 0.4"/></worldbody>
<tendon><spatial name="t1"><site site="a"/><site site="b"/></spatial>
<spatial name="t2"><site site="a"/><site site="b"/></spatial></tendon>
<actuator><muscle name="m1" tendon="t1" force="1000" range="0.75 1.05" lengthrange="0.2 0.35"/>
<muscle name="m2" tendon="t2" force="250" range="0.5 1.5" lengthrange="0.2 0.3"/></actuator>
</mujoco>"""


def test_volume_weights_by_hand():
    """V ∝ F_max L0, L0 = lengthrange span / range span: 1000 N x 0.5 m and 250 N x 0.1 m."""
    model = mujoco.MjModel.from_xml_string(TWO)
    weights = volume_weights(model, np.arange(2))
    volumes = np.array([1000 * 0.15 / 0.3, 250 * 0.1 / 1.0])
    assert weights == pytest.approx(volumes / volumes.mean())


def test_one_step_inverse_recovers_held_excitations():
    """Activations reached by held excitations (forward: MuJoCo's dynamics in sub-steps) give the
    same excitations back; a step from 0.3 to itself needs u = 0.3 (da/dt = 0) by hand."""
    dt, tau_act, tau_deact = 0.025, np.full(4, 0.01), np.full(4, 0.04)
    start, held = np.full(4, 0.3), np.array([0.0, 0.2, 0.9, 1.0])
    after = activation_after(start, held, dt, tau_act, tau_deact)
    recovered = excitations_through_steps(np.stack([start, after]), dt, tau_act, tau_deact)
    assert recovered[1] == pytest.approx(held, abs=1e-9)
    still = excitations_through_steps(np.stack([start, start]), dt, tau_act, tau_deact)
    assert still[1] == pytest.approx(start, abs=1e-9)
    low, high = activation_bounds(start, dt, tau_act, tau_deact)
    assert low == pytest.approx(after[0]) and high == pytest.approx(after[3])


def test_bounds_follow_mujocos_own_activation_dynamics():
    """MuJoCo integrating the muscle's activation (1e-4 s steps) under full and no excitation
    for one clip step (0.025 s) from 0.3 lands on the bounds."""
    model = mujoco.MjModel.from_xml_string(TWO)
    model.opt.timestep = 1e-4
    tau = model.actuator_dynprm[:, :2]
    for control, bound in ((1.0, 1), (0.0, 0)):
        data = mujoco.MjData(model)
        data.act[:] = 0.3
        data.ctrl[:] = control
        for _ in range(250):
            mujoco.mj_step(model, data)
        expected = activation_bounds(np.full(2, 0.3), 0.025, tau[:, 0], tau[:, 1])[bound]
        assert data.act == pytest.approx(expected, abs=3e-3)


@pytest.fixture(scope="module")
def segment():
    clip = load_clip("cyclic")
    return dataclasses.replace(clip, qpos=clip.qpos[:30], qvel=clip.qvel[:30],
                               xipos=clip.xipos[:30], ximat=clip.ximat[:30])


def test_variants_keep_the_balance_and_the_bounds(models, segment):
    model = models["full"]
    plain = static_optimization(model, segment)
    varied = static_optimization(model, segment, weighting="volume", activation_dynamics=True)
    assert not varied.infeasible.any()
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    tau = model.actuator_dynprm[muscles, :2]
    for t in range(1, 30):  # each frame within reach of the previous one (solver tolerance)
        low, high = activation_bounds(varied.activations[t - 1], segment.timestep_s,
                                      tau[:, 0], tau[:, 1])
        assert np.all(varied.activations[t] >= low - 1e-9)
        assert np.all(varied.activations[t] <= high + 1e-9)
    assert varied.excitations.min() >= 0 and varied.excitations.max() <= 1
    # the same balance: the residuals change, the root is not carried by them instead
    assert np.median(np.linalg.norm(varied.residuals[:, :3], axis=1)) < 1.5 * max(
        1.0, np.median(np.linalg.norm(plain.residuals[:, :3], axis=1)))
    assert not np.allclose(varied.activations, plain.activations)
    with pytest.raises(ValueError, match="unknown weighting"):
        static_optimization(model, segment, weighting="mass")
    for bad in (-np.ones(len(plain.muscle_names)), np.ones(3)):
        with pytest.raises(ValueError, match="muscle_weights"):
            static_optimization(model, segment, muscle_weights=bad)

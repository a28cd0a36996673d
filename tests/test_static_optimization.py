"""Static optimisation: the QP meets the required joint forces; activation dynamics inverted."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from tests.conftest import file_imbalance
from workbench.inverse.activation import excitations_from_activations
from workbench.inverse.cli import static_opt_main
from workbench.inverse.foot_contact import PYRAMID_MU
from workbench.inverse.frame_balance import FrameBalance
from workbench.inverse.smoothing import interior_frames, smoothed_derivatives
from workbench.inverse.static_optimization import result_arrays, static_optimization
from workbench.mocap import load_clip


@pytest.fixture(scope="module")
def segment():
    clip = load_clip("cyclic")
    return dataclasses.replace(clip, qpos=clip.qpos[:40], qvel=clip.qvel[:40],
                               xipos=clip.xipos[:40], ximat=clip.ximat[:40])


@pytest.fixture(scope="module")
def solved(models, segment):
    return static_optimization(models["full"], segment)


def _applied(model, data, body, force, point, moment):
    """Generalised force of a force at a world point and a pure moment on ``body`` (MuJoCo)."""
    out = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, force, moment, point, body, out)
    return out


def test_solution_meets_the_inverse_dynamics(models, segment, solved):
    import copy

    model = copy.deepcopy(models["full"])
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.dof_damping[:] = 0.0  # static optimisation leaves the model's joint damping out
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    frame = FrameBalance(model, muscles, np.ones(len(muscles)))
    qpos, qvel, qacc = smoothed_derivatives(segment.qpos, segment.timestep_s)
    for index in (5, 20, 35):
        muscle, contact, rhs, _ = frame.matrices(qpos[index], qvel[index], qacc[index])
        forces = np.zeros((model.nv,))
        forces += muscle @ solved.activations[index]
        for foot in range(2):  # each foot's force at its centre of pressure, and its moment
            forces += _applied(model, frame.data, frame.feet[foot],
                               solved.contact_forces[index, foot],
                               solved.contact_points[index, foot],
                               solved.contact_moments[index, foot])
        forces[:6] += solved.residuals[index]
        forces[6:] += solved.reserves[index]
        assert np.abs(forces - rhs).max() < 1e-3 * max(1.0, np.abs(rhs).max())


def test_bounds_cone_and_stance(solved):
    assert not solved.infeasible.any()
    assert solved.activations.min() >= 0 and solved.activations.max() <= 1
    forces = solved.contact_forces
    assert np.all(forces[~solved.stance] == 0)
    tangential = np.linalg.norm(forces[..., :2], axis=-1)
    assert np.all(tangential <= PYRAMID_MU * np.sqrt(2) * forces[..., 2] + 1e-6)
    assert solved.stance.any() and not solved.stance.all()
    # While a foot is down the ground carries much of the weight, so the root residual
    # is far below body weight (78.6 kg * 9.81 = 771 N) in most stance frames.
    down = solved.stance.any(axis=1)
    assert np.median(np.linalg.norm(solved.residuals[down, :3], axis=1)) < 0.5 * 771


def test_activation_dynamics_inversion_recovers_the_excitation():
    dt, steps = 0.0005, 4000
    time = np.arange(steps) * dt
    excitation = 0.5 + 0.4 * np.sin(2 * np.pi * 2.0 * time)
    activation, a = np.zeros(steps), 0.0
    prm = np.array([0.01, 0.04, 0.0])
    for i, u in enumerate(excitation):  # MuJoCo's own muscle activation dynamics
        a += dt * mujoco.mju_muscleDynamics(u, a, prm)
        activation[i] = a
    recovered = excitations_from_activations(activation[:, None], dt, np.array([0.01]),
                                             np.array([0.04]))[:, 0]
    assert np.abs(recovered[200:-200] - excitation[200:-200]).max() < 0.01


@pytest.fixture(scope="module")
def cli_file(tmp_path_factory):
    """``ostrich-static-opt --clip 0026``'s file and what it printed (solved once: two tests
    read it)."""
    import contextlib
    import io

    out, printed = tmp_path_factory.mktemp("cli") / "so.npz", io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert static_opt_main(["--clip", "0026", "--out-file", str(out)]) == 0
    return out, printed.getvalue()


def test_cli_writes_the_per_frame_file(cli_file):
    out, printed = cli_file
    assert "0 infeasible" in printed
    data = np.load(out)
    assert {"time_s", "qpos", "qvel", "activations", "excitations", "contact_forces", "residuals",
            "reserves", "stance", "infeasible", "actuator_names"} <= set(data.files)
    assert data["excitations"].shape == (len(data["time_s"]), 120)
    assert static_opt_main(["--clip", "nope"]) == 2


def test_measured_ground_forces_are_applied_instead_of_solved(models, segment):
    """Measured forces act at each foot's centre of mass, as the one-point contact model's."""
    solved = static_optimization(models["full"], segment, contact_points="com")
    again = static_optimization(models["full"], segment, measured_forces=solved.contact_forces,
                                contact_points="com")
    assert np.array_equal(again.contact_forces, solved.contact_forces)
    # Given the same foot forces, the muscles come out the same up to the solver's
    # tolerance (measured: median 0, 99th percentile 0.01, one entry 0.1 at a saturated muscle).
    difference = np.abs(again.activations - solved.activations)
    assert np.median(difference) < 1e-6 and np.percentile(difference, 99) < 0.02
    with pytest.raises(ValueError, match="measured_forces must have shape"):
        static_optimization(models["full"], segment, measured_forces=np.zeros((3, 2, 3)))


def test_measured_loads_at_their_centres_of_pressure_reproduce_the_solved_ones(models, segment,
                                                                             solved):
    """Each foot's solved resultant (force, centre of pressure, free moment; the contact model
    at the foot geoms) given back as a measurement leaves the muscles as they were: the loads
    are applied by the point Jacobian, not the solver's pyramid columns."""
    again = static_optimization(models["full"], segment, measured_forces=solved.contact_forces,
                                measured_points=solved.contact_points,
                                measured_moments=solved.contact_moments)
    assert np.array_equal(again.contact_points, solved.contact_points)
    assert np.array_equal(again.contact_moments, solved.contact_moments)
    difference = np.abs(again.activations - solved.activations)
    assert np.median(difference) < 1e-6 and np.percentile(difference, 99) < 0.02
    at_com = static_optimization(models["full"], segment, measured_forces=solved.contact_forces)
    assert np.abs(at_com.activations - solved.activations).max() > 0.05  # where they act matters
    with pytest.raises(ValueError, match="need measured_forces"):
        static_optimization(models["full"], segment, measured_points=solved.contact_points)


def test_applied_loads_equal_mujocos_own(models, segment):
    """FrameBalance.applied against mj_applyFT: forces at world points with free moments."""
    model = models["full"]
    frame = FrameBalance(model, np.array([], dtype=int), np.ones(0))
    qpos, qvel, qacc = smoothed_derivatives(segment.qpos, segment.timestep_s)
    frame.matrices(qpos[10], qvel[10], qacc[10])
    rng = np.random.default_rng(3)
    forces, moments = rng.normal(0, 300, (2, 3)), rng.normal(0, 20, (2, 3))
    points = frame.data.xipos[list(frame.feet)] + rng.normal(0, 0.1, (2, 3))
    expected = sum(_applied(model, frame.data, body, forces[k], points[k], moments[k])
                   for k, body in enumerate(frame.feet))
    assert np.allclose(frame.applied(forces, points, moments), expected, rtol=1e-12, atol=1e-9)
    at_com = sum(_applied(model, frame.data, body, forces[k], frame.data.xipos[body],
                          np.zeros(3)) for k, body in enumerate(frame.feet))
    assert np.allclose(frame.applied(forces), at_com, rtol=1e-12, atol=1e-9)


def test_the_balance_recomputes_from_the_file_with_mujocos_own_forces(models, cli_file):
    """Independent of the solver's matrices: MuJoCo's inverse dynamics, its actuator forces at the
    solved activations (mj_fwdActuation) and the ground forces applied at the stored points."""
    assert file_imbalance(models["full"], np.load(cli_file[0]), (10, 30, 50)) < 1e-3


def test_interior_frames_are_where_the_smoothed_acceleration_is_trustworthy():
    """A 1.5 Hz sine (about an ostrich's stride rate) sampled at 40 Hz: where the smoothing
    window lies inside the clip the acceleration is within 8 % of the exact one's amplitude
    (the filter's attenuation); at the ends, which interior_frames leaves out, the error is
    more than 2.5 times that."""
    time = np.arange(40) * 0.025
    omega = 2 * np.pi * 1.5
    qpos = np.sin(omega * time + 0.3)[:, None]
    _, _, acceleration = smoothed_derivatives(qpos, 0.025)
    error = np.abs(acceleration[:, 0] + omega ** 2 * np.sin(omega * time + 0.3))
    inside = interior_frames(40)
    assert inside.sum() == 32 and not inside[:4].any() and not inside[-4:].any()
    assert error[inside].max() < 0.08 * omega ** 2
    assert error[~inside].max() > 2.5 * error[inside].max()


def test_toe_stance_by_hand(models):
    """One pose held for 10 frames, then the bird lifted 5 cm per frame (2 m/s). While held, a
    foot is on its toes exactly when its lowest collision geom (MuJoCo's geom_xpos) is within
    5 cm of the lowest of both feet; from the last held frame on (central differences reach
    1 m/s there) no foot is. Slid at 2 m/s along the floor, the feet are never planted. Held
    10 cm up it stands as on the floor; 20 cm up (beyond a foot's height, 15 cm) it never does."""
    from workbench.inverse.foot_contact import toe_stance

    model = models["full"]
    contacts = FrameBalance(model, np.array([], dtype=int), np.ones(0)).contacts
    standing = load_clip("cyclic").qpos[20]
    data = mujoco.MjData(model)
    data.qpos[:] = standing
    mujoco.mj_kinematics(model, data)
    lowest = np.array([data.geom_xpos[geoms, 2].min() for geoms in contacts.geoms])
    expected = lowest < lowest.min() + 0.05
    held = np.repeat(standing[None], 20, axis=0)
    root_z, root_x = model.joint("root_z").qposadr[0], model.joint("root_x").qposadr[0]
    lifted = held.copy()
    lifted[10:, root_z] += 0.05 * np.arange(1, 11)
    stance = toe_stance(model, contacts, lifted, 0.025)
    assert expected.any() and (stance[:9] == expected).all()
    assert not stance[9:].any()
    slid = held.copy()
    slid[:, root_x] += 0.05 * np.arange(20)  # 2 m/s at 40 Hz
    assert not toe_stance(model, contacts, slid, 0.025).any()
    raised = held.copy()
    raised[:, root_z] += 0.1
    assert np.array_equal(toe_stance(model, contacts, raised, 0.025),
                          np.repeat(expected[None], 20, axis=0))
    raised[:, root_z] += 0.1
    assert not toe_stance(model, contacts, raised, 0.025).any()


def test_toe_stance_adds_the_planted_frames_to_the_thresholds(models, segment, solved):
    """With ``toe_stance`` (the default) a foot stands where the thresholds or its planted
    toes say so; without it, where the thresholds do."""
    from workbench.inverse.foot_contact import toe_stance

    model = models["full"]
    on_toes = toe_stance(model, FrameBalance(model, np.array([], dtype=int), np.ones(0)).contacts,
                         smoothed_derivatives(segment.qpos, segment.timestep_s)[0],
                         segment.timestep_s)
    thresholds = static_optimization(model, segment, toe_stance=False)
    assert np.array_equal(solved.stance, thresholds.stance | on_toes)
    assert (solved.stance & ~thresholds.stance).any()


def test_the_models_joint_damping_is_left_out_unless_asked_for(models):
    """In flight the root residual is the root rows of inverse dynamics alone, so keeping the
    model's damping adds exactly damping x velocity there (MuJoCo's passive force, by hand
    from ``dof_damping``); the inverse model keeps no damping by default."""
    from workbench.inverse.frame_balance import inverse_model

    model, clip = models["full"], load_clip("cyclic")
    part = dataclasses.replace(clip, qpos=clip.qpos[:40], qvel=clip.qvel[:40],
                               xipos=clip.xipos[:40], ximat=clip.ximat[:40])
    stance = np.zeros((40, 2), dtype=bool)  # all flight: no ground force to share the load
    without = static_optimization(model, part, stance=stance)
    kept = static_optimization(model, part, stance=stance, model_damping=True)
    assert model.dof_damping[:6].min() > 0 and not inverse_model(model).dof_damping.any()
    expected = model.dof_damping[:6] * without.qvel[:, :6]
    assert kept.residuals - without.residuals == pytest.approx(expected, abs=1e-6)
    # the file says which: the model's damping per degree of freedom, or none
    assert np.array_equal(result_arrays(kept)["joint_damping"], model.dof_damping)
    assert result_arrays(without)["joint_damping"].shape == (model.nv,)
    assert not result_arrays(without)["joint_damping"].any()


def test_joint_torques_are_what_muscles_and_reserves_supply(models, solved):
    """The net joint torques (inverse dynamics less the ground's forces) against MuJoCo's own
    actuator forces at the solved activations plus the reserves; the reserves' share by hand."""
    from workbench.inverse.joint_loads import joint_torques, reserve_shares

    model = models["full"]
    torques = joint_torques(model, solved)
    data = mujoco.MjData(model)
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    supplied = []
    for qpos, qvel, activations in zip(solved.qpos, solved.qvel, solved.activations):
        data.qpos[:], data.qvel[:] = qpos, qvel
        data.act[model.actuator_actadr[muscles]] = activations
        mujoco.mj_forward(model, data)
        supplied.append(data.qfrc_actuator[6:].copy())
    supplied = np.array(supplied) + solved.reserves
    assert np.abs(torques - supplied).max() < 1e-6 * np.abs(supplied).max()
    shares = reserve_shares(model, solved, frames=slice(4, -4))
    rms = np.sqrt((solved.reserves[4:-4] ** 2).mean(axis=0))
    expected = rms / np.sqrt((supplied[4:-4] ** 2).mean(axis=0))
    finite = np.isfinite(expected)
    assert np.allclose(shares.share.to_numpy()[finite], expected[finite], rtol=1e-6)
    assert list(shares.joint) == list(solved.joint_names[6:])

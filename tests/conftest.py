"""Shared fixtures: the project's model source and built models, once per session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from workbench.build import build_model, build_spec, load_source
from workbench.build.source import DEFAULT_SPECS, DEFAULT_TABLES

GROUPS = {"r_femur": "leg", "l_femur": "leg", "vertebra1": "neck"}


@pytest.fixture(scope="session")
def source():
    return load_source()


@pytest.fixture(scope="session")
def models(source):
    return {variant: build_model(variant, source) for variant in source.variants}


@pytest.fixture(scope="session")
def built_specs(source):
    specs = {}
    for variant in source.variants:
        spec = build_spec(variant, source)
        spec.compile()
        specs[variant] = spec
    return specs


@pytest.fixture()
def table_copy(tmp_path: Path) -> Path:
    """A writable copy of muscle_tables/ and specs/ (meshes linked, not copied)."""
    shutil.copytree(DEFAULT_TABLES, tmp_path / "muscle_tables")
    specs = tmp_path / "specs"
    shutil.copytree(DEFAULT_SPECS, specs, ignore=shutil.ignore_patterns("meshes"))
    (specs / "meshes").symlink_to(DEFAULT_SPECS / "meshes")
    return tmp_path


@pytest.fixture()
def refused(capsys):
    """``refused(code, *fragments)``: the command exited 2 with one ``error:`` line holding
    every fragment."""

    def check(code: int, *fragments: str) -> str:
        error = capsys.readouterr().err.strip()
        assert code == 2, error
        assert error.startswith("error: ") and len(error.splitlines()) == 1, error
        for fragment in fragments:
            assert fragment in error, f"{fragment!r} not in {error!r}"
        return error

    return check


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes (to show an earlier output is intact)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def exit_status(command, argv: list[str]) -> int:
    """``command(argv)``'s exit status: what it returns, or the status argparse exits with on a
    command line it refuses (a missing required option, an unknown one, a bad value)."""
    try:
        return command(argv)
    except SystemExit as done:
        return done.code


def assert_writes_nothing(command, argv: list[str], tmp_path: Path, refused, message: str) -> None:
    """Run ``command`` on ``argv`` ({tmp}: the test folder, {keep}: a file there) and check the
    refusal: exit 2, one line with ``message``, no new file, ``keep`` untouched."""
    keep = tmp_path / "keep.txt"
    keep.write_text("keep")
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = [a.format(tmp=tmp_path, keep=keep) for a in argv]
    refused(exit_status(command, argv), message)
    assert sorted(p.name for p in tmp_path.iterdir()) == before and keep.read_text() == "keep"


def file_imbalance(model, result, frames) -> float:
    """The largest relative imbalance over ``frames`` of a static-optimisation file ``result``
    (its loaded arrays), recomputed with MuJoCo alone: inverse dynamics of its motion (contacts
    and joint damping off, as static optimisation computes it) against the actuator forces at
    its activations (``mj_fwdActuation``), its ground forces at their points and its residuals
    and reserves."""
    import copy

    import mujoco
    import numpy as np

    model = copy.deepcopy(model)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.dof_damping[:] = 0.0
    data = mujoco.MjData(model)
    muscles = np.flatnonzero(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
    bodies = [model.body(name).id for name in result["contact_bodies"]]
    worst = 0.0
    for index in frames:
        data.qpos[:], data.qvel[:] = result["qpos"][index], result["qvel"][index]
        data.qacc[:] = result["qacc"][index]
        mujoco.mj_inverse(model, data)
        required = data.qfrc_inverse.copy()
        data.act[model.actuator_actadr[muscles]] = result["activations"][index]
        mujoco.mj_fwdActuation(model, data)
        supplied = data.qfrc_actuator.copy()
        for body, force, point, moment in zip(bodies, result["contact_forces"][index],
                                              result["contact_points"][index],
                                              result["contact_moments"][index]):
            mujoco.mj_applyFT(model, data, force, moment, point, body, supplied)
        supplied[:6] += result["residuals"][index]
        supplied[6:] += result["reserves"][index]
        worst = max(worst, np.abs(supplied - required).max() / max(1.0, np.abs(required).max()))
    return worst


def mujoco_root_rows(model, clip, loads=None, feet=()):
    """(frames, 6) MuJoCo alone: the root rows of inverse dynamics (contacts and joint damping
    off, as static optimisation computes it) at the clip's smoothed motion, less those of
    ``loads`` (a ``MeasuredLoads``, on the bodies ``feet``) at their world points
    (``mj_applyFT``), where given."""
    import copy

    import mujoco
    import numpy as np

    from workbench.inverse.smoothing import smoothed_derivatives

    inverse = copy.deepcopy(model)
    inverse.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    inverse.dof_damping[:] = 0.0
    data, rows = mujoco.MjData(inverse), []
    bodies = [inverse.body(name).id for name in feet]
    for frame, (pose, velocity, acceleration) in enumerate(
            zip(*smoothed_derivatives(clip.qpos, clip.timestep_s))):
        data.qpos[:], data.qvel[:], data.qacc[:] = pose, velocity, acceleration
        mujoco.mj_inverse(inverse, data)
        applied = np.zeros(inverse.nv)
        for foot, body in enumerate(bodies if loads is not None else []):
            mujoco.mj_applyFT(inverse, data, loads.forces[frame, foot], loads.moments[frame, foot],
                              loads.points[frame, foot], body, applied)
        rows.append(data.qfrc_inverse[:6] - applied[:6])
    return np.array(rows)


def rankin_pelvis_pairs():
    """Each shared pelvis attachment of the right leg as (Rankin's point, its axes renamed to
    ours; our point in the trunk frame), m, read from the two models' path-point tables."""
    import numpy as np
    import pandas as pd

    from workbench.kinematics import Y_UP_TO_Z_UP

    root = Path(__file__).resolve().parents[1]
    ours = pd.read_csv(root / "muscle_tables" / "path_points.csv")
    theirs = pd.read_csv(root / "models" / "rankin2016" / "tables" / "path_points.csv")
    pairs = []
    for row in ours[(ours.body == "ostrich") & ours.muscle.str.startswith("r_")].itertuples():
        match = theirs[(theirs.muscle.str.lower() == row.muscle) & (theirs.point == row.point)
                       & (theirs.body == "pelvis")]
        if len(match) == 1:
            pairs.append((Y_UP_TO_Z_UP @ match[["x_m", "y_m", "z_m"]].to_numpy(float)[0],
                          np.array([row.x_m, row.y_m, row.z_m])))
    return [np.array(side) for side in zip(*pairs)]


def filled_agent(**overrides):
    """An agent (4 observations, 2 actions, 16x16 networks unless overridden) whose replay holds
    100 random transitions in episodes of 20 steps."""
    import numpy as np

    from workbench.control.agents.agent import make_agent
    from workbench.control.agents.config import AgentConfig

    agent = make_agent(AgentConfig(**{"replay_size": 1000, "hidden_sizes": "16,16", **overrides}),
                       4, 2, 1, 0)
    rng = np.random.default_rng(0)
    for step in range(100):
        agent.replay.add(rng.normal(size=(1, 4)), rng.uniform(-1, 1, (1, 2)), rng.normal(size=1),
                         rng.normal(size=(1, 4)), [False], [step % 20 == 19])
    return agent


def flat_parameters(module):
    """A module's parameters as one detached, copied vector."""
    import torch

    return torch.cat([p.detach().flatten().clone() for p in module.parameters()])


SLOW_TESTS = {line.strip() for line in (Path(__file__).parent / "slow_tests.txt").read_text()
              .splitlines() if line.strip() and not line.startswith("#")}


def pytest_collection_modifyitems(config, items):
    """Mark the tests of ``slow_tests.txt`` (measured, see its header) ``slow``."""
    for item in items:
        if item.nodeid.split("[", 1)[0] in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)

"""Benchmark: the exported ostrich simulated forward in OpenSim and in MuJoCo, in one run.

A model built from tables (default: Rankin et al.'s one-legged OpenSim ostrich as
``ostrich-import osim`` makes it, 34 muscles; ``--tables/--specs`` for another, e.g. the
project's 120-muscle bird, which OpenSim integrates very slowly) is exported with
``ostrich-export``'s code, lifted 10 m against gravity so that it falls freely for the whole run
(the export has no ground contact), and driven by the same constant excitations (uniform in
[0, 0.5], seed 0) from the same state: wall time per simulated second in each engine (their
ratio) and how closely the joint trajectories agree.

Run: python benchmarks/opensim_vs_mujoco.py [--seconds 0.2] [--tables T --specs S]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

LIFT_M = 10.0
ACCURACY = 1e-3


def lift_joint(model) -> str:
    """The slide joint that points most against gravity (the root's vertical translation)."""
    up = -np.asarray(model.opt.gravity) / np.linalg.norm(model.opt.gravity)
    slides = [i for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE
              and model.jnt_bodyid[i] == 1]
    return model.joint(max(slides, key=lambda i: float(np.dot(model.jnt_axis[i], up)))).name


def mujoco_run(model, excitations, seconds: float, samples: np.ndarray):
    data = mujoco.MjData(model)
    data.qpos[model.joint(lift_joint(model)).qposadr[0]] += LIFT_M
    data.ctrl[:] = excitations
    out, start = [], time.perf_counter()
    for t in samples:
        while data.time < t - 1e-12:
            mujoco.mj_step(model, data)
        out.append(data.qpos.copy())
    return np.array(out), time.perf_counter() - start


def opensim_run(path: Path, model, excitations, seconds: float, samples: np.ndarray):
    import opensim

    opensim.Logger.setLevelString("error")
    osim = opensim.Model(str(path))
    controller, forces = opensim.PrescribedController(), osim.getForceSet()
    for index in range(model.nu):
        name = model.actuator(index).name
        if model.actuator_dyntype[index] != mujoco.mjtDyn.mjDYN_MUSCLE:
            continue
        controller.addActuator(opensim.Actuator.safeDownCast(forces.get(name)))
        controller.prescribeControlForActuator(name, opensim.Constant(float(excitations[index])))
    osim.addController(controller)
    state = osim.initSystem()
    lifted = osim.getCoordinateSet().get(lift_joint(model))
    lifted.setValue(state, lifted.getValue(state) + LIFT_M, False)
    muscles = osim.getMuscles()  # keep the set alive while its muscles are used
    for index in range(muscles.getSize()):
        muscles.get(index).setActivation(state, 0.0)  # MuJoCo's start unactivated too
    osim.equilibrateMuscles(state)
    manager = opensim.Manager(osim)
    manager.setIntegratorAccuracy(ACCURACY)
    manager.initialize(state)
    names = [model.joint(i).name for i in range(model.njnt)]
    out, start = [], time.perf_counter()
    for t in samples:
        if t > 0:
            state = manager.integrate(float(t))
        coordinates = osim.getCoordinateSet()
        out.append([coordinates.get(n).getValue(state) for n in names])
    return np.array(out), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=0.2)
    parser.add_argument("--tables", type=Path)
    parser.add_argument("--specs", type=Path)
    args = parser.parse_args()
    from workbench.build import build_model, load_source
    from workbench.opensim.export import export_osim

    with tempfile.TemporaryDirectory() as folder:
        if args.tables is None:
            from workbench.build.inertia_report import RANKIN_OSIM
            from workbench.opensim.stage import OsimImportConfig, run_osim_import

            args.tables, args.specs = Path(folder) / "tables", Path(folder) / "specs"
            run_osim_import(OsimImportConfig(path=RANKIN_OSIM, out_tables=args.tables,
                                             out_specs=args.specs, length_samples=500))
        model = build_model("full", load_source(args.tables, args.specs))
    excitations = np.random.default_rng(0).uniform(0.0, 0.5, model.nu)
    excitations[model.actuator_dyntype != mujoco.mjtDyn.mjDYN_MUSCLE] = 0.0
    samples = np.linspace(0.0, args.seconds, 5)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "ostrich.osim"
        export_osim(model, path)
        ours, mujoco_s = mujoco_run(model, excitations, args.seconds, samples)
        theirs, opensim_s = opensim_run(path, model, excitations, args.seconds, samples)
    muscles = int((model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE).sum())
    print(f"{model.nbody - 1} bodies, {muscles} muscles, {model.njnt} joints; {args.seconds:g} s "
          "simulated, same constant excitations, free fall")
    print(f"  MuJoCo  (timestep {model.opt.timestep * 1000:g} ms): {mujoco_s:8.3f} s wall "
          f"({mujoco_s / args.seconds:.3f} s per simulated s)")
    print(f"  OpenSim (Manager, accuracy {ACCURACY:g}):   {opensim_s:8.3f} s wall "
          f"({opensim_s / args.seconds:.3f} s per simulated s)")
    print(f"  speed ratio OpenSim / MuJoCo: {opensim_s / mujoco_s:.0f}x")
    hinges = [i for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    for k, t in enumerate(samples[1:], start=1):
        difference = np.degrees(np.abs(ours[k, hinges] - theirs[k, hinges]))
        print(f"  t = {t:.3f} s: joint angles differ by {np.sqrt((difference ** 2).mean()):6.2f} deg "
              f"RMS, {difference.max():6.2f} max")


if __name__ == "__main__":
    main()

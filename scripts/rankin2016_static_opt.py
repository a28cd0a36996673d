"""Our static optimisation on Rankin et al.'s (2016) own OpenSim ostrich, run and ground forces.

Rankin's OpenSim static optimisation (RSO) of this run agrees with the guinea-fowl EMG at a mean
Jaccard of 0.44; ours on our ostrich and its clips at 0.28. This script asks whether the gap lies
in the method or in the model and motion: it runs ``ostrich-static-opt``'s solver on Rankin's
model (``models/rankin2016``), on Rankin's run (``rankin2016_run_cyclic``: the one recorded
stride, 0.75 s, repeated three times by ``ostrich-mocap cyclic``, so that the report sees whole
strides), with the ground's forces

* ``solved_contact``: solved at the heel and toe spheres placed from the walk's force plates
  (``ostrich-import contact``), stance from the clip's own foot trajectories, as on our ostrich;
* ``measured_grf``: Rankin's force-plate record (``Ostrich_Run_GRF_ground.xml``: forces,
  centres of pressure and free torques), as Rankin's RSO had them; frame k of each repeat gets
  the record at the run's frame k, its centres of pressure carried forward by the repeat's
  forward travel;
* ``measured_grf_dynamics``: the same, each frame's activations bounded by what activation
  dynamics reach from the previous frame's (``--activation-dynamics``).

Uniform weighting (sum of squared activations, OpenSim's default), no activation dynamics, no
joint damping: the project's defaults; nothing is tuned on the EMG. The report compares each
with the EMG and with Rankin's own RSO and RCMCC timing (``reference_data/rankin2016/
emg_muscle_map.csv`` maps the reference muscles onto Rankin's names).

Run: python scripts/rankin2016_static_opt.py --out reports/emg_rankin2016 (about 10 s)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RANKIN = ROOT / "models" / "rankin2016"
LOADS = ROOT / "reference_data" / "rankin2016" / "Ostrich_Run_GRF_ground.xml"
MUSCLE_MAP = ROOT / "reference_data" / "rankin2016" / "emg_muscle_map.csv"
FEET = ("R_pes", "L_pes")
SECTION = 30
"""Frames of the run's one stride, as ``scripts/import_rankin2016.sh`` repeats it."""


def cyclic_loads(model, cyclic, forward: int) -> dict:
    """``static_optimization``'s measured-load arguments for the cyclic run: the run's record
    at frame k of the section for frame k of every repeat, the centres of pressure moved by
    the repeat's forward travel (joint ``forward``'s advance, along the world axis it
    slides)."""
    from workbench.build.ground_contact import measured_ground_loads
    from workbench.control.static_optimization import LOADED_STANCE_FRACTION, ground_frame

    loads = measured_ground_loads(LOADS, FEET, SECTION, cyclic.timestep_s)
    repeats = cyclic.frames // SECTION
    advance = (cyclic.qpos[SECTION, forward] - cyclic.qpos[0, forward]) \
        * model.jnt_axis[forward]
    travel = np.repeat(np.arange(repeats), SECTION)[:, None, None] * advance
    forces, moments = (np.tile(values, (repeats, 1, 1)) for values in (loads.forces, loads.moments))
    points = np.tile(loads.points, (repeats, 1, 1)) + travel  # unloaded: no force to place
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    stance = forces @ ground_frame(model)[0] > LOADED_STANCE_FRACTION * weight
    return dict(measured_forces=forces, measured_points=points, measured_moments=moments,
                stance=stance, toe_stance=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="report folder (replaced)")
    args = parser.parse_args()

    from workbench.build import build_model, load_source
    from workbench.control.static_optimization import static_optimization, write_result
    from workbench.emg.cli import main as emg_report
    from workbench.mocap.clips import load_clip

    model = build_model("full", load_source(RANKIN / "tables", RANKIN / "specs"))
    clip = load_clip("rankin2016_run_cyclic", "Rankin2016_Ostrich")
    if clip.frames % SECTION:
        raise SystemExit(f"{clip.name}: {clip.frames} frames, not repeats of {SECTION}")
    forward = clip.joint_names.index("pelvis_tx")
    measured = cyclic_loads(model, clip, forward)
    variants = {"solved_contact": dict(stance_from_clip=True), "measured_grf": measured,
                "measured_grf_dynamics": dict(measured, activation_dynamics=True)}
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    recorded = measured["measured_forces"].sum(axis=1)[:, 1] / weight  # y is up
    readme = args.out / "README.md"
    kept = readme.read_bytes() if readme.is_file() else None  # the report replaces the folder
    with tempfile.TemporaryDirectory() as work:
        files = []
        for label, options in variants.items():
            result = static_optimization(model, clip, feet=FEET, **options)
            path = write_result(result, Path(work) / f"{label}.npz")
            files += ["--excitations", f"{label}={path}"]
            force = np.linalg.norm(result.residuals[:, :3], axis=1) / weight
            vertical = result.contact_forces.sum(axis=1)[:, 1] / weight
            print(f"{label}: root residual force median {np.median(force):.3f} BW, 95th "
                  f"percentile {np.percentile(force, 95):.3f} BW; vertical ground force peak "
                  f"{vertical.max():.2f} BW, RMS from the record's "
                  f"{np.sqrt(np.mean((vertical - recorded) ** 2)):.3f} BW")
        code = emg_report([*files, "--muscle-map", str(MUSCLE_MAP), "--out", str(args.out)])
    if kept is not None:
        readme.write_bytes(kept)
    raise SystemExit(code)


if __name__ == "__main__":
    main()

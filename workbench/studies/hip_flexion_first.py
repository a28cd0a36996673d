"""Is our hip's parametrisation the gap? Rankin's run on our ostrich with a flexion-first hip.

Our hip turns the femur by three hinges in the order x (abduction), y (flexion), z (long-axis
rotation), with the published OstrichRL limits. At a running hip's flexion (y near -75 degrees)
x and z are nearly parallel, and Rankin et al.'s (2016) femur pose in that run asks for x and z
far outside the limits (``ostrich-study rankin-pose-check``). Rankin's OpenSim hip turns the
same femur frame (ours is Rankin's with the axes renamed) by flexion first: in our axes the
order y, x, z. This study builds that hip on a copy of our tables and sees what it changes.

``flexion_first_source`` reorders each hip's three hinges to y, x, z in a copy of our tables
(``workbench.build.hinge_order``), with Rankin's coordinate ranges mapped onto ours. The mapping is fitted,
not assumed: Rankin's femur, posed over a 5 x 5 x 5 grid of his hip coordinates and placed in
our trunk's frame through the pelvis attachment fit, is solved for our three hinges; each of our
hinges comes out as one of Rankin's coordinates plus a constant (-extension - 0.5 rad, the
28.65-degree pitch between his pelvis frame and our trunk; abduction; rotation; mirrored on the
left) to 1e-5 rad, so Rankin's box of ranges becomes ours exactly. The muscles are unchanged
(the tables' published length ranges); only the hip's hinges differ.

Copies of the run, each made cyclic (frames 0:30, three repeats) and solved by
``ostrich-static-opt``'s solver with Rankin's force plates (``ostrich-study rankin-static-opt``:
measured ground forces, and the same with activation dynamics):

* ``committed``: the committed retarget (``clips/ostrich/rankin2016_run``, fitted with the walk);
* ``published_hip``: the run retargeted alone, as the next, on the published hip;
* ``flexion_first``: the same markers on the flexion-first hip;
* ``published_hip_pinned``, ``flexion_first_pinned``: the same with a marker beside each leg
  segment and the markers' offsets held (``pinned_markers``).

The virtual markers are ``reference_data/rankin2016/virtual_markers.csv``: the trunk's mapped
through the pelvis attachment fit (``ostrich-study rankin-placements``).

Writes, into --out: an EMG report per copy (``<copy>/``), ``summary.csv`` (per copy and variant:
Jaccard per muscle and mean, root residuals, the right leg's reserves), ``pose.csv`` (per copy:
marker RMSE; medians over the run of each segment's turn from Rankin's pose and of the hip
joint centre's distance; the frames with a hip hinge at a limit).

Run: ostrich-study hip-flexion-first --out reports/hip_flexion_first (about 2 min);
``--add-variant SPECS`` writes the variant into SPECS/model.yaml instead.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.build import build_model, load_source
from workbench.build.hinge_order import with_hinge_order, write_variant
from workbench.clips import load_clip, reordered_clip
from workbench.config import path_field
from workbench.errors import WorkbenchError
from workbench.inverse.joint_loads import reserve_shares
from workbench.inverse.smoothing import interior_frames
from workbench.inverse.static_optimization import static_optimization
from workbench.mocap.cyclic import cyclic_clip
from workbench.mocap.markers import load_markers
from workbench.studies.emg_comparison import emg_report, with_jaccard
from workbench.studies.output import Progress, StudyOutput, csv_text, quiet
from workbench.studies.rankin import CLIPS, DATA, RENAMED, pelvis_transform, rankin_model, with_rankin_hip
from workbench.studies.rankin_pose_check import retargeted_run, segment_rows
from workbench.studies.rankin_retarget import retarget_setup
from workbench.studies.rankin_static_opt import SECTION, SUBJECTS, clip_report

COMMAND = "ostrich-study hip-flexion-first"


@dataclass
class HipFlexionFirstConfig:
    add_variant: Path | None = path_field("write the flexion-first variant into SPECS/model.yaml "
                                          "(e.g. the project's specs) and stop")


ORDER = ("y", "x", "z")
"""The flexion-first hinge order, in our axes (Rankin's extension, abduction, rotation)."""
RANKIN_HIP = ("extension", "abduction", "rotation")
LABELS = ("measured_grf", "measured_grf_dynamics")


HIP_ORDERS = {f"{side}_femur": tuple(f"{side}_hip_{axis}" for axis in ORDER) for side in "rl"}
"""Each femur's hinges, flexion first (``workbench.build.hinge_order.with_hinge_order``)."""


def mapped_ranges(ours, rankin, rotation: np.ndarray) -> tuple[dict, float]:
    """Rankin's hip coordinate ranges in our reordered hinges (rad), and the largest
    deviation (rad) of our hinges from an affine function of Rankin's coordinates."""
    ranges, worst = {}, 0.0
    for side, their_side in (("r", "R"), ("l", "L")):
        ours_names = [f"{side}_hip_{axis}" for axis in ORDER]
        columns = [ours.joint(n).qposadr[0] for n in ours_names]
        theirs = [rankin.joint(f"{their_side}_hip_{n}") for n in RANKIN_HIP]
        samples = []
        for fractions in itertools.product(np.linspace(0, 1, 5), repeat=3):
            pose = rankin.qpos0.copy()
            for joint, fraction in zip(theirs, fractions):
                pose[joint.qposadr[0]] = joint.range[0] + fraction * (joint.range[1] - joint.range[0])
            fitted, _ = with_rankin_hip(ours, ours.qpos0.copy(), rankin, pose, rotation, side,
                                        tolerance=1e-15)
            samples.append([*(pose[j.qposadr[0]] for j in theirs), *fitted[columns]])
        samples = np.array(samples)
        design = np.c_[samples[:, :3], np.ones(len(samples))]
        for k, name in enumerate(ours_names):
            fit, *_ = np.linalg.lstsq(design, samples[:, 3 + k], rcond=None)
            worst = max(worst, float(np.abs(design @ fit - samples[:, 3 + k]).max()))
            ranges[name] = (float(samples[:, 3 + k].min()), float(samples[:, 3 + k].max()))
    return ranges, worst


VARIANT = "flexion-first"


def variant_entry(rankin, rotation: np.ndarray) -> tuple[dict, float]:
    """``model.yaml``'s entry for the flexion-first variant (``full`` with the hips reordered
    and Rankin's ranges as their limits, rounded to 1e-4 rad), and the mapping's fit error."""

    reordered = build_model("full", with_hinge_order(load_source(), HIP_ORDERS))
    ranges, worst = mapped_ranges(reordered, rankin, rotation)
    return {"description": "full with each hip's hinges flexion first (y, x, z): Rankin et al. "
                           "2016's hip, his coordinate ranges as limits (ostrich-study "
                           "hip-flexion-first). Its wrapping is repaired only within the "
                           "published limits: 13 hip muscles jump beyond them "
                           "(reports/hip_flexion_first)",
            "model_name": "ostrich", "base": "full",
            "hinge_order": {body: list(order) for body, order in HIP_ORDERS.items()},
            "joint_ranges_rad": {name: [round(low, 4), round(high, 4)]
                                 for name, (low, high) in ranges.items()}}, worst


def add_variant(specs: Path, entry: dict) -> None:
    """Put ``entry`` into ``specs``/model.yaml as the ``VARIANT`` variant (replacing one of that
    name), the rest of the file as it was (it is written as ``ostrich-import`` writes it)."""

    write_variant(specs, VARIANT, entry, "ostrich-study hip-flexion-first --add-variant")


def checked_variant(rankin, rotation: np.ndarray):
    """The committed flexion-first variant, built; a WorkbenchError unless its limits are still
    Rankin's ranges mapped (``variant_entry``)."""

    model = build_model(VARIANT)
    entry, _ = variant_entry(rankin, rotation)
    for name, (low, high) in entry["joint_ranges_rad"].items():
        if not np.allclose(model.joint(name).range, (low, high), atol=1e-6):
            raise WorkbenchError(f"{VARIANT}'s {name} range {model.joint(name).range} is not Rankin's "
                             f"mapped ({low}, {high}): run --add-variant specs")
    return model


SEGMENTS = ("femur", "tibiotarsus", "tarsometatarsus")
"""The leg segments whose frames are Rankin's with the axes renamed (the pes's digits differ)."""
LATERAL_M = 0.1
"""How far beside each leg segment's origin its pinning marker sits (``pinned_markers``)."""


def pinned_markers(placements: pd.DataFrame, markers: pd.DataFrame) -> tuple[pd.DataFrame,
                                                                             pd.DataFrame]:
    """The virtual-marker placements (Rankin's bodies) and our markers table, each with one more
    marker per leg segment, ``LATERAL_M`` lateral of the segment's origin: with the two joint
    centres on the segment, it fixes the segment's turn about its long axis, which joint-centre
    markers alone leave to the IK's priors and fitted offsets. Our leg segments' frames are
    Rankin's with the axes renamed (same origins), so the point is the same in both. The toe
    markers are left out: the two models' toe points differ (by 8 cm), which only fitted offsets
    absorb, and ``pinned_setup`` holds every offset at the table's."""
    placements = placements[~placements.name.str.endswith("_toe")]
    markers = markers[~markers.name.str.endswith("_toe")]
    theirs, ours = [placements], [markers]
    for side, lateral in (("r", -1.0), ("l", 1.0)):
        for segment in SEGMENTS:
            point = np.array([0.0, lateral * LATERAL_M, 0.0])  # ours: y points left
            name, basis = f"{side}_{segment}_lateral", f"{LATERAL_M} m lateral of the {segment}'s origin"
            ours.append(pd.DataFrame([{"name": name, "body": f"{side}_{segment}",
                                       **dict(zip(("pos_x_m", "pos_y_m", "pos_z_m"), point)),
                                       "basis": basis}]))
            theirs.append(pd.DataFrame([{"name": name, "body": f"{side.upper()}_{segment}",
                                         **dict(zip(("pos_x_m", "pos_y_m", "pos_z_m"),
                                                    RENAMED.T @ point)), "basis": basis}]))
    return (pd.concat(theirs, ignore_index=True)[placements.columns],
            pd.concat(ours, ignore_index=True)[markers.columns])


def pinned_setup():
    """The retarget's IK setup with every marker's offset held at the table's (a 10 µm prior):
    the virtual markers are the same points on both models, so nothing is left to fit."""

    setup = retarget_setup()
    return dataclasses.replace(setup, ik=dataclasses.replace(setup.ik, offset_prior_m=1e-5))


def pose_figures(model, clip, rankin, their_qpos, pelvis_to_trunk) -> dict:
    """Medians over the run's frames of each segment's turn from Rankin's pose (deg) and of the
    hip centre's distance (m); the share of frames with each right hip hinge at a limit."""
    frames = min(clip.frames, len(their_qpos))
    table = pd.DataFrame(segment_rows(model, rankin, clip.qpos[:frames], their_qpos[:frames],
                                      pelvis_to_trunk))
    figures = table.drop(columns="frame").median().to_dict()
    for axis in "xyz":
        joint = model.joint(f"r_hip_{axis}")
        angle = clip.qpos[:frames, joint.qposadr[0]]
        figures[f"r_hip_{axis}_at_limit_share"] = float(np.mean(
            (angle <= joint.range[0] + 1e-3) | (angle >= joint.range[1] - 1e-3)))
    return figures


def cyclic_rows(full, flexion_first) -> tuple[list[dict], dict]:
    """The published ``cyclic`` clip, solved as ``ostrich-static-opt`` does by default on
    ``full`` and, converted exactly (``reordered_clip``: the same body poses), on the
    flexion-first variant; a row per model with the reserves' shares (legs' median; each hip
    hinge's) over the interior frames, and the files of its EMG report under cyclic/."""

    clip = load_clip("cyclic")
    results, rows = {}, []
    for label, model, copy in (("full", full, clip),
                               ("flexion_first", flexion_first,
                                reordered_clip(full, flexion_first, clip))):
        result = results[label] = static_optimization(model, copy)
        shares = reserve_shares(model, result, frames=interior_frames(copy.frames))
        shares = shares.set_index("joint").share
        legs = shares[shares.index.str.startswith(("r_", "l_"))]
        rows.append({"model": f"cyclic_{label}", "variant": label,
                     "reserve_share_legs_median": float(np.nanmedian(legs)),
                     **{f"reserve_share_{name}": float(shares[name])
                        for name in sorted(n for n in legs.index if "_hip_" in n)}})
    files, summary = emg_report(results, "cyclic", command=COMMAND)
    return with_jaccard(rows, summary), files


def run_copies(full, flexion_first, placements: pd.DataFrame) -> dict:
    """The copies of the run (module docstring): per name, (model, clip, marker RMSE in m)."""

    pinned_placements, pinned = pinned_markers(placements, load_markers())
    return {"committed": (full, load_clip("rankin2016_run"), np.nan),
            "published_hip": (full, *retargeted_run(placements, full)),
            "flexion_first": (flexion_first, *retargeted_run(placements, flexion_first)),
            "published_hip_pinned": (full, *retargeted_run(pinned_placements, full, pinned,
                                                           pinned_setup())),
            "flexion_first_pinned": (flexion_first, *retargeted_run(
                pinned_placements, flexion_first, pinned, pinned_setup()))}


def run(config: HipFlexionFirstConfig | None = None, progress: Progress = quiet) -> StudyOutput:
    """summary.csv, pose.csv and an EMG report per copy (module docstring)."""
    rankin = rankin_model()
    rotation, _, _ = pelvis_transform()
    their_qpos = load_clip("rankin2016_run", CLIPS).qpos
    placements = load_markers(DATA / "virtual_markers.csv")
    full, flexion_first = build_model("full"), checked_variant(rankin, rotation)
    rows, poses, files = [], [], {}
    for name, (model, clip, rmse) in run_copies(full, flexion_first, placements).items():
        poses.append({"copy": name, "marker_rmse_mm": rmse * 1000,
                      **pose_figures(model, clip, rankin, their_qpos, rotation @ RENAMED)})
        cyclic, _ = cyclic_clip(model, clip, 0, SECTION, repeats=3)
        copy_rows, report = clip_report(name, model, cyclic, SUBJECTS["ostrich"], LABELS, COMMAND)
        rows += [dict(row, model=name) for row in copy_rows]
        files.update(report)
        progress(f"{name}: done")
    cyclic, report = cyclic_rows(full, flexion_first)
    rows += cyclic
    files.update(report)
    summary, pose = pd.DataFrame(rows), pd.DataFrame(poses)
    files.update({"summary.csv": csv_text(summary), "pose.csv": csv_text(pose)})
    text = (pose.T.to_string(float_format=lambda v: f"{v:.3f}") + "\n"
            + summary.iloc[:, :10].to_string(index=False, float_format="%.3f"))
    return StudyOutput(files, text, {"summary": summary, "pose": pose})


def add_to_specs(specs: Path) -> str:
    """Write the flexion-first variant into ``specs``/model.yaml; what was written, in words."""
    entry, worst = variant_entry(rankin_model(), pelvis_transform()[0])
    add_variant(specs, entry)
    return (f"wrote variant {VARIANT} into {Path(specs) / 'model.yaml'} (Rankin's hip mapped to "
            f"{worst:.1e} rad): {entry['joint_ranges_rad']}")

"""The ground forces static optimisation solves from the kinematics, against Rankin et al.'s
(2016) force plates: on Rankin's own model and on our ostrich, walk and run.

For each model (``rankin_static_opt.SUBJECTS``) and gait, ``ostrich-static-opt``'s defaults
solve the ground forces at the feet's contact geoms (Rankin's model: the heel and toe spheres
that ``ostrich-import contact`` placed from the walk's plates, so only its run is independent of
them; our ostrich: its toe bones); the record (``Ostrich_{Walk,Run}_GRF_ground.xml``) is read
at the clip's frames (``measured_ground_loads``). Per foot and frame, over the frames whose
smoothing window lies inside the clip:

* RMS difference of the force's vertical, fore-aft and lateral components (body weights);
* peak vertical force, solved and recorded (BW);
* where both the solution and the record carry more than 20 % of body weight: the horizontal
  distance between the two centres of pressure (median, m);
* stance: the fraction of frames in which the solution's stance (kinematics) and the record's
  (a foot loaded above 5 % of body weight) disagree.

Writes ``ground_forces.csv`` and ``ground_forces.png`` (vertical force per foot over time) into
--out. Run: ostrich-study rankin-ground-forces --out reports/emg_rankin2016 (about 10 s)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from workbench.build import build_model, load_source
from workbench.clips import load_clip
from workbench.figures import png_bytes
from workbench.inverse.foot_contact import ground_frame
from workbench.inverse.smoothing import interior_frames
from workbench.inverse.stage import loads_options
from workbench.inverse.static_optimization import static_optimization
from workbench.opensim.ground_contact import measured_ground_loads
from workbench.studies.output import StudyOutput, csv_text
from workbench.studies.rankin import DATA
from workbench.studies.rankin_static_opt import SUBJECTS


@dataclass
class RankinGroundForcesConfig:
    """No options: the study's models, clips and force plates are fixed (module docstring)."""


GAITS = {"walk": "Ostrich_Walk_GRF_ground.xml", "run": "Ostrich_Run_GRF_ground.xml"}
COP_LOAD = 0.2
"""Load (body weights) above which a centre of pressure is compared (a plate's COP is unreliable
under small loads, ``ground_contact.LOADED_FRACTION``)."""


def compare_gait(model, subject, gait: str):
    """One model's solved ground forces for ``gait`` against the record: the summary row and
    the per-frame vertical forces (BW) for the figure."""

    clip = load_clip(f"rankin2016_{gait}", subject.clips)
    record = measured_ground_loads(DATA / GAITS[gait],
                                   subject.feet, clip.frames, clip.timestep_s, up=subject.up)
    solved = static_optimization(model, clip, feet=subject.feet, **subject.solved)
    weight = model.body_mass.sum() * np.linalg.norm(model.opt.gravity)
    up = ground_frame(model)[0]
    forward = np.array([1.0, 0.0, 0.0])  # both models run along world x
    lateral = np.cross(up, forward)
    inside = interior_frames(clip.frames)
    difference = (solved.contact_forces - record.forces)[inside] / weight
    row = {"gait": gait, "frames": int(inside.sum())}
    for label, axis in (("vertical", up), ("fore_aft", forward), ("lateral", lateral)):
        row[f"{label}_rms_bw"] = float(np.sqrt(np.mean((difference @ axis) ** 2)))
    vertical_solved = solved.contact_forces @ up / weight
    vertical_record = record.forces @ up / weight
    for foot, side in enumerate(("right", "left")):  # the subjects' feet, in this order
        row[f"peak_vertical_solved_bw_{side}"] = float(vertical_solved[inside, foot].max())
        row[f"peak_vertical_record_bw_{side}"] = float(vertical_record[inside, foot].max())
    both = inside[:, None] & (vertical_solved > COP_LOAD) & (vertical_record > COP_LOAD)
    gap = solved.contact_points - record.points
    gap -= (gap @ up)[..., None] * up  # horizontal part
    row["cop_distance_median_m"] = float(np.median(np.linalg.norm(gap, axis=-1)[both])) \
        if both.any() else float("nan")
    row["cop_frames"] = int(both.sum())
    recorded_stance = loads_options(model, record)["stance"]
    row["stance_disagreement"] = float(np.mean(solved.stance[inside] != recorded_stance[inside]))
    return row, (solved.time_s, vertical_solved, vertical_record)


def figure_png(curves: dict) -> bytes:
    """Vertical force per foot over time, solved against recorded, one panel per model and gait."""
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(SUBJECTS), len(GAITS), figsize=(12, 6), squeeze=False)
    for row, name in enumerate(SUBJECTS):
        for column, gait in enumerate(GAITS):
            axis = axes[row, column]
            time, solved, recorded = curves[name, gait]
            for foot, colour in ((0, "C0"), (1, "C3")):
                side = SUBJECTS[name].feet[foot]
                axis.plot(time, recorded[:, foot], color=colour, lw=2, alpha=0.5,
                          label=f"{side}, force plate")
                axis.plot(time, solved[:, foot], color=colour, ls="--", label=f"{side}, solved")
            axis.set_title(f"{name}, {gait}")
            axis.set_ylabel("vertical force (BW)")
            axis.set_xlabel("time (s)")
            axis.legend(fontsize=7)
    figure.tight_layout()
    return png_bytes(figure, dpi=100)


def run(config: RankinGroundForcesConfig | None = None) -> StudyOutput:
    """ground_forces.csv and ground_forces.png (module docstring)."""
    rows, curves = [], {}
    for name, subject in SUBJECTS.items():
        model = build_model("full", load_source(subject.tables, subject.specs))
        for gait in GAITS:
            row, curves[name, gait] = compare_gait(model, subject, gait)
            rows.append({"model": name, **row})
    table = pd.DataFrame(rows)
    return StudyOutput({"ground_forces.csv": csv_text(table), "ground_forces.png": figure_png(curves)},
                       table.to_string(index=False, float_format=lambda v: f"{v:.3f}"),
                       {"ground_forces": table})

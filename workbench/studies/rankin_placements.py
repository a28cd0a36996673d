"""virtual_markers.csv (the committed one: reference_data/rankin2016/): where the paper's marker set sits on
Rankin et al.'s (2016) OpenSim ostrich (joint centres, the toe spheres that ``ostrich-import
contact`` placed on its pes, and the trunk markers where ours sit on our trunk, mapped into
Rankin's pelvis frame by the rigid fit of the two models' shared pelvis attachments), for
``ostrich-mocap virtual-markers``.

Run: ostrich-study rankin-placements --out OUT (virtual_markers.csv; the committed one is
reference_data/rankin2016/virtual_markers.csv)
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from workbench.mocap.virtual_markers import placements_from_osim
from workbench.studies.output import StudyOutput
from workbench.studies.rankin import DATA, MODEL, RENAMED, pelvis_transform

JOINTS = {"r_hip": "R_hip", "r_knee": "knee", "r_ankle": "R_ankle", "r_mtp": "R_mtp",
          "l_hip": "L_hip", "l_knee": "knee_0", "l_ankle": "L_ankle", "l_mtp": "L_mtp"}
"""Our joint-centre markers and the joints of Rankin's model they sit at."""


@dataclass
class RankinPlacementsConfig:
    """No options: the marker set and both models are fixed (module docstring)."""


def toe_points() -> dict:
    """Each toe marker's body and position (m) on Rankin's model: its toe contact sphere."""
    geoms = pd.read_csv(MODEL / "specs" / "geoms.csv").set_index("name")
    return {f"{side.lower()}_toe": (f"{side}_pes", tuple(float(geoms.loc[f"{side}_pes_toe", a])
                                                         for a in ("pos_x_m", "pos_y_m", "pos_z_m")))
            for side in ("R", "L")}


def run(config: RankinPlacementsConfig | None = None) -> StudyOutput:
    """virtual_markers.csv (module docstring)."""
    rotation, shift, residual = pelvis_transform()
    table = placements_from_osim(DATA / "Rankin2016_Ostrich.osim", JOINTS, "pelvis", toe_points(),
                                 trunk_frame=(rotation @ RENAMED, shift))
    summary = (f"pelvis attachments fitted rigidly onto our trunk's within {residual * 1000:.2f} mm"
               f"\n{table.to_string(index=False)}")
    return StudyOutput({"virtual_markers.csv": table.to_csv(index=False, float_format="%.6f")},
                       summary, {"virtual_markers": table})

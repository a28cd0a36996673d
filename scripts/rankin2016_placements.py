"""Write reference_data/rankin2016/virtual_markers.csv: where the paper's marker set sits on
Rankin et al.'s (2016) OpenSim ostrich (joint centres, the toe spheres that ``ostrich-import
contact`` placed on its pes, and the trunk markers where ours sit on our trunk, mapped into
Rankin's pelvis frame by the rigid fit of the two models' shared pelvis attachments), for
``ostrich-mocap virtual-markers``.

Run: python scripts/rankin2016_placements.py --out-file reference_data/rankin2016/virtual_markers.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOINTS = {"r_hip": "R_hip", "r_knee": "knee", "r_ankle": "R_ankle", "r_mtp": "R_mtp",
          "l_hip": "L_hip", "l_knee": "knee_0", "l_ankle": "L_ankle", "l_mtp": "L_mtp"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-file", type=Path, required=True)
    args = parser.parse_args()
    import pandas as pd
    from hip_moment_arms import RENAMED, pelvis_transform

    from workbench.mocap.virtual_markers import placements_from_osim
    from workbench.outputs import refuse_existing, write_files_atomically

    refuse_existing(args.out_file, option="--out-file")
    geoms = pd.read_csv(ROOT / "models" / "rankin2016" / "specs" / "geoms.csv").set_index("name")
    toe = {f"{side.lower()}_toe": (f"{side}_pes", tuple(float(geoms.loc[f"{side}_pes_toe", a])
                                                        for a in ("pos_x_m", "pos_y_m", "pos_z_m")))
           for side in ("R", "L")}
    rotation, shift, residual = pelvis_transform(
        pd.read_csv(ROOT / "muscle_tables" / "path_points.csv"),
        pd.read_csv(ROOT / "models" / "rankin2016" / "tables" / "path_points.csv"))
    print(f"pelvis attachments fitted rigidly onto our trunk's within {residual * 1000:.2f} mm")
    table = placements_from_osim(ROOT / "reference_data" / "rankin2016" / "Rankin2016_Ostrich.osim",
                                 JOINTS, "pelvis", toe, trunk_frame=(rotation @ RENAMED, shift))
    write_files_atomically({args.out_file: table.to_csv(index=False, float_format="%.6f")})
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()

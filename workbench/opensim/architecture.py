"""OpenSim muscle architecture merged into a muscle table through an editable name map
(``ostrich-import architecture``).

The map (CSV: ``opensim_muscle, mujoco_muscle[, note]``) pairs each OpenSim
muscle with the table's muscles it describes; one OpenSim muscle may describe
several (e.g. both legs of a bird whose OpenSim model has one). The merge fills
``optimal_fiber_length_m``, ``tendon_slack_length_m`` and ``pennation_angle_rad``
(m, m, rad, OpenSim's values at optimal fibre length); nothing else changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from workbench.errors import TableError
from workbench.osim_files import load_osim
from workbench.outputs import write_files_atomically
from workbench.tables import format_cell, read_csv

ARCHITECTURE_COLUMNS = ("optimal_fiber_length_m", "tendon_slack_length_m", "pennation_angle_rad")
DEFAULT_MAP = Path(__file__).resolve().parents[2] / "reference_data" / "rankin2016" / "muscle_map.csv"


@dataclass
class ArchitectureMerge:
    """The merged muscle table and what did not map."""

    muscles: pd.DataFrame
    merged: list[str] = field(default_factory=list)
    unmapped_table: list[str] = field(default_factory=list)  # table muscles with no entry
    unused_opensim: list[str] = field(default_factory=list)  # OpenSim muscles no row maps


def read_architecture(osim_path: Path | str) -> pd.DataFrame:
    """One row per OpenSim muscle: ``opensim_muscle`` and the architecture columns."""
    rows, model = [], load_osim(osim_path)  # the model must outlive its muscles
    for muscle in model.getMuscles():
        rows.append({"opensim_muscle": muscle.getName(),
                     "optimal_fiber_length_m": float(muscle.getOptimalFiberLength()),
                     "tendon_slack_length_m": float(muscle.getTendonSlackLength()),
                     "pennation_angle_rad": float(muscle.getPennationAngleAtOptimalFiberLength())})
    return pd.DataFrame(rows)


def read_map(path: Path | str, opensim_names: set[str], table_names: set[str]) -> pd.DataFrame:
    """The name map, checked: every name must exist, each table muscle at most once."""
    frame = read_csv(Path(path))
    for column in ("opensim_muscle", "mujoco_muscle"):
        if column not in frame.columns:
            raise TableError(str(path), f"missing column '{column}'")
    seen: dict[str, int] = {}
    for index, row in frame.iterrows():
        line = index + 2
        if row.opensim_muscle not in opensim_names:
            raise TableError(str(path), f"no OpenSim muscle {row.opensim_muscle!r}", line,
                             "opensim_muscle")
        if row.mujoco_muscle not in table_names:
            raise TableError(str(path), f"no muscle {row.mujoco_muscle!r} in the table", line,
                             "mujoco_muscle")
        if row.mujoco_muscle in seen:
            raise TableError(str(path), f"muscle {row.mujoco_muscle!r} is mapped twice (first on "
                             f"line {seen[row.mujoco_muscle]})", line, "mujoco_muscle")
        seen[row.mujoco_muscle] = line
    return frame


def merge_architecture(muscles: pd.DataFrame, architecture: pd.DataFrame,
                       name_map: pd.DataFrame) -> ArchitectureMerge:
    """``muscles`` (``muscles.csv`` read as text) with the mapped architecture filled in."""
    merged = muscles.copy()
    by_name = architecture.set_index("opensim_muscle")
    for row in name_map.itertuples():
        rows = merged.name == row.mujoco_muscle
        for column in ARCHITECTURE_COLUMNS:  # cells as text: the rest of the file stays as it was
            merged.loc[rows, column] = format_cell(float(by_name.loc[row.opensim_muscle, column]))
    mapped = set(name_map.mujoco_muscle)
    return ArchitectureMerge(
        merged, [n for n in merged.name.unique() if n in mapped],
        [n for n in merged.name.unique() if n not in mapped],
        [n for n in architecture.opensim_muscle if n not in set(name_map.opensim_muscle)])


def import_architecture(osim_path: Path | str, tables: Path | str,
                        map_path: Path | str = DEFAULT_MAP) -> ArchitectureMerge:
    """Fill ``tables/muscles.csv``'s architecture columns from the OpenSim model (in place,
    atomically; the file's other cells, BOM and line ends unchanged)."""
    path = Path(tables) / "muscles.csv"
    muscles = read_csv(path)
    architecture = read_architecture(osim_path)
    name_map = read_map(map_path, set(architecture.opensim_muscle), set(muscles.name))
    result = merge_architecture(muscles, architecture, name_map)
    raw = path.read_bytes()
    bom = b"\xef\xbb\xbf" if raw.startswith(b"\xef\xbb\xbf") else b""
    ending = "\r\n" if b"\r\n" in raw else "\n"
    text = result.muscles.to_csv(index=False, lineterminator=ending)
    write_files_atomically({path: bom + text.encode()})
    return result

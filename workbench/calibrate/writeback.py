"""Write calibrated ranges back into ``muscles.csv``, with a reviewable diff."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from workbench.outputs import write_files_atomically
from workbench.tables import format_cell, read_csv

COLUMNS = {"min_length_m": "lengthrange_lo_m", "max_length_m": "lengthrange_hi_m",
           "range_lo": "range_lo", "range_hi": "range_hi"}


def table_updates(ranges: pd.DataFrame, table: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """The muscles table (text cells) with calibrated values, and one diff line per change."""
    updated = table.copy()
    calibrated = ranges[ranges.status == "ok"].set_index("muscle")
    diff = []
    for position, name in enumerate(updated["name"]):
        if name not in calibrated.index:
            continue
        plausible = bool(calibrated.loc[name].get("range_plausible", True))
        for source, column in COLUMNS.items():
            value = float(calibrated.loc[name, source])
            if math.isnan(value) or (source.startswith("range_") and not plausible):
                continue  # an implausible architecture range is reported, never written
            old, new = updated.iat[position, updated.columns.get_loc(column)], format_cell(value)
            if old == "" or float(old) != value:
                updated.iat[position, updated.columns.get_loc(column)] = new
                diff.append(f"{name}: {column} {old or '(empty)'} -> {new}")
    return updated, diff


def write_back(ranges: pd.DataFrame, muscles_csv: Path | str) -> list[str]:
    """Update ``muscles_csv`` in place (atomically); return the diff lines."""
    path = Path(muscles_csv)
    updated, diff = table_updates(ranges, read_csv(path))
    if diff:
        raw = path.read_bytes()
        bom = b"\xef\xbb\xbf" if raw.startswith(b"\xef\xbb\xbf") else b""
        ending = "\r\n" if b"\r\n" in raw else "\n"
        text = updated.to_csv(index=False, lineterminator=ending)
        write_files_atomically({path: bom + text.encode()})  # the file's own BOM and line ends
    return diff

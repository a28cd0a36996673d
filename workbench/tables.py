"""CSV tables as every stage reads and writes them: text cells, no type guessing, floats in
shortest round-trip form (the typed, schema-checked reading of the model tables is
``workbench.build.tables``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from workbench.errors import TableError

__all__ = ["TableError", "format_cell", "read_csv"]


def read_csv(path: Path) -> pd.DataFrame:
    """Read a table with every cell as text (no silent type guessing)."""
    if not path.is_file():
        raise TableError(str(path), "file not found")
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True,
                           encoding="utf-8-sig")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        reason = " ".join(str(error).split())  # pandas' messages end in a newline
        raise TableError(str(path), f"not a readable CSV table ({reason})") from None


def format_cell(value: Any) -> str:
    """Text for a cell: floats in shortest round-trip form, NaN as empty."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (tuple, list)):
        return " ".join(format_cell(float(v)) for v in value)
    return str(value)

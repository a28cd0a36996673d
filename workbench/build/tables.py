"""Reading, validating and writing the CSV tables.

Every cell is checked once, here, against its :class:`~workbench.build.schema.Column`.
A bad cell raises :class:`TableError` naming the file, the line, the row's name
and the column. Files are written atomically (temporary file, then rename).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable
from typing import Any

import mujoco
import pandas as pd

from workbench.build.schema import Column
from workbench.errors import TableError, WorkbenchError
from workbench.tables import format_cell, read_csv

__all__ = ["TableError", "csv_text", "format_cell", "parse_cell", "read_csv", "to_frame",
           "validate_frame"]


def _is_blank(value: Any) -> bool:
    if isinstance(value, (tuple, list)) or hasattr(value, "tolist"):
        return False
    if value is None:
        return True
    if isinstance(value, float) and math.isnan(value):
        return True
    return isinstance(value, str) and value.strip() == ""


def _finite(text: Any) -> float:
    number = float(text)
    if not math.isfinite(number):
        raise WorkbenchError(f"must be a finite number, got {text!r}")
    return number


def _parse_float(value: Any, kind: str) -> float:
    if _is_blank(value):
        if kind == "float?":
            return math.nan
        raise WorkbenchError("is empty; a number is required")
    try:
        number = _finite(value)
    except (TypeError, ValueError):
        raise WorkbenchError(f"must be a finite number, got {value!r}") from None
    if kind == "nonneg" and number < 0:
        raise WorkbenchError(f"must be >= 0, got {number!r}")
    if kind == "positive" and number <= 0:
        raise WorkbenchError(f"must be > 0, got {number!r}")
    return number


def _parse_vec(value: Any, length: int) -> tuple[float, ...]:
    if isinstance(value, (tuple, list)) or hasattr(value, "tolist"):
        parts = [str(v) for v in list(value)]
    else:
        parts = str(value).split() if not _is_blank(value) else []
    if len(parts) != length:
        raise WorkbenchError(f"must be {length} space-separated numbers, got {value!r}")
    try:
        return tuple(_finite(p) for p in parts)
    except ValueError:
        raise WorkbenchError(f"must be {length} finite numbers, got {value!r}") from None


def _parse_int(value: Any) -> int:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise WorkbenchError(f"must be an integer, got {value!r}") from None
    if not number.is_integer():
        raise WorkbenchError(f"must be an integer, got {value!r}")
    return int(number)


def _parse_enum(value: Any, column: Column) -> str:
    text = str(value).strip().lower()
    if not hasattr(column.enum, column.prefix + text.upper()):
        allowed = sorted(n[len(column.prefix):].lower() for n in dir(column.enum)
                         if n.startswith(column.prefix))
        raise WorkbenchError(f"unknown value {value!r}; one of {', '.join(allowed)}")
    return text


def parse_cell(value: Any, column: Column) -> Any:
    """Parse one cell (a string from a CSV, or a Python value) for ``column``."""
    kind = column.kind
    if kind in ("float", "float?", "nonneg", "positive"):
        return _parse_float(value, kind)
    if kind == "vec":
        return _parse_vec(value, column.length)
    if kind == "int":
        return _parse_int(value)
    if kind == "bool":
        text = str(value).strip().lower()
        if text not in ("true", "false"):
            raise WorkbenchError(f"must be true or false, got {value!r}")
        return text == "true"
    if kind == "enum":
        return _parse_enum(value, column)
    text = "" if _is_blank(value) else str(value).strip()
    if kind == "str" and not text:
        raise WorkbenchError("is empty; a name is required")
    return text


def _finite_values(record: dict, names: list[str]) -> list[float] | None:
    values = [record.get(name) for name in names]
    if any(not isinstance(v, float) or not math.isfinite(v) for v in values):
        return None
    return values


def _pair_problem(record: dict, names: set[str]) -> tuple[str, str] | None:
    for low in (n for n in names if "_lo" in n and n.replace("_lo", "_hi") in names):
        high = low.replace("_lo", "_hi")
        pair = _finite_values(record, [low, high])
        if pair and pair[0] > pair[1]:
            return low, f"{low} = {pair[0]} exceeds {high} = {pair[1]}"
    return None


def _vector_problem(record: dict, names: set[str]) -> tuple[str, str] | None:
    for prefix in ("quat", "inertia_quat"):
        group = [f"{prefix}_{c}" for c in "wxyz"]
        values = _finite_values(record, group) if set(group) <= names else None
        if values is not None and not any(values):
            return group[0], f"{prefix} is the zero quaternion; use 1 0 0 0 for no rotation"
    axis = ["axis_x", "axis_y", "axis_z"]
    values = _finite_values(record, axis) if set(axis) <= names else None
    if values is not None and not any(values):
        return "axis_x", "the joint axis is the zero vector"
    return None


def row_problem(record: dict, names: set[str]) -> tuple[str, str] | None:
    """(column, message) of the first cross-column rule a parsed row breaks, or None:
    lo <= hi pairs, muscle range lo < hi and lmin < 1 < lmax, a muscle length range of
    non-zero width (or both ends 0: MuJoCo computes it), non-zero quaternions and joint axes,
    non-negative masses."""
    problem = _pair_problem(record, names) or _vector_problem(record, names)
    if problem:
        return problem
    mass = record.get("mass_kg")
    if isinstance(mass, float) and math.isfinite(mass) and mass < 0:
        return "mass_kg", f"mass_kg = {mass} is negative"
    if {"lmin", "lmax", "fmax_n"} <= names:  # a muscle
        if record["range_lo"] >= record["range_hi"]:
            return "range_lo", f"muscle range_lo = {record['range_lo']} must be below range_hi"
        if not record["lmin"] < 1 < record["lmax"]:
            return "lmin", (f"lmin = {record['lmin']} and lmax = {record['lmax']} must bracket "
                            "the optimal length 1")
        low, high = record.get("lengthrange_lo_m"), record.get("lengthrange_hi_m")
        if low is not None and low == high != 0:
            return "lengthrange_lo_m", (
                f"lengthrange_lo_m = lengthrange_hi_m = {low}: a range of zero width makes "
                "MuJoCo's compiler search the range by simulation (minutes per model); measure "
                "it with ostrich-calibrate, or leave both 0 to let MuJoCo compute it")
    return None


def _retired_problem(record: dict, columns: list[Column]) -> tuple[str, str] | None:
    """A value this MuJoCo cannot honour: its attribute was removed (see ``Column.retired``)."""
    for column in columns:
        if column.retired_here() and record[column.name] != column.retired:
            return column.name, (
                f"is {record[column.name]!r}, but MuJoCo {mujoco.__version__} has no '{column.attr}' "
                f"on {column.owner.__name__} (removed in MuJoCo 4.1, which always applies what "
                f"{column.retired!r} meant); set {column.retired!r} or use an older MuJoCo")
    return None


def validate_frame(frame: pd.DataFrame, columns: list[Column], source: str) -> list[dict]:
    """Check a table's columns and cells; return its rows as typed dicts."""
    repeated = sorted({str(c) for c in frame.columns if str(c).rpartition(".")[2].isdigit()
                       and str(c).rpartition(".")[0] in frame.columns})
    if repeated:
        original = repeated[0].rpartition(".")[0]
        raise TableError(source, f"the header repeats column {original}", column=original)
    missing = [c.name for c in columns if c.name not in frame.columns]
    if missing:
        raise TableError(source, f"missing column(s) {', '.join(missing)}", column=missing[0])
    records = []
    for position, raw in enumerate(frame.to_dict("records")):
        line = position + 2  # header is line 1
        row_name = str(raw.get("name", raw.get("muscle", "")) or "")
        record = {}
        for column in columns:
            try:
                record[column.name] = parse_cell(raw[column.name], column)
            except ValueError as error:
                raise TableError(source, str(error), line, column.name, row_name) from None
        problem = row_problem(record, {c.name for c in columns}) or _retired_problem(record, columns)
        if problem:
            raise TableError(source, problem[1], line, problem[0], row_name)
        record["_line"] = line
        records.append(record)
    return records


def to_frame(records: Iterable[dict], columns: list[Column]) -> pd.DataFrame:
    """Typed rows as a DataFrame with the schema's column order."""
    names = [c.name for c in columns]
    return pd.DataFrame([{n: r[n] for n in names} for r in records], columns=names)


def csv_text(records: Iterable[dict], columns: list[Column]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([c.name for c in columns])
    for record in records:
        writer.writerow([format_cell(record[c.name]) for c in columns])
    return buffer.getvalue()

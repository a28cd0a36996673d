"""Reading, validating and writing the CSV tables.

Every cell is checked once, here, against its :class:`~workbench.build.schema.Column`.
A bad cell raises :class:`TableError` naming the file, the line, the row's name
and the column. Files are written atomically (temporary file, then rename).
"""

from __future__ import annotations

import csv
import io
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from workbench.build.schema import Column


class TableError(ValueError):
    """A table cell, row or file that cannot build a correct model."""

    def __init__(self, source: str, message: str, line: int | None = None,
                 column: str | None = None, row_name: str | None = None):
        self.source, self.line, self.column, self.row_name = source, line, column, row_name
        where = source
        if line is not None:
            where += f", line {line}"
            if row_name:
                where += f" ({row_name})"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {message}")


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
        raise ValueError(f"must be a finite number, got {text!r}")
    return number


def _parse_float(value: Any, kind: str) -> float:
    if _is_blank(value):
        if kind == "float?":
            return math.nan
        raise ValueError("is empty; a number is required")
    try:
        number = _finite(value)
    except (TypeError, ValueError):
        raise ValueError(f"must be a finite number, got {value!r}") from None
    if kind == "nonneg" and number < 0:
        raise ValueError(f"must be >= 0, got {number!r}")
    if kind == "positive" and number <= 0:
        raise ValueError(f"must be > 0, got {number!r}")
    return number


def _parse_vec(value: Any, length: int) -> tuple[float, ...]:
    if isinstance(value, (tuple, list)) or hasattr(value, "tolist"):
        parts = [str(v) for v in list(value)]
    else:
        parts = str(value).split() if not _is_blank(value) else []
    if len(parts) != length:
        raise ValueError(f"must be {length} space-separated numbers, got {value!r}")
    try:
        return tuple(_finite(p) for p in parts)
    except ValueError:
        raise ValueError(f"must be {length} finite numbers, got {value!r}") from None


def _parse_int(value: Any) -> int:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"must be an integer, got {value!r}") from None
    if not number.is_integer():
        raise ValueError(f"must be an integer, got {value!r}")
    return int(number)


def _parse_enum(value: Any, column: Column) -> str:
    text = str(value).strip().lower()
    if not hasattr(column.enum, column.prefix + text.upper()):
        allowed = sorted(n[len(column.prefix):].lower() for n in dir(column.enum)
                         if n.startswith(column.prefix))
        raise ValueError(f"unknown value {value!r}; one of {', '.join(allowed)}")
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
            raise ValueError(f"must be true or false, got {value!r}")
        return text == "true"
    if kind == "enum":
        return _parse_enum(value, column)
    text = "" if _is_blank(value) else str(value).strip()
    if kind == "str" and not text:
        raise ValueError("is empty; a name is required")
    return text


def validate_frame(frame: pd.DataFrame, columns: list[Column], source: str) -> list[dict]:
    """Check a table's columns and cells; return its rows as typed dicts."""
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
        record["_line"] = line
        records.append(record)
    return records


def read_csv(path: Path) -> pd.DataFrame:
    """Read a table with every cell as text (no silent type guessing)."""
    if not path.is_file():
        raise TableError(str(path), "file not found")
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise TableError(str(path), f"not a readable CSV table ({error})") from None


def format_cell(value: Any) -> str:
    """Text for a cell: floats in shortest round-trip form, NaN as empty."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (tuple, list)):
        return " ".join(format_cell(float(v)) for v in value)
    return str(value)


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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files_atomically(files: dict[Path, bytes | str]) -> None:
    """Write every file, each through a temporary file and a rename.

    All contents are prepared by the caller before this is called, so a
    failure while preparing leaves nothing behind.
    """
    for path, content in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        data = content.encode() if isinstance(content, str) else content
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.chmod(temporary, 0o666 & ~_umask())
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise

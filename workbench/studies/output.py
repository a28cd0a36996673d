"""What a study returns: its files (names relative to the output folder) and a summary."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

Progress = Callable[[str], None]
"""Called with a line on each step of a long study (the CLI prints it on stderr)."""


def quiet(_: str) -> None:
    """A :data:`Progress` that says nothing (the default from Python)."""


@dataclass
class StudyOutput:
    """A study's result: ``files`` maps a name relative to the output folder (``a.csv``,
    ``ostrich/report.html``) to its content; ``tables`` holds the main tables for a notebook;
    ``summary`` is the text the CLI prints; ``elsewhere`` maps files outside the output folder
    that the config named (e.g. new clips) to their content (never written over)."""

    files: dict[str, bytes | str]
    summary: str = ""
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    elsewhere: dict[Path, bytes | str] = field(default_factory=dict)


def csv_text(table: pd.DataFrame, float_format: str = "%.4g") -> str:
    """``table`` as the studies write it: no index, floats to ``float_format``."""
    return table.to_csv(index=False, float_format=float_format)

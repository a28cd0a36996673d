"""The format documentation names every column the schema defines."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.build.source import TABLE_COLUMNS

FORMATS = (Path(__file__).resolve().parents[1] / "docs" / "formats.md").read_text()


@pytest.mark.parametrize("table", sorted(TABLE_COLUMNS))
def test_every_column_is_documented(table):
    assert f"`{table}.csv`" in FORMATS
    undocumented = [c.name for c in TABLE_COLUMNS[table] if f"`{c.name}`" not in FORMATS]
    assert undocumented == []

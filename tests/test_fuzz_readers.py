"""Property-based fuzzing of the file readers (Hypothesis): random damage to a valid file
(truncation, byte flips, a cell made NaN, inf, huge or text, a line dropped) must end in a
one-line ``WorkbenchError`` naming the file, or in data that is whole and of the stated shape —
never another exception. Bounded (examples and no deadline) to keep the suite's time."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.test_mocap_files import _trc_text
from workbench.errors import WorkbenchError
from workbench.mocap.marker_files import read_marker_file

EXAMPLES = os.environ.get("FUZZ_EXAMPLES")  # a longer, random run: FUZZ_EXAMPLES=800
BOUND = settings(max_examples=int(EXAMPLES or 60), deadline=None, derandomize=EXAMPLES is None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture])

POSITIONS = np.arange(6 * 2 * 3, dtype=float).reshape(6, 2, 3) * 10 + 5  # mm


def _csv_text() -> str:
    header = "time_s," + ",".join(f"{m}_{a}_mm" for m in ("r_hip", "r_knee") for a in "xyz")
    rows = [",".join([f"{k * 0.01:.2f}"] + [f"{v:.3f}" for v in POSITIONS[k].ravel()])
            for k in range(len(POSITIONS))]
    return "\n".join([header] + rows) + "\n"


VALID = {"walk.trc": _trc_text(["r_hip", "r_knee"], POSITIONS, 100.0), "walk.csv": _csv_text()}


@st.composite
def damage(draw, text: str) -> bytes:
    data = bytearray(text.encode())
    kind = draw(st.sampled_from(["truncate", "flip", "cell", "drop line"]))
    if kind == "truncate":
        return bytes(data[:draw(st.integers(0, len(data) - 1))])
    if kind == "flip":
        for _ in range(draw(st.integers(1, 8))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        return bytes(data)
    lines = text.split("\n")
    row = draw(st.integers(0, len(lines) - 1))
    if kind == "drop line":
        del lines[row]
    else:
        separator = "\t" if "\t" in lines[row] else ","
        cells = lines[row].split(separator)
        cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(
            ["nan", "inf", "-inf", "1e308", "x", "", "0"]))
        lines[row] = separator.join(cells)
    return "\n".join(lines).encode()


def _check(path, content: bytes) -> None:
    path.write_bytes(content)
    try:
        data = read_marker_file(path)
    except WorkbenchError as error:
        assert str(path) in str(error) and "\n" not in str(error)
        return
    assert data.positions.shape == (data.frames, len(data.names), 3)
    assert np.isfinite(data.rate_hz) and data.rate_hz > 0
    finite = data.positions[~np.isnan(data.positions)]
    assert np.isfinite(finite).all()


@pytest.mark.parametrize("name", sorted(VALID))
def test_damaged_marker_files_are_refused_or_read_whole(name, tmp_path):
    @BOUND
    @given(content=damage(VALID[name]))
    def check(content):
        _check(tmp_path / name, content)

    check()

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


# ---- the other readers: OpenSim motions and force records, excitations, clips, tables, policies,
# C3D. Each gets random damage to a valid file; a refusal must be one WorkbenchError line naming
# the file, and what a reader returns must be finite where the format says numbers.

MOT = ("walk\nversion=1\nnRows=4\nnColumns=3\ninDegrees=yes\nendheader\n"
       "time\thip_flexion\tknee_angle\n"
       "0.00\t10.0\t-20.0\n0.01\t11.0\t-21.0\n0.02\t12.0\t-22.0\n0.03\t13.0\t-23.0\n")


@st.composite
def byte_damage(draw, data: bytes) -> bytes:
    """Binary damage: a truncation, or up to 16 bytes overwritten."""
    data = bytearray(data)
    if draw(st.booleans()):
        return bytes(data[:draw(st.integers(0, len(data) - 1))])
    for _ in range(draw(st.integers(1, 16))):
        data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
    return bytes(data)


def _refused_or_whole(read, path, content: bytes, whole) -> None:
    """``read(path)`` on ``content``: a one-line WorkbenchError naming ``path``, or a result
    ``whole`` accepts."""
    path.write_bytes(content)
    try:
        result = read(path)
    except WorkbenchError as error:
        assert path.name in str(error) and "\n" not in str(error), str(error)
        return
    whole(result)


def _finite_frame(table) -> None:
    values = table.select_dtypes("number").to_numpy(float)
    assert np.isfinite(values).all()


def test_damaged_motions_are_refused_or_read_whole(tmp_path):
    from workbench.osim_files import read_mot

    @BOUND
    @given(content=damage(MOT))
    def check(content):
        _refused_or_whole(read_mot, tmp_path / "walk.mot", content, _finite_frame)

    check()


def _excitations_bytes() -> bytes:
    import io

    buffer = io.BytesIO()
    time = np.arange(5) * 0.025
    np.savez(buffer, time_s=time, excitations=np.full((5, 2), 0.3),
             actuator_names=np.array(["r_gl", "r_fl"]), stance=np.zeros((5, 2), bool))
    return buffer.getvalue()


def test_damaged_excitation_files_are_refused_or_read_whole(tmp_path):
    from workbench.emg.compare import load_excitations

    def whole(arrays):
        assert np.isfinite(arrays["excitations"]).all() and np.isfinite(arrays["time_s"]).all()

    @BOUND
    @given(content=byte_damage(_excitations_bytes()))
    def check(content):
        _refused_or_whole(load_excitations, tmp_path / "so.npz", content, whole)

    check()


def test_damaged_clip_files_are_refused_or_read_whole(tmp_path):
    from workbench.clips import CLIPS_DIR, load_clip

    valid = (CLIPS_DIR / "ostrich" / "rankin2016_run.npz").read_bytes()

    def whole(clip):
        assert np.isfinite(clip.qpos).all() and clip.qpos.shape[0] == clip.frames

    @BOUND
    @given(content=byte_damage(valid))
    def check(content):
        _refused_or_whole(lambda path: load_clip(str(path)), tmp_path / "run.npz", content, whole)

    check()


def test_damaged_muscle_tables_are_refused_or_loaded_whole(tmp_path):
    """A damaged muscles.csv in a copy of the project's tables."""
    import shutil

    from workbench.build import load_source
    from workbench.build.source import DEFAULT_SPECS, DEFAULT_TABLES

    tables = tmp_path / "tables"
    shutil.copytree(DEFAULT_TABLES, tables)
    valid = (DEFAULT_TABLES / "muscles.csv").read_text()
    lines = valid.split("\n")
    short = "\n".join(lines[:6]) + "\n"  # the header and five muscles keep each example quick

    def whole(source):
        muscles = source.tables["muscles"]
        assert len(muscles) > 0 and np.isfinite(muscles.select_dtypes("number").to_numpy(float)).all()

    @BOUND
    @given(content=damage(short))
    def check(content):
        _refused_or_whole(lambda path: load_source(path.parent, DEFAULT_SPECS),
                          tables / "muscles.csv", content, whole)

    check()


def test_damaged_policies_are_refused_or_loaded_finite(tmp_path):
    import torch

    from workbench.control.policy import load_policy

    folder = tmp_path / "policy"
    folder.mkdir()
    valid = open("policies/neck_reach/policy.pt", "rb").read()

    def whole(policy):
        assert all(torch.isfinite(p).all() for p in policy.actor.parameters())

    @settings(max_examples=int(EXAMPLES or 25), deadline=None, derandomize=EXAMPLES is None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(content=byte_damage(valid))
    def check(content):
        _refused_or_whole(lambda path: load_policy(path.parent), folder / "policy.pt", content,
                          whole)

    check()


def _c3d_bytes(tmp_path) -> bytes:
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("r_hip", "r_knee")
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, 2, 6))
    points[:3] = POSITIONS.transpose(2, 1, 0)
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "valid.c3d"))
    return (tmp_path / "valid.c3d").read_bytes()


def test_damaged_c3d_files_are_refused_or_read_whole(tmp_path):
    """Each C3D is parsed in a child process (ezc3d can crash on damaged bytes), about a second
    an example on two busy cores: fewer examples."""
    valid = _c3d_bytes(tmp_path)

    @settings(max_examples=int(EXAMPLES or 20), deadline=None, derandomize=EXAMPLES is None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(content=byte_damage(valid))
    def check(content):
        _check(tmp_path / "walk.c3d", content)

    check()


def test_a_c3d_file_that_crashes_the_reader_is_refused_not_fatal(tmp_path):
    """Byte 1044 of this small C3D set to 161 makes ezc3d 1.x end its process with a
    segmentation fault (found by the fuzzing above); in the child process that is one line
    naming the file, and the marker reader and the EMG reader both say so."""
    import subprocess
    import sys

    from workbench.emg.raw import load_emg_c3d

    data = bytearray(_c3d_bytes(tmp_path))
    data[1044] = 161
    path = tmp_path / "crash.c3d"
    path.write_bytes(bytes(data))
    crashed = subprocess.run([sys.executable, "-c", f"import ezc3d; ezc3d.c3d({str(path)!r})"],
                             capture_output=True)
    for read in (read_marker_file, load_emg_c3d):
        with pytest.raises(WorkbenchError) as refused:
            read(path)
        assert str(path) in str(refused.value) and "\n" not in str(refused.value)
    if crashed.returncode < 0:  # with this ezc3d, the reason is the crash itself
        with pytest.raises(WorkbenchError, match="crashed on it"):
            read_marker_file(path)


def test_a_c3d_file_that_makes_the_reader_allocate_without_end_is_refused(tmp_path):
    """This small C3D cut after 671 bytes makes ezc3d 1.x allocate until the kernel ends it
    (found by the fuzzing above: 45 s and a killed child on a 24 GiB machine); the child's
    address space is capped, so the allocation fails at the cap and the refusal says why."""
    from workbench.c3d_files import MIN_MEMORY_BYTES

    path = tmp_path / "cut.c3d"
    path.write_bytes(_c3d_bytes(tmp_path)[:671])
    with pytest.raises(WorkbenchError) as refused:
        read_marker_file(path)
    assert str(path) in str(refused.value)
    assert f"more than {MIN_MEMORY_BYTES / 2**30:.1f} GiB of memory" in str(refused.value)


def test_damaged_external_loads_files_are_refused_or_read_whole(tmp_path):
    """OpenSim ExternalLoads XML (the force plates' description), its data file beside it."""
    from workbench.opensim.ground_contact import read_external_loads

    valid = open("reference_data/rankin2016/Ostrich_Run_GRF_ground.xml").read()

    def whole(result):
        loads, datafile = result
        assert loads and all(load.body and load.force and load.point for load in loads)
        assert datafile.name

    @BOUND
    @given(content=damage(valid))
    def check(content):
        _refused_or_whole(read_external_loads, tmp_path / "loads.xml", content, whole)

    check()


def test_a_command_on_damaged_input_exits_2_in_one_line_or_writes_a_whole_file(tmp_path, capsys):
    """Through a command (``ostrich-mocap fill`` on a damaged marker CSV): exit 2 with one
    ``error:`` line and no output file, or exit 0 with a whole, finite output."""
    from workbench.mocap.cli import main
    from workbench.mocap.marker_files import read_marker_csv

    @settings(max_examples=int(EXAMPLES or 30), deadline=None, derandomize=EXAMPLES is None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(content=damage(VALID["walk.csv"]))
    def check(content):
        source, out = tmp_path / "walk.csv", tmp_path / "filled.csv"
        source.write_bytes(content)
        out.unlink(missing_ok=True)
        capsys.readouterr()
        code = main(["fill", "--file", str(source), "--fill", "linear", "--out-file", str(out)])
        error = capsys.readouterr().err.strip()
        if code == 2:
            assert error.startswith("error: ") and len(error.splitlines()) == 1, error
            assert not out.exists()
        else:
            assert code == 0, error
            filled = read_marker_csv(out).positions
            assert np.isfinite(filled[~np.isnan(filled)]).all()

    check()


def test_damaged_osim_models_are_refused_or_imported(tmp_path):
    """OpenSim's own parser reads .osim files; damage (truncation, flipped bytes, bad cells)
    ends in one line naming the file, or in an import whose sites are all finite. OpenSim takes
    about a second a model: a few examples."""
    from tests.test_osim_import import _limb
    from workbench.opensim.importer import osim_to_spec

    valid = _limb(tmp_path / "valid.osim", "cylinder").read_text()

    def whole(converted):
        assert all(np.isfinite(site.pos).all() for site in converted.spec.sites)

    @settings(max_examples=int(EXAMPLES or 10), deadline=None, derandomize=EXAMPLES is None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(content=damage(valid))
    def check(content):
        _refused_or_whole(osim_to_spec, tmp_path / "limb.osim", content, whole)

    check()

"""ostrich-import on a model other than the ostrich: degrees, classes, orientations."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import exit_status

from workbench.build import (
    UnsupportedModelError,
    build_model,
    compare_models,
    import_mjcf,
    load_source,
    write_import,
)
from workbench.opensim.cli import import_main

ARM = Path(__file__).parent / "data" / "two_link_arm.xml"


@pytest.fixture()
def arm_dirs(tmp_path):
    imported = import_mjcf({"arm": ARM}, {"upper": "arm"})
    write_import(imported, tmp_path / "tables", tmp_path / "specs")
    return tmp_path / "tables", tmp_path / "specs"


def test_imported_arm_builds_the_same_model(arm_dirs):
    original = mujoco.MjModel.from_xml_path(str(ARM))
    rebuilt = build_model("arm", load_source(*arm_dirs))
    report = compare_models(rebuilt, original, poses=300, seconds=0.5)
    assert report.joint_range_max_diff_rad < 1e-12
    assert report.tendon_length_max_diff_m < 1e-12 and report.moment_arm_max_diff_m < 1e-12
    assert report.qpos_max_diff < 1e-9
    assert np.allclose(rebuilt.body_quat, original.body_quat, atol=1e-12)
    assert np.allclose(rebuilt.cam_quat, original.cam_quat, atol=1e-12)
    assert np.allclose(rebuilt.body_inertia, original.body_inertia, atol=1e-12)


def test_imported_arm_tables_are_in_radians_and_explicit(arm_dirs):
    source = load_source(*arm_dirs)
    joints = source.tables["joints"].set_index("name")
    assert joints.loc["shoulder", "range_lo"] == pytest.approx(np.radians(-90))
    assert joints.loc["shoulder", "springref"] == pytest.approx(np.radians(10))
    assert joints.loc["elbow", "damping"] == 0.5  # from the default class
    muscles = source.tables["muscles"].set_index("name")
    assert muscles.loc["biceps", "tendon"] == "biceps_path"
    assert muscles.loc["biceps", "group"] == "arm"
    assert muscles.loc["triceps", "tau_deact_s"] == 0.06
    assert muscles.loc["biceps", "lmin"] == 0.6


def test_unsupported_element_is_named(tmp_path):
    text = ARM.read_text().replace('<spatial name="triceps">', '<spatial name="triceps" stiffness="5">')
    model = tmp_path / "stiff.xml"
    model.write_text(text)
    with pytest.raises(UnsupportedModelError, match="tendon 'triceps'.*stiffness"):
        import_mjcf({"arm": model})


def test_import_cli_writes_tables(tmp_path, capsys):
    code = import_main(["mjcf", str(ARM), "--name", "arm", "--group", "upper=arm",
                        "--out-tables", str(tmp_path / "t"), "--out-specs", str(tmp_path / "s")])
    assert code == 0
    assert "2 muscles" in capsys.readouterr().out
    assert (tmp_path / "t" / "path_points.csv").read_text().count("\n") == 5


def test_import_cli_missing_file(tmp_path, capsys):
    assert import_main(["mjcf", str(tmp_path / "nothing.xml"), "--out-tables", str(tmp_path / "t"),
                        "--out-specs", str(tmp_path / "s")]) == 2
    assert "no such model file" in capsys.readouterr().err


def test_import_must_be_told_where_to_write_and_keeps_existing_tables(tmp_path, capsys):
    assert exit_status(import_main, ["mjcf", str(ARM)]) == 2
    assert "required: --out-tables, --out-specs" in capsys.readouterr().err
    target = ["--out-tables", str(tmp_path / "t"), "--out-specs", str(tmp_path / "s")]
    assert import_main(["mjcf", str(ARM), "--name", "arm", *target]) == 0
    before = (tmp_path / "t" / "muscles.csv").read_bytes()
    assert import_main(["mjcf", str(ARM), "--name", "arm", *target]) == 2
    assert "already holds tables; add --force" in capsys.readouterr().err
    assert import_main(["mjcf", str(ARM), "--name", "arm", *target, "--force"]) == 0
    assert (tmp_path / "t" / "muscles.csv").read_bytes() == before

"""Bad tables never build a wrong model: one clear error, exit code 2, no output."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from conftest import exit_status

from workbench.build.cli import build_main


def _edit(path: Path, change) -> None:
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    frame = change(frame)
    frame.to_csv(path, index=False)


def _set(row: int, column: str, value: str):
    def change(frame):
        frame.loc[row, column] = value
        return frame
    return change


def _keep_one_point(frame):
    drop = frame.index[(frame["muscle"] == "r_ic") & (frame["point"] != "1")]
    return frame.drop(index=drop)


def _repeat_column(name):
    def change(frame):
        frame.insert(len(frame.columns), f"{name}.1", frame[name])
        return frame
    return change


def _zero_quaternion(frame):
    frame.loc[0, ["quat_w", "quat_x", "quat_y", "quat_z"]] = "0.0"
    return frame


def _zero_axis(frame):
    frame.loc[10, ["axis_x", "axis_y", "axis_z"]] = "0.0"
    return frame


def _lengthrange_zero_width(frame):
    frame.loc[0, ["lengthrange_lo_m", "lengthrange_hi_m"]] = ["0.4", "0.4"]
    return frame


def _lengthrange_reversed(frame):
    frame.loc[0, ["lengthrange_lo_m", "lengthrange_hi_m"]] = ["0.9", "0.5"]
    return frame


CASES = {
    "missing column": ("muscle_tables/muscles.csv", lambda f: f.drop(columns=["fmax_n"]),
                       ["muscles.csv", "column 'fmax_n'", "missing"]),
    "unknown body": ("muscle_tables/path_points.csv", _set(1, "body", "r_femurx"),
                     ["path_points.csv", "line 3", "column 'body'", "unknown body 'r_femurx'"]),
    "duplicate muscle": ("muscle_tables/muscles.csv", _set(1, "name", "r_ic"),
                         ["muscles.csv", "line 3", "column 'name'", "duplicate name 'r_ic'"]),
    "non-numeric": ("muscle_tables/muscles.csv", _set(4, "fmax_n", "strong"),
                    ["muscles.csv", "line 6 (r_fmtim)", "column 'fmax_n'", "'strong'"]),
    "nan": ("muscle_tables/muscles.csv", _set(4, "lmin", "nan"),
            ["muscles.csv", "line 6 (r_fmtim)", "column 'lmin'", "finite"]),
    "negative force": ("muscle_tables/muscles.csv", _set(0, "fmax_n", "-100"),
                       ["muscles.csv", "line 2 (r_ic)", "column 'fmax_n'", "> 0"]),
    "one-point path": ("muscle_tables/path_points.csv", _keep_one_point,
                       ["muscles.csv", "line 2 (r_ic)", "1 point(s)"]),
    "missing wrap geom": ("muscle_tables/wrapping.csv", _set(0, "geom", "no_such_cylinder"),
                          ["wrapping.csv", "line 2 (r_ic)", "column 'geom'", "unknown geom"]),
    "wrap around a mesh": ("muscle_tables/wrapping.csv", _set(0, "geom", "r_femur"),
                           ["wrapping.csv", "line 2", "cylinders and spheres"]),
    "unknown joint body": ("specs/joints.csv", _set(10, "body", "wing"),
                           ["joints.csv", "line 12", "column 'body'", "unknown body 'wing'"]),
    "bad variant": ("specs/geoms.csv", _set(0, "variants", "full tail"),
                    ["geoms.csv", "line 2 (floor)", "unknown variant 'tail'"]),
    "repeated header column": ("muscle_tables/muscles.csv", _repeat_column("fmax_n"),
                               ["muscles.csv", "column 'fmax_n'", "repeats column fmax_n"]),
    "zero quaternion": ("specs/bodies.csv", _zero_quaternion,
                        ["bodies.csv", "line 2 (ostrich)", "column 'quat_w'", "zero quaternion"]),
    "joint range reversed": ("specs/joints.csv", _set(10, "range_lo", "2.0"),
                             ["joints.csv", "line 12", "column 'range_lo'", "exceeds range_hi"]),
    "zero joint axis": ("specs/joints.csv", _zero_axis,
                        ["joints.csv", "line 12", "column 'axis_x'", "zero vector"]),
    "negative body mass": ("specs/bodies.csv", _set(0, "mass_kg", "-1"),
                           ["bodies.csv", "line 2 (ostrich)", "column 'mass_kg'", "negative"]),
    "muscle range reversed": ("muscle_tables/muscles.csv", _set(0, "range_lo", "1.7"),
                              ["muscles.csv", "line 2 (r_ic)", "column 'range_lo'"]),
    "lmin above one": ("muscle_tables/muscles.csv", _set(0, "lmin", "1.2"),
                       ["muscles.csv", "line 2 (r_ic)", "column 'lmin'", "bracket"]),
    "length range of zero width": ("muscle_tables/muscles.csv", _lengthrange_zero_width,
                                   ["muscles.csv", "line 2 (r_ic)", "column 'lengthrange_lo_m'",
                                    "ostrich-calibrate"]),
    "length range reversed": ("muscle_tables/muscles.csv", _lengthrange_reversed,
                              ["muscles.csv", "line 2 (r_ic)", "column 'lengthrange_lo_m'"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_table_fails_clearly_and_writes_nothing(case, table_copy, capsys):
    relative, change, expected = CASES[case]
    _edit(table_copy / relative, change)
    out, picture = table_copy / "out", table_copy / "picture.png"
    code = build_main(["--tables", str(table_copy / "muscle_tables"), "--specs",
                       str(table_copy / "specs"), "--out", str(out), "--render", str(picture)])
    message = capsys.readouterr().err.strip()
    assert code == 2
    assert message.startswith("error: ") and len(message.splitlines()) == 1
    for fragment in expected:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    assert not out.exists() and not picture.exists()


def test_unchanged_copy_builds(table_copy, capsys):
    code = build_main(["--tables", str(table_copy / "muscle_tables"), "--specs",
                       str(table_copy / "specs"), "--variant", "neck"])
    assert code == 0
    assert "built neck: 23 bodies, 36 joints, 52 actuators" in capsys.readouterr().out


def test_missing_table_file_is_named(table_copy, capsys):
    (table_copy / "muscle_tables" / "wrapping.csv").unlink()
    assert build_main(["--tables", str(table_copy / "muscle_tables"),
                       "--specs", str(table_copy / "specs")]) == 2
    assert "wrapping.csv: file not found" in capsys.readouterr().err


def test_model_yaml_that_is_not_a_mapping_is_named(table_copy, capsys):
    (table_copy / "specs" / "model.yaml").write_text("- just\n- a list\n")
    assert build_main(["--tables", str(table_copy / "muscle_tables"),
                       "--specs", str(table_copy / "specs")]) == 2
    assert "model.yaml: must hold a mapping of settings at its top level" in capsys.readouterr().err


def test_a_failing_render_leaves_neither_model_nor_picture(tmp_path, refused):
    out, picture = tmp_path / "out", tmp_path / "picture.png"
    refused(exit_status(build_main, ["--variant", "neck", "--out", str(out), "--render", str(picture),
                        "--camera", "no_such_camera"]), "no camera 'no_such_camera'")
    assert not out.exists() and not picture.exists()


def test_a_new_build_replaces_the_old_folder_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert build_main(["--variant", "full", "--out", str(out)]) == 0
    meshes = len(list((out / "meshes").iterdir()))
    assert build_main(["--variant", "legs-torque", "--out", str(out)]) == 0
    # the legs-only model uses fewer meshes: none of the full model's stays behind
    assert len(list((out / "meshes").iterdir())) < meshes


def test_a_geom_solmix_follows_what_this_mujoco_has(table_copy, capsys):
    """MuJoCo 4.1 removed the per-geom solmix (it always averages equally, as solmix 1 did):
    there a value other than 1 is refused, naming the cell; before 4.1 it reaches the model."""
    import mujoco

    _edit(table_copy / "specs" / "geoms.csv", _set(0, "solmix", "0.5"))
    argv = ["--tables", str(table_copy / "muscle_tables"), "--specs", str(table_copy / "specs"),
            "--variant", "neck", "--out", str(table_copy / "out")]
    code = build_main(argv)
    message = capsys.readouterr().err
    if hasattr(mujoco.MjsGeom, "solmix"):
        assert code == 0
        model = mujoco.MjModel.from_xml_path(str(next((table_copy / "out").glob("*.xml"))))
        assert model.geom_solmix[0] == 0.5
    else:
        assert code == 2 and not (table_copy / "out").exists()
        for fragment in ("geoms.csv", "line 2 (floor)", "column 'solmix'", "removed in MuJoCo 4.1"):
            assert fragment in message


def test_a_variant_is_any_name_the_tables_define(table_copy, capsys, refused, models):
    """``--variant`` takes the names of the tables' model.yaml, not a fixed list: with the
    published variant renamed (as ``ostrich-repair-paths --repair full=NAME`` may name it) the
    new name builds the same model in every command, and the old one is refused naming the
    known ones."""
    import re

    import mujoco
    import numpy as np

    from workbench.build import build_model, load_source
    from workbench.inverse.cli import static_opt_main

    token = re.compile(r"(?<![\w-])published(?![\w-])")
    for path in list((table_copy / "muscle_tables").glob("*.csv")) + [
            *(table_copy / "specs").glob("*.csv"), table_copy / "specs" / "model.yaml"]:
        path.write_text(token.sub("before-repair", path.read_text()))
    where = ["--tables", str(table_copy / "muscle_tables"), "--specs", str(table_copy / "specs")]
    assert build_main([*where, "--variant", "before-repair"]) == 0
    assert "built before-repair: 31 bodies, 56 joints, 120 actuators" in capsys.readouterr().out
    renamed = build_model("before-repair", load_source(table_copy / "muscle_tables",
                                                       table_copy / "specs"))
    lengths = []
    for model in (renamed, models["published"]):
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        lengths.append(data.ten_length.copy())
    assert np.array_equal(*lengths)
    refused(exit_status(build_main, [*where, "--variant", "published"]), "unknown variant 'published'",
            "before-repair")
    refused(exit_status(static_opt_main, [*where, "--variant", "published"]), "before-repair")


def test_a_source_edited_in_place_after_a_build_is_checked_again(source):
    """A notebook edits a loaded source's table in place after building from it: the next
    check validates the edited cells (the check's cache goes by content, not by the table
    object), and each check's rows are its own (the builder adds keys to them)."""
    from workbench.build.source import check
    from workbench.errors import TableError

    edited = source.copy()
    first = check(edited)
    first.rows["muscles"][0]["_note"] = "added by the caller"
    assert "_note" not in check(edited).rows["muscles"][0]
    column = next(c for c in edited.tables["muscles"].columns if c.endswith("_n"))
    edited.tables["muscles"].loc[0, column] = -5.0
    with pytest.raises(TableError, match=column):
        check(edited)
    edited.tables["muscles"].loc[0, column] = source.tables["muscles"].loc[0, column]
    assert check(edited).rows["muscles"][0][column] == first.rows["muscles"][0][column]

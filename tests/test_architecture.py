"""OpenSim architecture merged into the muscle table through the name map."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import pandas as pd
import pytest
from conftest import exit_status

from workbench.build.inertia_report import RANKIN_OSIM
from workbench.opensim.architecture import DEFAULT_MAP
from workbench.opensim.cli import import_main


def _written():
    values = {}
    for muscle in ElementTree.parse(RANKIN_OSIM).iter("Millard2012EquilibriumMuscle"):
        if muscle.get("name") != "default":  # <defaults> holds a template
            values[muscle.get("name")] = (float(muscle.find("optimal_fiber_length").text),
                                          float(muscle.find("tendon_slack_length").text),
                                          float(muscle.find("pennation_angle_at_optimal").text))
    return values


def test_both_legs_get_the_opensim_architecture_and_nothing_else_changes(table_copy, capsys):
    path = table_copy / "muscle_tables" / "muscles.csv"
    blank = pd.read_csv(path, dtype=str, keep_default_na=False)
    architecture = ["optimal_fiber_length_m", "tendon_slack_length_m", "pennation_angle_rad"]
    blank[architecture] = ""
    blank.to_csv(path, index=False)
    before = pd.read_csv(path, dtype=str, keep_default_na=False)
    assert import_main(["architecture", str(RANKIN_OSIM), "--tables",
                        str(table_copy / "muscle_tables")]) == 0
    assert "architecture of 68 muscles" in capsys.readouterr().out
    after = pd.read_csv(path, dtype=str, keep_default_na=False)
    others = [c for c in after.columns if c not in architecture]
    assert after[others].equals(before[others])
    written = _written()
    rows = after.set_index("name")
    for opensim_name, values in written.items():
        for side in "rl":
            mine = rows.loc[f"{side}_{opensim_name[2:].lower()}", architecture].astype(float)
            assert tuple(mine) == pytest.approx(values)
    assert (rows.loc["longus_colli_dorsali", architecture] == "").all()  # neck: not mapped


def test_a_bad_map_is_refused_naming_row_and_column(table_copy, tmp_path, refused):
    path = table_copy / "muscle_tables" / "muscles.csv"
    before = path.read_bytes()
    bad = pd.read_csv(DEFAULT_MAP)
    bad.loc[3, "mujoco_muscle"] = "r_wing"
    bad.to_csv(tmp_path / "map.csv", index=False)
    refused(exit_status(import_main, ["architecture", str(RANKIN_OSIM), "--tables",
                         str(table_copy / "muscle_tables"), "--map", str(tmp_path / "map.csv")]),
            "map.csv, line 5", "column 'mujoco_muscle'", "no muscle 'r_wing'")
    assert path.read_bytes() == before
    refused(exit_status(import_main, ["architecture", str(RANKIN_OSIM)]), "required: --tables")

"""Import -> build -> import is lossless, and a written model equals the built one."""

from __future__ import annotations

import math
import shutil

import mujoco
import numpy as np
import pytest
from conftest import GROUPS

from workbench.build import compare_models, write_model
from workbench.build.importer import import_specs
from workbench.build.source import check


def _same(a: dict, b: dict) -> bool:
    if set(a) != set(b):
        return False
    return all(a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
               for k in a)


def test_import_of_built_specs_gives_the_committed_tables_back(source):
    from workbench.build import build_spec

    specs = {v: (build_spec(v, source), source.mesh_dir) for v in source.table_variants}
    imported = import_specs(specs, GROUPS)
    committed = check(source)
    # Table-only data that no MuJoCo model carries: the envelope parameters of --inertia
    # computed, and the OpenSim architecture (it sets ranges through the calibrator).
    assert imported.rows["inertia"] == []
    table_only = {"optimal_fiber_length_m", "tendon_slack_length_m", "pennation_angle_rad"}
    for table, rows in committed.rows.items():
        if table == "inertia":
            continue
        plain = [{k: (math.nan if k in table_only else v) for k, v in r.items()
                  if not k.startswith("_")} for r in rows]
        assert len(imported.rows[table]) == len(plain), table
        different = [i for i, (a, b) in enumerate(zip(plain, imported.rows[table])) if not _same(a, b)]
        assert different == [], f"{table}: rows {different[:5]} changed in the round trip"
    # a variant model.yaml derives from another (flexion-first) is settings, not a built model's
    tabled = {name: source.settings["variants"][name] for name in source.table_variants}
    assert imported.settings == dict(source.settings, variants=tabled)


@pytest.mark.parametrize("variant", ["full", "neck", "legs-torque"])
def test_written_model_loads_alone_and_equals_the_built_one(variant, built_specs, models, tmp_path):
    xml = write_model(built_specs[variant], tmp_path / "first")
    shutil.move(str(tmp_path / "first"), str(tmp_path / "elsewhere"))
    assert not (tmp_path / "first").exists()  # nothing can be read from the old place
    loaded = mujoco.MjModel.from_xml_path(str(tmp_path / "elsewhere" / xml.name))
    assert loaded.nmesh == models[variant].nmesh
    report = compare_models(loaded, models[variant], poses=50, seconds=0.25)
    assert report.body_mass_max_diff_kg == 0.0
    assert report.tendon_length_max_diff_m < 1e-12
    assert report.qpos_max_diff < 1e-9
    assert np.allclose(loaded.body_inertia, models[variant].body_inertia, rtol=0, atol=1e-15)

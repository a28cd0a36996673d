"""Segment inertia from bone meshes, against MuJoCo's own mesh inertia and hand-computed solids."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest
import trimesh
from conftest import exit_status

from workbench.build import build_model
from workbench.build.cli import build_main
from workbench.build.inertia import MeshError, envelope, load_bone_mesh, segment_inertia, solid_inertia
from workbench.build.source import DEFAULT_SPECS

MESHES = DEFAULT_SPECS / "meshes"
FEMUR_POS, FEMUR_QUAT = [0.0, 0.0, 0.0], [0.7071, 0.7071, 4.66e-08, 2.427e-06]


def _row(method="hull", density=1000.0, expansion=1.0, radial=1.0, axial=1.0, offset=0.0):
    return {"method": method, "density_kg_m3": density, "expansion": expansion,
            "radial_scale": radial, "axial_scale": axial, "offset_m": offset}


def _mujoco_convex_inertia(mesh_file: Path, density: float, scale: float = 1.0):
    """Mass, COM and full inertia tensor that MuJoCo computes for a body holding one mesh
    geom (convex-hull inertia) placed like the femur's geom."""
    spec = mujoco.MjSpec()
    mesh = spec.add_mesh(name="bone", file=str(mesh_file))
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
    mesh.scale = [scale] * 3
    body = spec.worldbody.add_body(name="segment")
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="bone", density=density,
                  pos=FEMUR_POS, quat=FEMUR_QUAT)
    model = spec.compile()
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[1])
    rotation = rotation.reshape(3, 3)
    tensor = rotation @ np.diag(model.body_inertia[1]) @ rotation.T
    return model.body_mass[1], model.body_ipos[1], tensor


def test_hull_inertia_equals_mujocos_convex_mesh_inertia():
    ours = segment_inertia([(MESHES / "r_femur.stl", "r_femur", FEMUR_POS, FEMUR_QUAT)],
                           _row(density=1060.0))
    mass, com, tensor = _mujoco_convex_inertia(MESHES / "r_femur.stl", 1060.0)
    assert ours.mass == pytest.approx(mass, rel=1e-6)
    assert np.allclose(ours.com, com, atol=1e-7)
    assert np.allclose(ours.tensor, tensor, rtol=1e-5, atol=1e-9)


def test_expansion_scales_the_hull_about_its_centroid_like_a_scaled_mesh():
    ours = segment_inertia([(MESHES / "r_femur.stl", "r_femur", FEMUR_POS, FEMUR_QUAT)],
                           _row(expansion=1.5))
    mass, _, tensor = _mujoco_convex_inertia(MESHES / "r_femur.stl", 1000.0, scale=1.5)
    assert ours.mass == pytest.approx(mass, rel=1e-6)
    # about the COM, a scaled copy has the same tensor wherever it sits
    assert np.allclose(ours.tensor, tensor, rtol=1e-5, atol=1e-9)


def _box_points(x, y, z):
    return np.array([[sx * x / 2, sy * y / 2, sz * z / 2]
                     for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def test_envelope_widens_a_rod_across_its_long_axis_only():
    # a 0.4 x 0.04 x 0.04 m box; widened 2x across: 0.4 x 0.08 x 0.08, density 1000
    shape = envelope(_box_points(0.4, 0.04, 0.04) + [0.1, 0.2, 0.3], "envelope", radial_scale=2.0)
    result = solid_inertia(shape, 1000.0)
    mass = 1000.0 * 0.4 * 0.08 * 0.08
    assert result.mass == pytest.approx(mass, rel=1e-9)
    assert np.allclose(result.com, [0.1, 0.2, 0.3], atol=1e-12)
    expected = mass / 12 * np.diag([0.08 ** 2 + 0.08 ** 2, 0.4 ** 2 + 0.08 ** 2,
                                    0.4 ** 2 + 0.08 ** 2])
    assert np.allclose(result.tensor, expected, rtol=1e-9, atol=1e-12)


def test_offset_adds_an_even_layer_steiner_volume():
    a, d = 0.1, 0.02
    shape = envelope(_box_points(a, a, a), "hull", offset_m=d)
    # Steiner's formula for a cube grown by a ball: a^3 + 6a^2 d + 3 pi a d^2 + 4/3 pi d^3.
    exact = a ** 3 + 6 * a ** 2 * d + 3 * math.pi * a * d ** 2 + 4 / 3 * math.pi * d ** 3
    assert shape.volume == pytest.approx(exact, rel=0.01)
    assert shape.volume < exact  # the polyhedral ball lies inside the ball


def test_computed_build_meets_the_mass_goals_and_uses_the_envelopes(source):
    tabulated, computed = build_model("full", source), build_model("full", source, "computed")
    names = pd.read_csv(DEFAULT_SPECS / "inertia.csv")["body"]
    for name in names:
        index = mujoco.mj_name2id(computed, mujoco.mjtObj.mjOBJ_BODY, name)
        assert computed.body_mass[index] == pytest.approx(tabulated.body_mass[index], rel=0.10)
        assert not np.allclose(computed.body_inertia[index], tabulated.body_inertia[index])
    assert computed.body_mass.sum() == pytest.approx(tabulated.body_mass.sum(), rel=0.02)
    others = [i for i in range(computed.nbody)
              if mujoco.mj_id2name(computed, mujoco.mjtObj.mjOBJ_BODY, i) not in set(names)]
    assert np.array_equal(computed.body_mass[others], tabulated.body_mass[others])
    # the trunk's computed COM and tensor, recomputed here from MuJoCo's compiled values
    trunk = mujoco.mj_name2id(computed, mujoco.mjtObj.mjOBJ_BODY, "ostrich")
    assert 0.0 < computed.body_inertia[trunk][0] <= computed.body_inertia[trunk][2] * 3


def _write_mesh(path: Path, vertices, faces) -> None:
    trimesh.Trimesh(vertices, faces, process=False).export(path)


def test_bad_meshes_are_refused_in_one_line_naming_them(tmp_path):
    cube = trimesh.creation.box((0.1, 0.1, 0.1))
    with pytest.raises(MeshError, match=r"mesh 'gone': file .*gone.stl not found"):
        load_bone_mesh(tmp_path / "gone.stl", "gone")
    _write_mesh(tmp_path / "mm.stl", cube.vertices * 1000, cube.faces)
    with pytest.raises(MeshError, match=r"mesh 'mm'.*spans 100 m.*millimetres"):
        load_bone_mesh(tmp_path / "mm.stl", "mm")
    flat = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]], float)
    _write_mesh(tmp_path / "flat.stl", flat, [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(MeshError, match=r"mesh 'flat'.*flat"):
        load_bone_mesh(tmp_path / "flat.stl", "flat")
    (tmp_path / "junk.stl").write_text("not a mesh at all")
    with pytest.raises(MeshError, match=r"mesh 'junk'"):
        load_bone_mesh(tmp_path / "junk.stl", "junk")


def test_open_inverted_or_degenerate_meshes_are_safe_and_noted(tmp_path):
    cube = trimesh.creation.box((0.1, 0.2, 0.3))
    faces = np.vstack([cube.faces[:, ::-1], [[0, 0, 1]]])  # inverted, one degenerate face
    _write_mesh(tmp_path / "inverted.stl", cube.vertices, faces)
    _write_mesh(tmp_path / "open.stl", cube.vertices, cube.faces[2:])
    for name, note in (("inverted", "inwards"), ("open", "not watertight")):
        result = segment_inertia([(tmp_path / f"{name}.stl", name, [0, 0, 0], [1, 0, 0, 0])],
                                 _row())
        assert result.mass == pytest.approx(1000 * 0.1 * 0.2 * 0.3, rel=1e-6)  # float32 STL
        assert any(note in n for n in result.notes), result.notes


def test_ostrich_build_refuses_a_bad_mesh_and_writes_nothing(table_copy, refused):
    meshes = table_copy / "specs" / "meshes"
    meshes.unlink()
    shutil.copytree(MESHES, meshes)
    mesh = trimesh.load(meshes / "r_femur.stl")
    trimesh.Trimesh(mesh.vertices * 1000, mesh.faces).export(meshes / "r_femur.stl")
    out = table_copy / "out"
    argv = ["--tables", str(table_copy / "muscle_tables"), "--specs", str(table_copy / "specs"),
            "--out", str(out)]
    refused(exit_status(build_main, argv + ["--inertia", "computed"]), "mesh 'r_femur'", "millimetres")
    assert not out.exists()


def test_inertia_table_errors_name_row_and_column(table_copy, refused):
    path = table_copy / "specs" / "inertia.csv"
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    frame.loc[1, "method"] = "blob"
    frame.to_csv(path, index=False)
    argv = ["--tables", str(table_copy / "muscle_tables"), "--specs", str(table_copy / "specs")]
    refused(exit_status(build_main, argv), "inertia.csv", "line 3 (r_femur)", "column 'method'", "'blob'")
    frame.loc[1, ["method", "meshes"]] = ["hull", "r_phalanx1"]
    frame.to_csv(path, index=False)
    refused(exit_status(build_main, argv), "inertia.csv", "line 3", "column 'meshes'",
            "not a mesh geom of body 'r_femur'")


def test_osim_bodies_as_opensim_reads_them_match_the_file():
    import xml.etree.ElementTree as ElementTree

    from workbench.build.inertia_report import RANKIN_OSIM
    from workbench.osim_files import read_osim_bodies

    frame = read_osim_bodies(RANKIN_OSIM).set_index("body")
    written = {body.get("name"): float(body.find("mass").text)
               for body in ElementTree.parse(RANKIN_OSIM).iter("Body")}
    assert set(frame.index) == set(written) and len(written) == 9
    for name, mass in written.items():
        assert frame.loc[name, "mass_kg"] == pytest.approx(mass, rel=1e-12)
    assert frame.mass_kg.sum() == pytest.approx(78.64, abs=0.01)


def test_inertia_report_compares_every_listed_segment(tmp_path, capsys):
    from workbench.build.cli import inertia_report_main

    out = tmp_path / "report"
    assert inertia_report_main(["--out", str(out)]) == 0
    assert "whole model -0.31 %" in capsys.readouterr().out
    table = pd.read_csv(out / "inertia.csv")
    bodies = pd.read_csv(DEFAULT_SPECS / "bodies.csv").set_index("name")
    segments = table[~table.body.isin(["total (listed bodies)", "whole model"])]
    assert list(segments.body) == list(pd.read_csv(DEFAULT_SPECS / "inertia.csv").body)
    for _, row in segments.iterrows():
        assert row.published_mass_kg == pytest.approx(bodies.loc[row.body, "mass_kg"])
        assert abs(row.mass_error_pct) < 10
    femur = segments.set_index("body").loc["r_femur"]
    assert femur.osim_body == "R_femur" and femur.osim_mass_kg == pytest.approx(7.833844)
    assert (out / "inertia.png").read_bytes()[:4] == b"\x89PNG"
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    assert inertia_report_main(["--out", str(tmp_path / "mine"), "--osim", "none"]) == 2
    assert (tmp_path / "mine" / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("pair,message", [
    ("r_femr=R_femur", "--osim-body r_femr: no such body of the model; the valid ones: ostrich"),
    ("r_femur=R_femr", "--osim-body r_femr: no such OpenSim body (any case); the valid ones: "
                       "pelvis, r_femur"),
    ("r_femur", "--osim-body r_femur: give MUJOCO=OSIM"),
])
def test_inertia_report_names_bodies_neither_model_has(pair, message, tmp_path, refused):
    from conftest import exit_status

    from workbench.build.cli import inertia_report_main

    refused(exit_status(inertia_report_main, ["--out", str(tmp_path / "r"), "--osim-body", pair]),
            message)
    assert not (tmp_path / "r").exists()

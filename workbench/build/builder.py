"""Tables and specs to a MuJoCo model, through ``mujoco.MjSpec``.

Only the tables are read: each variant keeps the rows whose ``variants`` cell
names it. Muscles always get the control range [0, 1], which is the range
MuJoCo's muscle dynamics uses (the published model's ``-1 1`` wastes half of
it); tasks map policy actions onto it.
"""

from __future__ import annotations

import math

import mujoco

from workbench.build.hinge_order import derived_variant
from workbench.build.inertia import segment_inertia
from workbench.build.schema import SPEC_TABLES
from workbench.build.settings import apply_fields, apply_settings
from workbench.build.source import CheckedSource, ModelSource, check, load_source
from workbench.build.spec_rows import apply_row
from workbench.errors import TableError, WorkbenchError

MUSCLE_CTRLRANGE = (0.0, 1.0)


INERTIA_SOURCES = ("tabulated", "computed")


class _Builder:
    def __init__(self, checked: CheckedSource, variant: str, inertia: str = "tabulated"):
        if inertia not in INERTIA_SOURCES:
            raise WorkbenchError(f"unknown inertia source {inertia!r}; known: "
                                 f"{', '.join(INERTIA_SOURCES)}")
        self.inertia, self.notes = inertia, []
        if variant not in checked.settings["variants"]:
            raise WorkbenchError(f"unknown variant {variant!r}; known: "
                           f"{', '.join(checked.settings['variants'])}")
        self.checked, self.variant = checked, variant
        self.spec = mujoco.MjSpec()
        self.bodies: dict[str, object] = {"world": self.spec.worldbody}

    def rows(self, table: str) -> list[dict]:
        return self.checked.in_variant(table, self.variant)

    def build(self) -> mujoco.MjSpec:
        spec, settings = self.spec, self.checked.settings
        spec.modelname = settings["variants"][self.variant].get("model_name", self.variant)
        apply_settings(spec, settings)
        spec.compiler.degree = False
        spec.meshdir = str(self.checked.mesh_dir)
        self.add_meshes()
        self.add_bodies()
        if self.inertia == "computed":
            self.add_computed_inertia()
        for table, add in (("joints", "add_joint"), ("geoms", "add_geom"), ("sites", "add_site"),
                           ("cameras", "add_camera"), ("lights", "add_light")):
            for row in self.rows(table):
                element = getattr(self.bodies[row["body"]], add)(name=row["name"])
                apply_row(element, row, SPEC_TABLES[table])
        self.add_equalities()
        self.add_muscles()
        self.add_motors_and_sensors()
        return spec

    def add_equalities(self) -> None:
        for row in self.rows("equalities"):
            equality = self.spec.add_equality(name=row["name"], type=mujoco.mjtEq.mjEQ_JOINT)
            apply_row(equality, row, SPEC_TABLES["equalities"])
            data = list(equality.data)
            data[:5] = [row[f"poly{k}"] for k in range(5)]
            equality.data = data

    def add_meshes(self) -> None:
        used = {r["mesh"] for r in self.rows("geoms") if r["type"] == "mesh"}
        for item in self.checked.settings.get("meshes", []):
            if item["name"] in used:
                apply_fields(self.spec.add_mesh(name=item["name"]), item)

    def add_bodies(self) -> None:
        for row in self.rows("bodies"):
            parent = self.bodies.get(row["parent"])
            if parent is None:
                raise TableError("bodies", f"parent {row['parent']!r} must come before its child",
                                 row["_line"], "parent", row["name"])
            body = parent.add_body(name=row["name"])
            apply_row(body, row, SPEC_TABLES["bodies"])
            body.explicitinertial = not math.isnan(row["mass_kg"])
            self.bodies[row["name"]] = body

    def add_computed_inertia(self) -> None:
        """Mass, COM and principal inertia from each marked body's flesh envelope."""
        for row, result in computed_inertia(self.checked, self.variant).items():
            moments, quat = result.principal()
            body = self.bodies[row]
            body.mass, body.ipos, body.iquat = result.mass, result.com.tolist(), quat.tolist()
            body.inertia = moments.tolist()
            body.explicitinertial = True
            self.notes += result.notes

    def add_muscles(self) -> None:
        points: dict[str, list[dict]] = {}
        for row in self.rows("path_points"):
            points.setdefault(row["muscle"], []).append(row)
        wraps: dict[str, list[dict]] = {}
        for row in self.rows("wrapping"):
            wraps.setdefault(row["muscle"], []).append(row)
        made_sites: set[str] = set()
        for muscle in self.rows("muscles"):
            path = points[muscle["name"]]
            for point in path:
                if point["site"] not in made_sites:
                    site = self.bodies[point["body"]].add_site(name=point["site"])
                    site.pos = [point["x_m"], point["y_m"], point["z_m"]]
                    site.size, site.rgba = list(point["site_size_m"]), list(point["site_rgba"])
                    site.group = point["site_group"]
                    made_sites.add(point["site"])
            self.add_tendon(muscle, path, wraps.get(muscle["name"], []))
            self.add_muscle_actuator(muscle)

    def add_tendon(self, muscle: dict, path: list[dict], wraps: list[dict]) -> None:
        tendon = self.spec.add_tendon(name=muscle["tendon"])
        tendon.width, tendon.rgba = muscle["tendon_width_m"], list(muscle["tendon_rgba"])
        after = {}
        for wrap in wraps:
            after.setdefault(wrap["after_point"], []).append(wrap)
        for point in path:
            tendon.wrap_site(point["site"])
            for wrap in after.get(point["point"], []):
                tendon.wrap_geom(wrap["geom"], wrap["side_site"])

    def add_muscle_actuator(self, muscle: dict) -> None:
        actuator = self.spec.add_actuator(name=muscle["name"], target=muscle["tendon"],
                                          trntype=mujoco.mjtTrn.mjTRN_TENDON)
        actuator.set_to_muscle(
            timeconst=[muscle["tau_act_s"], muscle["tau_deact_s"]], tausmooth=muscle["tau_smooth"],
            range=[muscle["range_lo"], muscle["range_hi"]], force=muscle["fmax_n"],
            scale=muscle["scale"], lmin=muscle["lmin"], lmax=muscle["lmax"], vmax=muscle["vmax"],
            fpmax=muscle["fpmax"], fvmax=muscle["fvmax"])
        actuator.lengthrange = [muscle["lengthrange_lo_m"], muscle["lengthrange_hi_m"]]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = list(MUSCLE_CTRLRANGE)

    def add_motors_and_sensors(self) -> None:
        for row in self.rows("motors"):
            actuator = self.spec.add_actuator(name=row["name"], trntype=mujoco.mjtTrn.mjTRN_JOINT)
            apply_row(actuator, row, SPEC_TABLES["motors"])
        for row in self.rows("sensors"):
            apply_row(self.spec.add_sensor(name=row["name"]), row, SPEC_TABLES["sensors"])


def computed_inertia(checked: CheckedSource, variant: str) -> dict:
    """Body name -> :class:`~workbench.build.inertia.SegmentInertia` for the bodies of
    ``variant`` that ``inertia.csv`` marks as computed."""
    files = {m["name"]: m["file"] for m in checked.settings.get("meshes", [])}
    bodies = {r["name"] for r in checked.in_variant("bodies", variant)}
    out = {}
    for row in checked.rows["inertia"]:
        if row["body"] in bodies:
            parts = [(checked.mesh_dir / files[g["mesh"]], g["mesh"],
                      [g[f"pos_{a}_m"] for a in "xyz"], [g[f"quat_{c}"] for c in "wxyz"])
                     for g in row["_geoms"]]
            out[row["body"]] = segment_inertia(parts, row)
    return out


def build_spec(variant: str = "full", source: ModelSource | None = None,
               inertia: str = "tabulated", notes: list[str] | None = None) -> mujoco.MjSpec:
    """An uncompiled ``MjSpec`` of ``variant`` (default source: the project's tables).

    ``inertia``: 'tabulated' (the bodies table's values) or 'computed' (flesh envelopes
    around the bone meshes, for the bodies ``inertia.csv`` lists; the others tabulated).
    What was repaired or noticed on the way (e.g. open bone meshes) is appended to ``notes``.
    """
    source = source if source is not None else load_source()
    source, built = derived_variant(source, variant)  # e.g. flexion-first: full, hips reordered
    builder = _Builder(check(source), built, inertia)
    spec = builder.build()
    if built != variant:
        spec.modelname = source.settings["variants"][variant].get("model_name", spec.modelname)
    if notes is not None:
        notes += builder.notes
    return spec


def build_model(variant: str = "full", source: ModelSource | None = None,
                inertia: str = "tabulated") -> mujoco.MjModel:
    """Build and compile ``variant`` ('full', 'neck' or 'legs-torque').

    Units: SI (m, kg, s, N, rad). Raises :class:`TableError` on bad tables and
    :class:`~workbench.build.inertia.MeshError` on bad bone meshes.
    """
    return build_spec(variant, source, inertia).compile()

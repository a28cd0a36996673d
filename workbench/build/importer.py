"""``ostrich-import mjcf``: a MuJoCo musculoskeletal model to tables and specs.

Reads a model through ``mujoco.MjSpec`` (defaults classes already resolved),
so every table row carries explicit values. Orientations are stored as
quaternions, angles in radians. Anything the tables cannot express (an
attribute that differs from MuJoCo's default and has no column) stops the
import with a message naming the element and attribute, rather than being
dropped silently.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from workbench.build.schema import ALL_VARIANTS, MUSCLE_TABLES, SPEC_TABLES, Column
from workbench.build.settings import read_settings
from workbench.build.source import TABLE_COLUMNS
from workbench.build.spec_rows import (
    QUAT,
    UnsupportedModelError,
    check_supported,
    element_row,
    resolve_fromto,
)
from workbench.errors import check_names

_ANGULAR_JOINTS = {"hinge", "ball"}


@dataclass
class ImportedModel:
    """Rows of every table (as typed dicts), the settings and the import notes."""

    rows: dict[str, list[dict]]
    settings: dict
    mesh_files: dict[str, Path]
    notes: list[str] = field(default_factory=list)


class _Extractor:
    """Rows of one model (one variant)."""

    def __init__(self, spec: mujoco.MjSpec, groups: dict[str, str]):
        self.spec = spec
        self.degree = bool(spec.compiler.degree)
        self.groups = groups
        blank = mujoco.MjSpec()
        body = blank.worldbody.add_body()
        self.defaults = {
            "body": body, "joint": body.add_joint(), "geom": body.add_geom(),
            "site": body.add_site(), "camera": body.add_camera(), "light": body.add_light(),
            "tendon": blank.add_tendon(), "actuator": blank.add_actuator(),
            "sensor": blank.add_sensor(),
        }
        self.path_sites = {w.target.name for t in spec.tendons for w in t.path
                           if w.type == mujoco.mjtWrap.mjWRAP_SITE}

    def quat(self, element, alt="alt", quat="quat") -> np.ndarray:
        orientation = getattr(element, alt)
        if orientation.type == QUAT:
            return np.array(getattr(element, quat), dtype=float)
        return np.array(self.spec.resolve_orientation(self.degree, self.spec.compiler.eulerseq,
                                                      orientation), dtype=float)

    def placed(self, element, kind: str, columns: list[Column], stored: set[str]) -> dict:
        check_supported(element, self.defaults[kind], kind, stored | {c.attr for c in columns},
                        columns)
        if hasattr(element, "alt"):
            element.quat = self.quat(element)
        return element_row(element, columns, name=element.name, body=element.parent.name)

    def rows(self) -> dict[str, list[dict]]:
        out = {name: [] for name in TABLE_COLUMNS}
        for body in self.spec.bodies[1:]:
            out["bodies"].append(self.body_row(body))
        for joint in self.spec.joints:
            out["joints"].append(self.joint_row(joint))
        for geom in self.spec.geoms:
            resolve_fromto(geom)
            out["geoms"].append(self.placed(geom, "geom", SPEC_TABLES["geoms"], set()))
        for site in self.spec.sites:
            if site.name not in self.path_sites:
                resolve_fromto(site)
                out["sites"].append(self.placed(site, "site", SPEC_TABLES["sites"], set()))
        for camera in self.spec.cameras:
            out["cameras"].append(self.placed(camera, "camera", SPEC_TABLES["cameras"], set()))
        for light in self.spec.lights:
            out["lights"].append(self.placed(light, "light", SPEC_TABLES["lights"], set()))
        for sensor in self.spec.sensors:
            check_supported(sensor, self.defaults["sensor"], "sensor",
                            {c.attr for c in SPEC_TABLES["sensors"]})
            out["sensors"].append(element_row(sensor, SPEC_TABLES["sensors"], name=sensor.name))
        for equality in self.spec.equalities:
            out["equalities"].append(self.equality_row(equality))
        self.actuator_rows(out)
        return out

    def equality_row(self, equality) -> dict:
        if equality.type != mujoco.mjtEq.mjEQ_JOINT:
            raise UnsupportedModelError(f"equality {equality.name!r}: only joint couplings "
                                        f"are supported, not {equality.type.name}")
        row = element_row(equality, SPEC_TABLES["equalities"], name=equality.name)
        row.update({f"poly{k}": float(equality.data[k]) for k in range(5)})
        return row

    def body_row(self, body) -> dict:
        stored = {c.attr for c in SPEC_TABLES["bodies"]} | {"fullinertia", "ipos", "iquat"}
        check_supported(body, self.defaults["body"], "body", stored)
        if not math.isnan(body.fullinertia[0]):
            raise UnsupportedModelError(f"body {body.name!r}: fullinertia is not supported; "
                                        "give diaginertia and quat")
        body.quat = self.quat(body)
        if body.explicitinertial:
            body.iquat = self.quat(body, "ialt", "iquat")
        row = element_row(body, SPEC_TABLES["bodies"], name=body.name, parent=body.parent.name)
        if not body.explicitinertial:
            for column in SPEC_TABLES["bodies"]:
                if column.kind == "float?":
                    row[column.name] = math.nan
        return row

    def joint_row(self, joint) -> dict:
        row = self.placed(joint, "joint", SPEC_TABLES["joints"], set())
        if self.degree and row["type"] in _ANGULAR_JOINTS:
            for key in ("range_lo", "range_hi", "ref", "springref"):
                row[key] = math.radians(row[key])
        return row

    def actuator_rows(self, out: dict) -> None:
        tendons = {t.name: t for t in self.spec.tendons}
        for actuator in self.spec.actuators:
            if actuator.dyntype == mujoco.mjtDyn.mjDYN_MUSCLE:
                tendon = tendons.get(actuator.target)
                if actuator.trntype != mujoco.mjtTrn.mjTRN_TENDON or tendon is None:
                    raise UnsupportedModelError(f"muscle {actuator.name!r} must act on a tendon")
                self.muscle_rows(actuator, tendon, out)
            elif actuator.trntype == mujoco.mjtTrn.mjTRN_JOINT \
                    and actuator.gaintype == mujoco.mjtGain.mjGAIN_FIXED \
                    and actuator.biastype == mujoco.mjtBias.mjBIAS_NONE and actuator.gainprm[0] == 1:
                stored = {"target", "gear", "ctrllimited", "ctrlrange", "trntype", "type"}
                check_supported(actuator, self.defaults["actuator"], "actuator", stored)
                out["motors"].append(element_row(actuator, SPEC_TABLES["motors"], name=actuator.name))
            else:
                raise UnsupportedModelError(f"actuator {actuator.name!r}: only muscles on tendons "
                                            "and motors on joints are supported")
        unused = set(tendons) - {m["tendon"] for m in out["muscles"]}
        if unused:
            raise UnsupportedModelError(f"tendon(s) without a muscle: {', '.join(sorted(unused))}")

    def muscle_rows(self, actuator, tendon, out: dict) -> None:
        if not np.array_equal(actuator.gainprm[:9], actuator.biasprm[:9]):
            raise UnsupportedModelError(f"muscle {actuator.name!r}: gainprm and biasprm differ")
        stored = {"gainprm", "biasprm", "dynprm", "gaintype", "biastype", "dyntype", "trntype",
                  "target", "lengthrange", "ctrllimited", "ctrlrange", "type"}
        check_supported(actuator, self.defaults["actuator"], "muscle", stored)
        # A written (compiled) model states the rest length; it has no effect
        # on a tendon without stiffness.
        inert = {"springlength"} if not np.any(np.asarray(tendon.stiffness)) else set()
        check_supported(tendon, self.defaults["tendon"], "tendon", {"width", "rgba"} | inert)
        group, side = self.classify(tendon, actuator.name)
        row = element_row(actuator, MUSCLE_TABLES["muscles"], name=actuator.name,
                          tendon=tendon.name, side=side, group=group,
                          tendon_width_m=float(tendon.width),
                          tendon_rgba=tuple(float(v) for v in tendon.rgba))
        for reserved in ("optimal_fiber_length_m", "tendon_slack_length_m", "pennation_angle_rad"):
            row[reserved] = math.nan
        out["muscles"].append(row)
        self.path_rows(actuator.name, tendon, out)

    def path_rows(self, muscle: str, tendon, out: dict) -> None:
        point = 0
        for wrap in tendon.path:
            if wrap.type == mujoco.mjtWrap.mjWRAP_SITE:
                point += 1
                site = wrap.target
                check_supported(site, self.defaults["site"], "site", {"pos", "size", "rgba", "group"})
                out["path_points"].append(element_row(
                    site, MUSCLE_TABLES["path_points"], muscle=muscle, point=point,
                    site=site.name, body=site.parent.name))
            elif wrap.type in (mujoco.mjtWrap.mjWRAP_CYLINDER, mujoco.mjtWrap.mjWRAP_SPHERE):
                side = wrap.sidesite.name if wrap.sidesite is not None else ""
                out["wrapping"].append({"muscle": muscle, "after_point": point,
                                        "geom": wrap.target.name, "side_site": side})
            else:
                raise UnsupportedModelError(f"tendon {tendon.name!r}: {wrap.type.name} path "
                                            "elements are not supported")

    def classify(self, tendon, muscle: str) -> tuple[str, str]:
        """Muscle group from the body subtrees its path touches, side from its name."""
        group = ""
        for wrap in tendon.path:
            if wrap.type != mujoco.mjtWrap.mjWRAP_SITE:
                continue
            body = wrap.target.parent
            while body is not None and body.name != "world" and not group:
                group = self.groups.get(body.name, "")
                body = body.parent if body.parent is not None and body.parent.name != body.name else None
            if group:
                break
        return group or "unassigned", side_from_name(muscle)


def side_from_name(name: str) -> str:
    tokens = re.split(r"[_\-\s]+", name.lower())
    if tokens[0] == "r" or "right" in tokens:
        return "right"
    if tokens[0] == "l" or "left" in tokens:
        return "left"
    return "midline"


def _key(row: dict) -> tuple:
    return tuple((k, repr(v)) for k, v in sorted(row.items()) if k != "variants")


def merge_variants(per_variant: dict[str, dict[str, list[dict]]]) -> dict[str, list[dict]]:
    """Union of each table's rows over variants, each row tagged with its variants.

    A row identical in every variant gets ``*``. Rows keep the first variant's
    order; rows of later variants are placed after the row that precedes them.
    """
    names = list(per_variant)
    merged: dict[str, list[dict]] = {}
    for table in TABLE_COLUMNS:
        order: list[tuple] = []
        owners: dict[tuple, list[str]] = {}
        rows: dict[tuple, dict] = {}
        for variant in names:
            previous = -1
            for row in per_variant[variant][table]:
                key = _key(row)
                if key not in owners:
                    order.insert(previous + 1, key)
                    owners[key], rows[key] = [], row
                owners[key].append(variant)
                previous = order.index(key)
        merged[table] = []
        for key in order:
            row = dict(rows[key])
            if "variants" in {c.name for c in TABLE_COLUMNS[table]}:
                row["variants"] = ALL_VARIANTS if len(owners[key]) == len(names) else " ".join(owners[key])
            merged[table].append(row)
    _check_muscle_paths_agree(merged)
    return merged


def _check_muscle_paths_agree(merged: dict[str, list[dict]]) -> None:
    for table, key in (("muscles", "name"), ("path_points", None), ("wrapping", None)):
        seen = set()
        for row in merged[table]:
            ident = row[key] if key else (row["muscle"], row.get("point", row.get("after_point")),
                                          row.get("geom"))
            if ident in seen and table != "muscles":
                raise UnsupportedModelError(f"muscle {row['muscle']!r} has a different path in "
                                            "different variants; give it a different name")
            seen.add(ident)


def import_mjcf(paths: dict[str, Path | str], groups: dict[str, str] | None = None) -> ImportedModel:
    """Import one MJCF file per variant (the first is the base) into table rows.

    ``groups`` maps a body name to a muscle group (``{"r_femur": "leg"}``): a
    muscle whose path touches that body's subtree gets that group.
    """
    specs = {}
    for variant, path in paths.items():
        path = Path(path)
        spec = mujoco.MjSpec.from_file(str(path))
        specs[variant] = (spec, path.parent / (spec.meshdir or ""))
    return import_specs(specs, groups)


def import_specs(specs: dict[str, tuple[mujoco.MjSpec, Path]],
                 groups: dict[str, str] | None = None) -> ImportedModel:
    """Import uncompiled specs, each with the folder its mesh files are in; ``groups`` as for
    :func:`import_mjcf` (a body no spec has is refused, the valid ones listed)."""
    per_variant, settings, notes, meshes = {}, {}, [], {}
    first = next(iter(specs.values()))[0]
    check_names(groups or {}, [body.name for body in first.bodies if body.name != "world"],
                "body of the model", "--group")
    for variant, (spec, mesh_root) in specs.items():
        per_variant[variant] = _Extractor(spec, groups or {}).rows()
        mine = read_settings(spec)
        for mesh in spec.meshes:
            meshes.setdefault(Path(mesh.file).name, Path(mesh_root) / mesh.file)
        for item in mine["meshes"]:
            item["file"] = Path(item["file"]).name
        notes += _ctrlrange_notes(spec, variant)
        if not settings:
            settings = {"variants": {}, **mine}
        elif any(settings.get(k) != v for k, v in mine.items() if k != "meshes"):
            notes.append(f"{variant}: global settings differ from the base variant; the base's are used")
        settings["variants"][variant] = {"model_name": spec.modelname}
    return ImportedModel(merge_variants(per_variant), settings, meshes, notes)


def _ctrlrange_notes(spec: mujoco.MjSpec, variant: str) -> list[str]:
    wide = [a.name for a in spec.actuators if a.dyntype == mujoco.mjtDyn.mjDYN_MUSCLE
            and (a.ctrlrange[0] < 0 or a.ctrlrange[1] > 1)]
    if not wide:
        return []
    return [f"{variant}: {len(wide)} muscle(s) declare a control range beyond [0, 1] "
            f"(MuJoCo clamps muscle control to [0, 1]); built models use [0, 1]"]

"""The model's source of truth: the tables, the settings and the meshes.

A :class:`ModelSource` is what ``specs/`` and ``muscle_tables/`` hold, loaded
as typed pandas DataFrames so that a notebook can edit them. :func:`check`
validates every cell and every cross-reference and returns the typed rows
that the builder uses.
"""

from __future__ import annotations

import copy
import hashlib
import pickle
import threading
from collections import OrderedDict, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

from workbench.build.inertia import METHODS
from workbench.build.schema import ALL_VARIANTS, MUSCLE_TABLES, OPTIONAL_TABLES, SPEC_TABLES, Column
from workbench.build.tables import to_frame, validate_frame
from workbench.errors import TableError
from workbench.tables import read_csv

PROJECT_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SPECS = PROJECT_ROOT / "specs"
DEFAULT_TABLES = PROJECT_ROOT / "muscle_tables"
SETTINGS_FILE = "model.yaml"
TABLE_COLUMNS: dict[str, list[Column]] = {**SPEC_TABLES, **MUSCLE_TABLES}


@dataclass
class ModelSource:
    """Tables (typed DataFrames, one per table name), settings and mesh folder."""

    tables: dict[str, pd.DataFrame]
    settings: dict
    mesh_dir: Path
    origin: dict[str, str] = field(default_factory=dict)

    @property
    def variants(self) -> list[str]:
        """Names of the buildable variants, in ``model.yaml`` order."""
        return list(self.settings.get("variants", {}))

    @property
    def table_variants(self) -> list[str]:
        """The variants whose rows the tables list (``*`` means all of these): every variant
        but those ``model.yaml`` derives from another (``base``, ``workbench.build.hinge_order``)."""
        return [name for name, entry in self.settings.get("variants", {}).items()
                if "base" not in (entry or {})]

    def copy(self) -> ModelSource:
        return ModelSource({k: v.copy() for k, v in self.tables.items()},
                           copy.deepcopy(self.settings), self.mesh_dir, dict(self.origin))


def load_source(tables_dir: Path | str | None = None,
                specs_dir: Path | str | None = None) -> ModelSource:
    """Load ``muscle_tables/`` and ``specs/`` (defaults: the project's own)."""
    tables_dir = Path(tables_dir) if tables_dir else DEFAULT_TABLES
    specs_dir = Path(specs_dir) if specs_dir else DEFAULT_SPECS
    settings_path = specs_dir / SETTINGS_FILE
    if not settings_path.is_file():
        raise TableError(str(settings_path), "file not found")
    try:
        settings = yaml.safe_load(settings_path.read_text()) or {}
    except yaml.YAMLError as error:
        raise TableError(str(settings_path), f"not valid YAML ({error})") from None
    if not isinstance(settings, dict):
        raise TableError(str(settings_path), "must hold a mapping of settings at its top level, "
                         f"not a {type(settings).__name__}")
    if not isinstance(settings.get("variants"), dict) or not settings["variants"]:
        raise TableError(str(settings_path), "needs a 'variants' mapping with at least one variant")
    tables, origin = {}, {"settings": str(settings_path)}
    for name, columns in TABLE_COLUMNS.items():
        folder = specs_dir if name in SPEC_TABLES else tables_dir
        path = folder / f"{name}.csv"
        origin[name] = str(path)
        if name in OPTIONAL_TABLES and not path.exists():
            tables[name] = to_frame([], columns)
            continue
        tables[name] = to_frame(validate_frame(read_csv(path), columns, str(path)), columns)
    return ModelSource(tables, settings, specs_dir / "meshes", origin)


@dataclass
class CheckedSource:
    """Validated rows of every table; each row has ``_variants`` and ``_line``."""

    rows: dict[str, list[dict]]
    settings: dict
    mesh_dir: Path

    def in_variant(self, table: str, variant: str) -> list[dict]:
        return [r for r in self.rows[table] if variant in r["_variants"]]


def check(source: ModelSource) -> CheckedSource:
    """Validate cells and cross-references of ``source``; raise TableError."""
    variants = source.table_variants
    rows = {}
    for name, columns in TABLE_COLUMNS.items():
        where = source.origin.get(name, f"{name} table")
        frame = source.tables.get(name)
        if frame is None:
            raise TableError(where, "table missing")
        rows[name] = _validated_rows(name, frame, columns, where)
        for row in rows[name]:
            row["_variants"] = _parse_variants(row, variants, where)
    checked = CheckedSource(rows, source.settings, source.mesh_dir)
    _References(checked, source).check_all()
    return checked


_VALIDATED: OrderedDict[tuple[str, bytes], list[dict]] = OrderedDict()
_VALIDATED_LOCK = threading.Lock()
VALIDATED_CACHE_SIZE = 64
"""Tables whose cells :func:`check` validated, by content: a process that builds many models
from one source (a path repair builds one per candidate) validates each table once. The
least recently used go first (a source has 13 tables; the largest holds about 0.5 MB of rows)."""


def _validated_rows(name: str, frame: pd.DataFrame, columns: list[Column], where: str) -> list[dict]:
    """``validate_frame(frame, columns, where)``, from the cache when a frame with the same
    content (its pickle: values, dtypes, columns, index) passed before; fresh dicts each call."""
    key = (name, hashlib.sha1(pickle.dumps(frame, protocol=pickle.HIGHEST_PROTOCOL)).digest())
    with _VALIDATED_LOCK:
        rows = _VALIDATED.get(key)
        if rows is not None:
            _VALIDATED.move_to_end(key)
    if rows is None:
        rows = validate_frame(frame, columns, where)
        with _VALIDATED_LOCK:
            _VALIDATED[key] = rows
            while len(_VALIDATED) > VALIDATED_CACHE_SIZE:
                _VALIDATED.popitem(last=False)
    return [dict(row) for row in rows]


def _parse_variants(row: dict, variants: list[str], where: str) -> frozenset[str]:
    if "variants" not in row:
        return frozenset(variants)  # muscle-owned rows follow their muscle
    text = row["variants"].strip()
    if text == ALL_VARIANTS:
        return frozenset(variants)
    names = text.split()
    unknown = [n for n in names if n not in variants]
    if unknown:
        raise TableError(where, f"unknown variant {unknown[0]!r}; known: {', '.join(variants)} "
                         f"or {ALL_VARIANTS}", row["_line"], "variants", row.get("name"))
    return frozenset(names)


class _References:
    """Cross-table checks: names unique per variant, every reference resolves."""

    def __init__(self, checked: CheckedSource, source: ModelSource):
        self.rows = checked.rows
        self.origin = source.origin
        self.meshes = {m.get("name") for m in source.settings.get("meshes", [])}
        self.materials = {m.get("name") for m in source.settings.get("materials", [])}
        self.index: dict[str, dict[str, set]] = {}

    def fail(self, table: str, row: dict, column: str, message: str):
        raise TableError(self.origin.get(table, table), message, row["_line"], column,
                         row.get("name") or row.get("muscle"))

    def check_all(self) -> None:
        for table in ("bodies", "joints", "geoms", "sites", "cameras", "lights", "sensors",
                      "motors", "muscles", "equalities"):
            self.index[table] = self._unique(table)
        self.index["bodies"].setdefault("world", set()).update(self._all_variants())
        self._muscle_variants()
        self._path_sites()
        for table in ("bodies", "joints", "geoms", "sites", "cameras", "lights"):
            self._refs(table)
        self._paths()
        self._wraps()
        self._inertia()
        for row in self.rows["equalities"]:
            for column in ("joint1", "joint2"):
                self._require("equalities", row, column, "joints", row[column])

    def _all_variants(self) -> set:
        return set().union(*(r["_variants"] for t in self.rows.values() for r in t), set())

    def _muscle_variants(self) -> None:
        by_muscle = defaultdict(set)
        for muscle in self.rows["muscles"]:
            by_muscle[muscle["name"]] |= muscle["_variants"]
        for table in ("path_points", "wrapping"):
            for row in self.rows[table]:
                if row["muscle"] not in by_muscle:
                    self.fail(table, row, "muscle", f"unknown muscle {row['muscle']!r}")
                row["_variants"] = frozenset(by_muscle[row["muscle"]])

    def _unique(self, table: str) -> dict[str, set]:
        seen: dict[str, set] = {}
        for row in self.rows[table]:
            taken = seen.setdefault(row["name"], set())
            if taken & row["_variants"]:
                self.fail(table, row, "name", f"duplicate name {row['name']!r}")
            taken |= row["_variants"]
        return seen

    def _require(self, table: str, row: dict, column: str, kind: str, name: str) -> None:
        have = self.index[kind].get(name)
        singular = {"bodies": "body"}.get(kind, kind[:-1])
        if have is None:
            self.fail(table, row, column, f"unknown {singular} {name!r}")
        missing = sorted(row["_variants"] - have)
        if missing:
            self.fail(table, row, column, f"{singular} {name!r} is not in variant {missing[0]!r}")

    def _refs(self, table: str) -> None:
        parent_column = "parent" if table == "bodies" else "body"
        for row in self.rows[table]:
            self._require(table, row, parent_column, "bodies", row[parent_column])
            if table == "geoms":
                if row["type"] == "mesh" and row["mesh"] not in self.meshes:
                    self.fail(table, row, "mesh", f"unknown mesh {row['mesh']!r} (not in model.yaml)")
                if row["material"] and row["material"] not in self.materials:
                    self.fail(table, row, "material", f"unknown material {row['material']!r}")
        if table == "bodies":
            for row in self.rows[table]:
                if row["name"] == row["parent"]:
                    self.fail(table, row, "parent", "a body cannot be its own parent")

    def _path_sites(self) -> None:
        sites = self.index["sites"]
        first: dict[str, dict] = {}
        keys = ("body", "x_m", "y_m", "z_m", "site_size_m", "site_rgba", "site_group")
        for row in self.rows["path_points"]:
            earlier = first.setdefault(row["site"], row)
            if any(earlier[k] != row[k] for k in keys):
                self.fail("path_points", row, "site", f"site {row['site']!r} is given twice "
                          f"with different values (first on line {earlier['_line']})")
            sites.setdefault(row["site"], set()).update(row["_variants"])

    def _paths(self) -> None:
        points = defaultdict(list)
        for row in self.rows["path_points"]:
            self._require("path_points", row, "body", "bodies", row["body"])
            points[row["muscle"]].append(row)
        for muscle in self.rows["muscles"]:
            path = points.get(muscle["name"], [])
            if len(path) < 2:
                self.fail("muscles", muscle, "name",
                          f"path has {len(path)} point(s) in path_points; at least 2 are needed")
            numbers = [p["point"] for p in path]
            if numbers != list(range(1, len(path) + 1)):
                self.fail("path_points", path[0], "point",
                          f"points of {muscle['name']!r} must be numbered 1..{len(path)} in order")

    def _wraps(self) -> None:
        count = defaultdict(int)
        for row in self.rows["path_points"]:
            count[row["muscle"]] += 1
        shapes = {g["name"]: g["type"] for g in self.rows["geoms"]}
        for row in self.rows["wrapping"]:
            self._require("wrapping", row, "geom", "geoms", row["geom"])
            if shapes[row["geom"]] not in ("cylinder", "sphere"):
                self.fail("wrapping", row, "geom", f"wrap geom {row['geom']!r} is a "
                          f"{shapes[row['geom']]}; MuJoCo wraps only around cylinders and spheres")
            if not 1 <= row["after_point"] < count[row["muscle"]]:
                self.fail("wrapping", row, "after_point",
                          f"must lie between 1 and {count[row['muscle']] - 1}")
            if row["side_site"]:
                self._require("wrapping", row, "side_site", "sites", row["side_site"])

    def _inertia(self) -> None:
        meshes = defaultdict(dict)
        for geom in self.rows["geoms"]:
            if geom["type"] == "mesh":
                meshes[geom["body"]][geom["name"]] = geom
        seen = set()
        for row in self.rows["inertia"]:
            row["name"] = row["body"]
            if row["body"] in seen:
                self.fail("inertia", row, "body", f"body {row['body']!r} is given twice")
            seen.add(row["body"])
            if row["body"] not in self.index["bodies"]:
                self.fail("inertia", row, "body", f"unknown body {row['body']!r}")
            if row["method"] not in METHODS:
                self.fail("inertia", row, "method", f"unknown method {row['method']!r}; "
                          f"known: {', '.join(METHODS)}")
            names = row["meshes"].split() or list(meshes[row["body"]])
            if not names:
                self.fail("inertia", row, "meshes", f"body {row['body']!r} has no mesh geom")
            unknown = [n for n in names if n not in meshes[row["body"]]]
            if unknown:
                self.fail("inertia", row, "meshes",
                          f"{unknown[0]!r} is not a mesh geom of body {row['body']!r}")
            row["_geoms"] = [meshes[row["body"]][n] for n in names]

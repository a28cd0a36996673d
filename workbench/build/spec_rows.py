"""Spec elements to table rows and back, and the check that nothing is lost.

:func:`element_row` reads the attributes a table's columns name from a
``mujoco.MjSpec`` element; :func:`apply_row` writes them back. Everything a
table has no column for must equal MuJoCo's default (:func:`check_supported`),
so an import never drops a setting silently.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from workbench.build.schema import Column
from workbench.errors import WorkbenchError

_IGNORED = {"id", "info", "name", "parent", "signature", "classname", "compiler", "frame",
            "userdata", "plugin", "alt", "ialt", "path", "default", "bodies", "geoms",
            "joints", "sites", "cameras", "lights", "frames", "explicitinertial", "childclass"}
QUAT = mujoco.mjtOrientation.mjORIENTATION_QUAT


class UnsupportedModelError(WorkbenchError):
    """The source model uses something the tables cannot represent."""


def enum_text(value) -> str:
    name = value.name
    return name.split("_", 1)[1].lower()


def _cell(value, column: Column):
    if column.index is not None:
        value = value[column.index]
    if column.kind == "enum":
        return enum_text(value)
    if column.kind == "vec":
        return tuple(float(v) for v in np.asarray(value).ravel()[: column.length])
    if column.kind == "int":
        return int(value)
    if column.kind == "bool":
        return bool(value)
    if column.kind in ("str", "ref"):
        return str(value)
    return float(value)


def element_row(element, columns: list[Column], **context) -> dict:
    """One table row from a spec element; ``context`` fills non-attribute columns."""
    row = dict(context)
    for column in columns:
        if column.name in row or column.attr is None:
            continue
        row[column.name] = (column.retired if column.retired_here()
                            else _cell(getattr(element, column.attr), column))
    return row


def _comparable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    try:
        return list(value) if not isinstance(value, (str, bytes)) and hasattr(value, "__len__") else value
    except TypeError:
        return value


def _same(a, b) -> bool:
    a, b = _comparable(a), _comparable(b)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def check_partial(element, default, kind: str, columns: list[Column]) -> None:
    """Raise if a vector attribute sets a component that has no column."""
    covered: dict[str, set[int]] = {}
    for column in columns:
        if column.attr is not None and column.index is not None:
            covered.setdefault(column.attr, set()).add(column.index)
    for attr, indices in covered.items():
        mine, base = np.asarray(getattr(element, attr)), np.asarray(getattr(default, attr))
        for i in set(range(mine.size)) - indices:
            if not _same(float(mine.flat[i]), float(base.flat[i])):
                raise UnsupportedModelError(
                    f"{kind} {element.name!r}: component {i} of '{attr}' = {mine.flat[i]!r} differs "
                    "from MuJoCo's default and the tables have no column for it")


def check_supported(element, default, kind: str, stored: set[str],
                    columns: list[Column] = ()) -> None:
    """Raise if ``element`` sets an attribute that has no column."""
    check_partial(element, default, kind, list(columns))
    for attr in dir(element):
        if attr.startswith("_") or attr in _IGNORED or attr in stored:
            continue
        value = getattr(element, attr)
        if callable(value) and not hasattr(value, "name"):
            continue
        if not _same(value, getattr(default, attr)):
            raise UnsupportedModelError(
                f"{kind} {element.name!r}: attribute '{attr}' = {_comparable(value)!r} differs from "
                f"MuJoCo's default and the tables have no column for it")


def resolve_fromto(geom) -> None:
    """Replace a geom's or site's ``fromto`` by the equivalent pos, quat and half-length."""
    fromto = np.asarray(geom.fromto, dtype=float)
    if math.isnan(fromto[0]):
        return
    start, end = fromto[:3], fromto[3:]
    axis = end - start
    half = np.linalg.norm(axis) / 2
    if half == 0:
        raise UnsupportedModelError(f"geom {geom.name!r}: fromto has zero length")
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, axis / (2 * half))
    size = np.array(geom.size, dtype=float)
    if geom.type in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        size[1] = half
    elif geom.type in (mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        size[2] = half
    else:
        raise UnsupportedModelError(f"geom {geom.name!r}: fromto on a {enum_text(geom.type)}")
    geom.pos, geom.quat, geom.size = (start + end) / 2, quat, size
    geom.alt.type = QUAT
    geom.fromto = [math.nan, 0, 0, 0, 0, 0]


def apply_row(element, row: dict, columns: list[Column]) -> None:
    """Copy a row's attribute columns onto a spec element."""
    vectors: dict[str, list] = {}
    for column in columns:
        if column.attr is None or column.retired_here():
            continue
        value = row[column.name]
        if column.kind == "enum":
            value = getattr(column.enum, column.prefix + value.upper())
        if column.index is not None:
            current = vectors.setdefault(column.attr, list(getattr(element, column.attr)))
            current[column.index] = value
        else:
            setattr(element, column.attr, list(value) if column.kind == "vec" else value)
    for attr, value in vectors.items():
        setattr(element, attr, value)

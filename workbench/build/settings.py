"""Model-wide settings (``specs/model.yaml``): options, compiler, visual,
statistic, textures, materials and meshes.

Only values that differ from MuJoCo's defaults are written, so the file stays
short and says exactly what this model changes.
"""

from __future__ import annotations

import enum
import math
from typing import Any

import mujoco
import numpy as np

_SKIP = {"id", "info", "name", "signature", "classname", "compiler", "plugin", "userdata",
         "data", "content_type", "global", "global_"}
# Compiler fields the builder owns: angles are always radians in the tables,
# and the mesh folder is set when building.
_COMPILER_OWNED = {"degree", "eulerseq", "meshdir", "texturedir", "authored"}
STRUCTS = {
    "option": lambda s: s.option,
    "compiler": lambda s: s.compiler,
    "statistic": lambda s: s.stat,
    **{f"visual.{part}": (lambda p: lambda s: getattr(s.visual, p))(part)
       for part in ("headlight", "map", "quality", "rgba", "scale")},
}


def _plain(value: Any) -> Any:
    """A YAML-friendly copy of a spec attribute value."""
    if isinstance(value, enum.Enum) or type(value).__module__ == "mujoco._enums":
        return value.name
    if isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.ndarray):
        return [_plain(v.item()) for v in value.ravel()]
    if hasattr(value, "__iter__"):
        items = list(value)
        if all(isinstance(i, str) for i in items):
            return "".join(items) if all(len(i) == 1 for i in items) and items else items
        return [_plain(i) for i in items]
    return _plain(value.item()) if hasattr(value, "item") else value


def _fields(obj: Any, skip: set) -> dict[str, Any]:
    values = {}
    for attr in dir(obj):
        if attr.startswith("_") or attr in _SKIP or attr in skip:
            continue
        value = getattr(obj, attr)
        if callable(value) and not isinstance(value, enum.Enum):
            continue
        try:
            values[attr] = _plain(value)
        except TypeError:
            continue
    return values


def _differences(obj: Any, default: Any, skip: set = frozenset()) -> dict[str, Any]:
    mine, base = _fields(obj, skip), _fields(default, skip)
    return {k: v for k, v in mine.items() if v != base.get(k)}


def _enum_for(current: Any, value: Any) -> Any:
    if isinstance(value, str) and type(current).__module__ == "mujoco._enums":
        return getattr(type(current), value)
    return value


def apply_fields(obj: Any, values: dict[str, Any]) -> None:
    """Set attributes of a spec element or struct from a settings mapping."""
    for attr, value in values.items():
        if attr == "name":
            continue
        current = getattr(obj, attr)
        if value is None:
            value = math.nan
        if isinstance(current, np.ndarray):
            array = np.array(value, dtype=current.dtype).reshape(current.shape)
            current[...] = array
            setattr(obj, attr, current)
        else:
            setattr(obj, attr, _enum_for(current, value))


def read_settings(spec: mujoco.MjSpec) -> dict:
    """Non-default global settings and assets of ``spec``."""
    blank = mujoco.MjSpec()
    settings: dict[str, Any] = {}
    for key, get in STRUCTS.items():
        skip = _COMPILER_OWNED if key == "compiler" else set()
        diff = _differences(get(spec), get(blank), skip)
        if diff:
            settings[key] = diff
    for kind, add in (("textures", blank.add_texture), ("materials", blank.add_material)):
        default = add()
        items = [{"name": e.name, **_differences(e, default)} for e in getattr(spec, kind)]
        if items:
            settings[kind] = items
    default_mesh = blank.add_mesh()
    settings["meshes"] = [{"name": m.name, **_differences(m, default_mesh)} for m in spec.meshes]
    return settings


def apply_settings(spec: mujoco.MjSpec, settings: dict) -> None:
    """Apply :func:`read_settings` output (minus meshes) to a new spec."""
    for key, get in STRUCTS.items():
        apply_fields(get(spec), settings.get(key, {}))
    for texture in settings.get("textures", []):
        apply_fields(spec.add_texture(name=texture["name"]), texture)
    for material in settings.get("materials", []):
        apply_fields(spec.add_material(name=material["name"]), material)

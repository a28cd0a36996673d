"""Column definitions of every table in ``specs/`` and ``muscle_tables/``.

Each table is a list of :class:`Column`. A column maps one CSV column to one
``mujoco.MjSpec`` element attribute (or one component of a vector attribute),
so that the importer, the validator and the builder all read the same
definition. Lengths are metres, angles radians (``fovy_deg`` excepted, as in
MuJoCo), masses kilograms, forces newtons, times seconds. Positions and
orientations are in the frame of the element's parent body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco

ALL_VARIANTS = "*"


@dataclass(frozen=True)
class Column:
    """One CSV column.

    ``kind`` is how a cell is parsed: ``str`` (non-empty), ``ref`` (a name,
    may be empty), ``float`` (finite), ``nonneg`` (finite, >= 0), ``positive``
    (finite, > 0), ``float?`` (finite or empty = not given), ``int``, ``bool``
    (``true``/``false``), ``vec`` (``length`` space-separated finite floats),
    ``enum`` (a MuJoCo enum value, lower case without its prefix).
    ``attr`` is the spec attribute (``None``: handled by the caller) and
    ``index`` the component of a vector attribute. ``retired`` is for an
    attribute that newer MuJoCo removed: the value whose behaviour newer MuJoCo
    always applies (such a MuJoCo takes that value and refuses any other).
    """

    name: str
    kind: str
    attr: str | None = None
    index: int | None = None
    length: int = 0
    enum: Any = None
    prefix: str = ""
    retired: float | None = None
    owner: Any = None

    def retired_here(self) -> bool:
        """True when this MuJoCo's element class (``owner``) no longer has the attribute."""
        return self.retired is not None and not hasattr(self.owner, self.attr)


def _xyz(prefix: str, attr: str, unit: str = "_m", kind: str = "float") -> list[Column]:
    return [Column(f"{prefix}_{axis}{unit}", kind, attr, i) for i, axis in enumerate("xyz")]


def _quat(prefix: str = "quat", attr: str = "quat", kind: str = "float") -> list[Column]:
    return [Column(f"{prefix}_{c}", kind, attr, i) for i, c in enumerate("wxyz")]


def _enum(name: str, attr: str, enum: Any, prefix: str) -> Column:
    return Column(name, "enum", attr, enum=enum, prefix=prefix)


def _vec(name: str, attr: str, length: int) -> Column:
    return Column(name, "vec", attr, length=length)


NAME = Column("name", "str")
BODY = Column("body", "str")
VARIANTS = Column("variants", "str")

BODIES = [
    NAME, Column("parent", "str"), VARIANTS,
    *_xyz("pos", "pos"), *_quat(),
    Column("mass_kg", "float?", "mass"),
    *_xyz("com", "ipos", kind="float?"),
    *_quat("inertia_quat", "iquat", kind="float?"),
    Column("inertia_xx_kg_m2", "float?", "inertia", 0),
    Column("inertia_yy_kg_m2", "float?", "inertia", 1),
    Column("inertia_zz_kg_m2", "float?", "inertia", 2),
    Column("gravcomp", "float", "gravcomp"),
]

LIMITED = (mujoco.mjtLimited, "mjLIMITED_")

JOINTS = [
    NAME, BODY, VARIANTS,
    _enum("type", "type", mujoco.mjtJoint, "mjJNT_"),
    *_xyz("pos", "pos"), *_xyz("axis", "axis", unit=""),
    _enum("limited", "limited", *LIMITED),
    Column("range_lo", "float", "range", 0), Column("range_hi", "float", "range", 1),
    Column("stiffness", "nonneg", "stiffness", 0), Column("damping", "nonneg", "damping", 0),
    Column("armature", "nonneg", "armature"), Column("frictionloss", "nonneg", "frictionloss"),
    Column("springref", "float", "springref"), Column("ref", "float", "ref"),
    Column("margin", "float", "margin"), Column("group", "int", "group"),
    _vec("solref_limit", "solref_limit", 2), _vec("solimp_limit", "solimp_limit", 5),
    _vec("solref_friction", "solref_friction", 2), _vec("solimp_friction", "solimp_friction", 5),
]

GEOMS = [
    NAME, BODY, VARIANTS,
    _enum("type", "type", mujoco.mjtGeom, "mjGEOM_"),
    Column("mesh", "ref", "meshname"), _vec("size_m", "size", 3),
    *_xyz("pos", "pos"), *_quat(),
    Column("contype", "int", "contype"), Column("conaffinity", "int", "conaffinity"),
    Column("condim", "int", "condim"), Column("group", "int", "group"),
    Column("priority", "int", "priority"),
    _vec("friction", "friction", 3), _vec("solref", "solref", 2), _vec("solimp", "solimp", 5),
    Column("solmix", "nonneg", "solmix", retired=1.0, owner=mujoco.MjsGeom),
    Column("margin", "float", "margin"),
    Column("gap", "float", "gap"), _vec("rgba", "rgba", 4), Column("material", "ref", "material"),
    Column("mass_kg", "float?", "mass"), Column("density_kg_m3", "nonneg", "density"),
]

SITES = [
    NAME, BODY, VARIANTS,
    _enum("type", "type", mujoco.mjtGeom, "mjGEOM_"),
    _vec("size_m", "size", 3), *_xyz("pos", "pos"), *_quat(),
    _vec("rgba", "rgba", 4), Column("group", "int", "group"),
]

CAM_LIGHT_MODE = (mujoco.mjtCamLight, "mjCAMLIGHT_")

CAMERAS = [
    NAME, BODY, VARIANTS, _enum("mode", "mode", *CAM_LIGHT_MODE),
    *_xyz("pos", "pos"), *_quat(), Column("fovy_deg", "positive", "fovy"),
    Column("targetbody", "ref", "targetbody"),
]

LIGHTS = [
    NAME, BODY, VARIANTS, _enum("mode", "mode", *CAM_LIGHT_MODE),
    _enum("type", "type", mujoco.mjtLightType, "mjLIGHT_"),
    *_xyz("pos", "pos"), _vec("dir", "dir", 3), Column("castshadow", "bool", "castshadow"),
    Column("active", "bool", "active"), Column("exponent", "float", "exponent"),
    Column("cutoff_deg", "float", "cutoff"), _vec("ambient", "ambient", 3),
    _vec("diffuse", "diffuse", 3), _vec("specular", "specular", 3),
    _vec("attenuation", "attenuation", 3), Column("targetbody", "ref", "targetbody"),
]

SENSORS = [
    NAME, VARIANTS, _enum("type", "type", mujoco.mjtSensor, "mjSENS_"),
    _enum("objtype", "objtype", mujoco.mjtObj, "mjOBJ_"), Column("objname", "ref", "objname"),
]

MOTORS = [
    NAME, VARIANTS, Column("joint", "str", "target"), Column("gear", "float", "gear", 0),
    _enum("ctrllimited", "ctrllimited", *LIMITED),
    Column("ctrl_lo", "float", "ctrlrange", 0), Column("ctrl_hi", "float", "ctrlrange", 1),
]

# MuJoCo muscle parameters, in the order of gainprm/biasprm[0:9] and dynprm[0:3].
MUSCLE_GAIN = ["range_lo", "range_hi", "fmax_n", "scale", "lmin", "lmax", "vmax", "fpmax", "fvmax"]
MUSCLE_DYN = ["tau_act_s", "tau_deact_s", "tau_smooth"]

MUSCLES = [
    NAME, Column("tendon", "str"), Column("side", "str"), Column("group", "str"), VARIANTS,
    Column("fmax_n", "positive", "gainprm", 2), Column("scale", "positive", "gainprm", 3),
    Column("range_lo", "positive", "gainprm", 0), Column("range_hi", "positive", "gainprm", 1),
    Column("lmin", "positive", "gainprm", 4), Column("lmax", "positive", "gainprm", 5),
    Column("vmax", "positive", "gainprm", 6), Column("fpmax", "nonneg", "gainprm", 7),
    Column("fvmax", "nonneg", "gainprm", 8),
    Column("tau_act_s", "positive", "dynprm", 0), Column("tau_deact_s", "positive", "dynprm", 1),
    Column("tau_smooth", "nonneg", "dynprm", 2),
    Column("lengthrange_lo_m", "nonneg", "lengthrange", 0),
    Column("lengthrange_hi_m", "nonneg", "lengthrange", 1),
    # Reserved for OpenSim architecture (filled by the OpenSim importer / calibration).
    Column("optimal_fiber_length_m", "float?"), Column("tendon_slack_length_m", "float?"),
    Column("pennation_angle_rad", "float?"),
    Column("tendon_width_m", "nonneg"), _vec("tendon_rgba", "rgba", 4),
]

PATH_POINTS = [
    Column("muscle", "str"), Column("point", "int"), Column("site", "str"), BODY,
    *[Column(f"{axis}_m", "float", "pos", i) for i, axis in enumerate("xyz")],
    _vec("site_size_m", "size", 3), _vec("site_rgba", "rgba", 4), Column("site_group", "int", "group"),
]

WRAPPING = [
    Column("muscle", "str"), Column("after_point", "int"), Column("geom", "str"),
    Column("side_site", "ref"),
]

# Bodies whose inertia ``--inertia computed`` takes from a flesh envelope around their bone
# meshes (workbench.build.inertia); optional: a specs folder without the file has none.
INERTIA = [
    BODY, Column("method", "str"), Column("meshes", "ref"),
    Column("density_kg_m3", "positive"), Column("expansion", "positive"),
    Column("radial_scale", "positive"), Column("axial_scale", "positive"),
    Column("offset_m", "nonneg"), Column("basis", "ref"),
]

# Joint couplings (MuJoCo joint equality constraints): joint1 = polynomial of joint2 (both at
# their zero reference), e.g. an OpenSim coordinate-coupled knee translation. Optional.
EQUALITIES = [
    NAME, VARIANTS, Column("joint1", "str", "name1"), Column("joint2", "str", "name2"),
    *[Column(f"poly{k}", "float") for k in range(5)],
    _vec("solref", "solref", 2), _vec("solimp", "solimp", 5),
]

SPEC_TABLES = {
    "bodies": BODIES, "joints": JOINTS, "geoms": GEOMS, "sites": SITES,
    "cameras": CAMERAS, "lights": LIGHTS, "sensors": SENSORS, "motors": MOTORS,
    "inertia": INERTIA, "equalities": EQUALITIES,
}
OPTIONAL_TABLES = {"inertia", "equalities"}
MUSCLE_TABLES = {"muscles": MUSCLES, "path_points": PATH_POINTS, "wrapping": WRAPPING}

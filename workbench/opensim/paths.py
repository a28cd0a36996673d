"""OpenSim muscle paths as MuJoCo spatial tendons and muscles (used by ``osim_import``).

Path points become sites on their base bodies (a point on an offset frame is
moved onto the frame's body). A path wrap (OpenSim: an object and a range of
path points) goes between the two consecutive points of its range whose
straight segment passes closest to the wrap object at the default pose. Several
wraps on one segment are kept in OpenSim's order as a MuJoCo wrapping chain
(consecutive wrap geoms, each with its side site; MuJoCo 4).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from workbench.opensim.joints import pose, xyz_body_fixed
from workbench.opensim.moving_points import moving_site
from workbench.osim_files import vec3

DEFAULT_TIME_CONSTANTS_S = (0.01, 0.04)  # MuJoCo's, where a muscle type has none
# MuJoCo's default muscle curve (operating range in L0, force-length and -velocity shape);
# the calibrator's architecture path replaces ``range`` from the architecture columns.
MUJOCO_MUSCLE = {"range": [0.75, 1.05], "scale": 200.0, "lmin": 0.5, "lmax": 1.6, "vmax": 1.5,
                 "fpmax": 1.3, "fvmax": 1.2}




def _property(component, name: str, opensim) -> float | None:
    if not component.hasProperty(name):
        return None
    return float(opensim.PropertyHelper.getValueDouble(component.getPropertyByName(name)))


def _point_site(converter, muscle_name: str, point, index: int) -> tuple[str, np.ndarray]:
    """Add the site of one path point; return its name and its ground position."""
    state = converter.state
    kind = point.getConcreteClassName()
    name = point.getName() or f"P{index + 1}"
    if not name.startswith(muscle_name):  # site names are global in MuJoCo
        name = f"{muscle_name}-{name}"
    if kind == "MovingPathPoint" and converter.moving_points == "slides":
        moving_site(converter, muscle_name, point, name)
        return name, vec3(point.getLocationInGround(state))
    if kind == "MovingPathPoint":
        converter.out.notes.append(f"muscle {muscle_name!r}, point {point.getName()!r}: moving "
                                   "path point fixed at its default-pose location (--moving-points "
                                   "slides carries it)")
    elif kind == "ConditionalPathPoint":
        converter.out.notes.append(f"muscle {muscle_name!r}, point {point.getName()!r}: "
                                   "conditional path point kept on at every pose")
    frame = point.getParentFrame()
    transform = frame.findTransformInBaseFrame()
    local = transform.shiftFrameStationToBase(point.getLocation(state))
    body = frame.findBaseFrame().getName()
    converter.bodies[body].add_site(name=name, pos=vec3(local).tolist(), size=[0.003, 0, 0],
                                    group=3, rgba=[0.8, 0.2, 0.2, 1])
    ground = point.getLocationInGround(state)
    return name, vec3(ground)


def _segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    ab = b - a
    t = np.clip(np.dot(c - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(a + t * ab - c))


def _wrap_segments(converter, muscle, points: list[np.ndarray]) -> dict[int, list[tuple]]:
    """Segment index (after point k, 0-based) -> the wraps on it in OpenSim's order, each
    (wrap geom, side site, OpenSim wrap object), or ("", torus, object) for a torus's via
    point."""
    state, placed = converter.state, {}
    geoms = {g.name for g in converter.spec.geoms}
    sites = {s.name for s in converter.spec.sites}
    wraps = muscle.getGeometryPath().getWrapSet()
    for index in range(wraps.getSize()):
        wrap = wraps.get(index)
        name, obj = wrap.getWrapObjectName(), wrap.getWrapObject()
        if name not in geoms and name not in converter.tori:
            continue  # not represented (already noted): the path goes straight
        first = max(wrap.getStartPoint(), 1) - 1
        last = (len(points) if wrap.getEndPoint() < 1 else wrap.getEndPoint()) - 1
        centre = _wrap_centre(obj, state)
        candidates = range(first, max(first + 1, last))
        segment = min(candidates, key=lambda k: _segment_distance(points[k], points[k + 1], centre))
        if name in converter.tori:
            placed.setdefault(segment, []).append(("", name, obj))
            continue
        side = f"{name}_side" if f"{name}_side" in sites else ""
        placed.setdefault(segment, []).append((name, side, obj))
    return placed


def _wrap_centre(obj, state) -> np.ndarray:
    return vec3(obj.getFrame().findStationLocationInGround(state, obj.get_translation()))


def _parallel_cylinders(converter, objects, tolerance: float = 1e-6) -> bool:
    """Whether every wrap object is a cylinder and their axes are parallel at the default pose
    (what MuJoCo's wrapping chain requires)."""
    axes = []
    for obj in objects:
        if obj.getConcreteClassName() != "WrapCylinder":
            return False
        _, rotation = pose(obj.getFrame().getTransformInGround(converter.state))
        axes.append(rotation @ xyz_body_fixed(vec3(obj.get_xyz_body_rotation()))[:, 2])
    return all(np.linalg.norm(np.cross(axes[0], axis)) < tolerance for axis in axes[1:])


def _wrap_tendon(converter, muscle, tendon, sites: list[str], wraps: dict) -> None:
    """The tendon's path: each site, then the wraps of the segment after it in OpenSim's order
    (two or more geoms in a row make a MuJoCo wrapping chain, each with its side site; a torus
    goes through a via point at its centre)."""
    name = muscle.getName()
    for index, site in enumerate(sites):
        tendon.wrap_site(site)
        segment = wraps.get(index, [])
        chain = [(geom, obj) for geom, _, obj in segment if geom]
        if len(chain) > 1 and _parallel_cylinders(converter, [obj for _, obj in chain]):
            converter.out.notes.append(
                f"muscle {name!r}: wraps {', '.join(repr(g) for g, _ in chain)} share a segment: "
                "a MuJoCo wrapping chain, in OpenSim's order")
        elif len(chain) > 1:
            others = ", ".join(repr(g) for g, _ in chain[1:])
            verb = "wraps {} share" if len(chain) > 2 else "wrap {} shares"
            converter.out.notes.append(
                f"muscle {name!r}: {verb.format(others)} a segment with {chain[0][0]!r}; left out "
                "(MuJoCo's wrapping chain takes parallel cylinders only)")
            segment = [entry for entry in segment if not entry[0] or entry[0] == chain[0][0]]
        for geom, side, _ in segment:
            if geom:
                tendon.wrap_geom(geom, side)
                continue
            body, centre = converter.tori[side]  # a torus: through a via point at its centre
            via = f"{name}_{side}_via"
            converter.bodies[body].add_site(name=via, pos=centre.tolist(), size=[0.003, 0, 0],
                                            group=3, rgba=[0.8, 0.2, 0.2, 1])
            tendon.wrap_site(via)


def add_muscle(converter, muscle) -> None:
    """Sites, tendon and MuJoCo muscle for one OpenSim muscle; its architecture recorded."""
    opensim, spec = converter.opensim, converter.spec
    name = muscle.getName()
    path = muscle.getGeometryPath().getPathPointSet()
    sites, points = [], []
    for index in range(path.getSize()):
        site, ground = _point_site(converter, name, path.get(index), index)
        sites.append(site)
        points.append(ground)
    tendon = spec.add_tendon(name=f"{name}_tendon")
    tendon.width = 0.004
    _wrap_tendon(converter, muscle, tendon, sites, _wrap_segments(converter, muscle, points))
    activation = _property(muscle, "activation_time_constant", opensim)
    deactivation = _property(muscle, "deactivation_time_constant", opensim)
    if activation is None or deactivation is None:
        converter.out.notes.append(f"muscle {name!r}: no activation time constants; MuJoCo's "
                                   f"defaults {DEFAULT_TIME_CONSTANTS_S} s used")
        activation, deactivation = DEFAULT_TIME_CONSTANTS_S
    actuator = spec.add_actuator(name=name, target=tendon.name, trntype=mujoco.mjtTrn.mjTRN_TENDON)
    actuator.set_to_muscle(timeconst=[activation, deactivation], tausmooth=0.0,
                           force=float(muscle.getMaxIsometricForce()), **MUJOCO_MUSCLE)
    actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    actuator.ctrlrange = [0.0, 1.0]
    converter.out.architecture[name] = {
        "optimal_fiber_length_m": float(muscle.getOptimalFiberLength()),
        "tendon_slack_length_m": float(muscle.getTendonSlackLength()),
        "pennation_angle_rad": float(muscle.getPennationAngleAtOptimalFiberLength()),
        "fmax_n": float(muscle.getMaxIsometricForce()),
        "type": muscle.getConcreteClassName(),
    }
    if not math.isfinite(converter.out.architecture[name]["optimal_fiber_length_m"]):
        converter.out.notes.append(f"muscle {name!r}: no optimal fibre length")

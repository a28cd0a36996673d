"""Stand-ins for the OpenSim wrap objects that MuJoCo cannot wrap over: ellipsoids and tori.

MuJoCo wraps tendons over spheres and (infinite) cylinders only. An ellipsoid with semi-axes
``d`` (m, in its own frame) can stand in as a sphere or a cylinder along one of its axes, of a
radius between its semi-axes, or be left out; a torus (a ring the path runs through) as a via
point at its centre, as a sphere of its inner radius with the side site at the centre (MuJoCo's
inside wrapping: the path is pulled to within that radius of the centre, as through the ring's
hole), or left out. :func:`rule_stand_in` is the import's default (no measurement);
``stand_in_choice`` chooses among :func:`candidates` by the length error against OpenSim.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.kinematics import quat_matrix
from workbench.opensim.joints import axis_rotation

ELONGATED = 2.0  # by the rule, an ellipsoid this elongated is wrapped as a cylinder
ELLIPSOID, TORUS = "WrapEllipsoid", "WrapTorus"
# the turn that puts a MuJoCo cylinder's z axis onto the ellipsoid's x, y or z axis
_TURNS = {0: axis_rotation(np.array([0.0, 1.0, 0.0]), np.pi / 2),
          1: axis_rotation(np.array([1.0, 0.0, 0.0]), -np.pi / 2), 2: np.eye(3)}


@dataclass(frozen=True)
class StandIn:
    """What a wrap object becomes: ``kind`` ``sphere`` or ``cylinder`` (a MuJoCo wrap geom of
    ``radius_m``; a cylinder along the object's ``axis``, 0/1/2 = x/y/z, of half-length
    ``half_length_m``), ``ring`` (a sphere of ``radius_m`` whose side site is its centre: the
    path passes within that radius of it), ``via_point`` (a site at a torus's centre) or
    ``none`` (left out)."""

    kind: str
    radius_m: float = 0.0
    axis: int = 2
    half_length_m: float = 0.0

    def describe(self) -> str:
        if self.kind == "cylinder":
            return f"a cylinder of radius {self.radius_m:.4f} m along its {'xyz'[self.axis]} axis"
        if self.kind == "sphere":
            return f"a sphere of radius {self.radius_m:.4f} m"
        if self.kind == "ring":
            return (f"a sphere of its inner radius {self.radius_m:.4f} m wrapped from inside "
                    "(paths pass within it)")
        if self.kind == "via_point":
            return "a via point at its centre (paths pass through the ring)"
        return "nothing: left out, paths through it go straight"

    def geom(self, quat: list[float]) -> tuple[int, list[float], np.ndarray]:
        """MuJoCo geom type, size and orientation (rotation matrix in the body frame) for an
        object whose own frame has orientation ``quat`` in the body."""
        rotation = quat_matrix(np.asarray(quat, float))
        if self.kind == "cylinder":
            return (mujoco.mjtGeom.mjGEOM_CYLINDER, [self.radius_m, self.half_length_m, 0.0],
                    rotation @ _TURNS[self.axis])
        return mujoco.mjtGeom.mjGEOM_SPHERE, [self.radius_m, 0.0, 0.0], rotation

    def side_axis(self, quadrant_axis: int) -> bool:
        """Whether a quadrant about the object's ``quadrant_axis`` can pick a side of this
        stand-in (not along a cylinder's own axis, where MuJoCo projects it onto the centre)."""
        return not (self.kind == "cylinder" and quadrant_axis == self.axis)


def _radius(value) -> float:
    return round(float(value), 9)  # so equal radii reached by different means compare equal


def rule_stand_in(kind: str, dimensions: np.ndarray | None = None,
                  torus_via_points: bool = False) -> StandIn:
    """The default without measurement: an elongated ellipsoid (longest semi-axis >= 2 x the
    middle one) becomes a cylinder along its long axis with the mean of the other two as radius,
    a rounder one a sphere of the mean semi-axis; a torus is left out (or a via point)."""
    if kind == TORUS:
        return StandIn("via_point" if torus_via_points else "none")
    dimensions = np.asarray(dimensions, float)
    order = np.argsort(dimensions)[::-1]
    if dimensions[order[0]] >= ELONGATED * dimensions[order[1]]:
        return StandIn("cylinder", _radius(dimensions[order[1:]].mean()), int(order[0]),
                       float(dimensions[order[0]]))
    return StandIn("sphere", _radius(dimensions.mean()))


def candidates(kind: str, dimensions: np.ndarray | None = None) -> list[StandIn]:
    """Every stand-in tried for one object. A torus (``dimensions``: inner and outer radius,
    m): left out, a via point or a ring of its inner radius. An ellipsoid:
    left out; a sphere of its smallest, mean or largest semi-axis; a cylinder along each axis
    of the smallest, mean or largest of the other two semi-axes (duplicates dropped)."""
    if kind == TORUS:
        return [StandIn("none"), StandIn("via_point"), StandIn("ring", _radius(dimensions[0]))]
    dimensions = np.asarray(dimensions, float)
    found = [StandIn("none")]
    for radius in (dimensions.min(), dimensions.mean(), dimensions.max()):
        found.append(StandIn("sphere", _radius(radius)))
    for axis in range(3):
        others = np.delete(dimensions, axis)
        for radius in (others.min(), others.mean(), others.max()):
            found.append(StandIn("cylinder", _radius(radius), axis,
                                 float(dimensions[axis])))
    return list(dict.fromkeys(found))

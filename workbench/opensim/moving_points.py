"""OpenSim moving path points (a point whose x, y and z in its frame are functions of
coordinates) as MuJoCo sites that move: ``ostrich-import osim --moving-points slides``.

The site sits on a small carrier body of its own, placed where the point is with every
coordinate at 0 (MuJoCo's reference pose; a locked coordinate at its locked value), and carried
along the frame's x, y and z axes by up to three slide joints, each tied to the coordinate that
moves it by a joint equality: slide = f(q) - f(0), exactly for a LinearFunction, else the quartic
fitted over the coordinate's range, or over the range given motions cover (``fit_ranges``: a
spline with a kink fits far better there), its largest error there noted. The carrier adds joints to the
model (its clips need them), so the default (``fixed``) keeps a moving point where the default
pose puts it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from workbench.opensim.joints import add_joint_coupling, polynomial_range, pose, quartic
from workbench.osim_files import vec3

CARRIER_MASS_KG = 1e-6
"""A carrier's mass (and 1e-12 kg m^2 inertia): MuJoCo needs some on a body that moves."""


def moving_site(converter, muscle_name: str, point, name: str) -> None:
    """The site ``name`` of the MovingPathPoint ``point`` on a carrier body (module docstring)."""
    opensim = converter.opensim
    moving = opensim.MovingPathPoint.safeDownCast(point)
    frame = point.getParentFrame()
    transform = frame.findTransformInBaseFrame()
    _, rotation = pose(transform)
    axes = []
    for axis, function, has, coordinate in (
            (0, moving.get_x_location(), moving.hasXCoordinate, moving.getXCoordinate),
            (1, moving.get_y_location(), moving.hasYCoordinate, moving.getYCoordinate),
            (2, moving.get_z_location(), moving.hasZCoordinate, moving.getZCoordinate)):
        coordinate_name = coordinate().getName() if has() else None
        at = converter.locked.get(coordinate_name, 0.0)
        axes.append((axis, function, coordinate_name, float(function.calcValue(opensim.Vector(1, at)))))
    rest = opensim.Vec3(*[value for *_, value in axes])
    carrier = converter.bodies[frame.findBaseFrame().getName()].add_body(
        name=f"{name}_carrier", pos=vec3(transform.shiftFrameStationToBase(rest)).tolist())
    carrier.mass, carrier.inertia, carrier.explicitinertial = CARRIER_MASS_KG, [1e-12] * 3, True
    fits = []
    for axis, function, coordinate, value in axes:
        if coordinate is None or coordinate not in converter.out.coordinates:
            continue  # no coordinate, or a locked one: the point stays put along this axis
        coefficients, error = quartic(function, opensim, *converter.fit_range(coordinate))
        coefficients[0] -= value
        fits.append(error)
        _coupled_slide(converter, carrier, f"{name}_{'xyz'[axis]}", rotation[:, axis], coordinate,
                       coefficients)
    carrier.add_site(name=name, pos=[0.0, 0.0, 0.0], size=[0.003, 0, 0], group=3,
                     rgba=[0.8, 0.2, 0.2, 1])
    how = "exact (linear)" if max(fits, default=0.0) == 0.0 else \
        f"fitted by quartics, largest error {max(fits):.2e} m" + (
            " over the motions' range" if converter.fit_ranges else "")
    converter.out.notes.append(f"muscle {muscle_name!r}, point {point.getName()!r}: moving path "
                               f"point carried by {len(fits)} slide(s) coupled to its coordinates; "
                               f"{how}")


def _coupled_slide(converter, carrier, joint: str, axis: np.ndarray, coordinate: str,
                   coefficients: np.ndarray) -> None:
    carrier.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis.tolist(),
                      range=polynomial_range(coefficients, *converter.ranges[coordinate]))
    add_joint_coupling(converter.spec, f"{joint}_coupling", joint, coordinate, coefficients)

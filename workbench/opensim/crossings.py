"""Which coordinates an OpenSim muscle's path can depend on, from the model's structure.

A muscle's length changes with a coordinate only where the coordinate moves one of its path's
bodies relative to another: the coordinate belongs to a joint on the tree path between two of
the bodies its points and wrap objects sit on, or it moves a moving path point, or a coordinate
coupler ties it to such a coordinate. For any other coordinate OpenSim's moment arm is zero up
to its numerical differentiation's noise (under 1e-9 m on Rankin's ostrich), so a validation need
not ask OpenSim for it, the costliest call of a validation (a quarter of a millisecond each).

The sets are a superset of what a pose can reach: a conditional path point counts in every pose
and a coupling counts both ways.
"""

from __future__ import annotations

from workbench.osim_files import quiet_opensim


def _base(frame) -> str:
    return frame.findBaseFrame().getName()


def _joint_chains(osim_model) -> dict[str, list[tuple[str, list[str]]]]:
    """Per body, the joints from it down to ground: (the joint's child body, its coordinates)."""
    parent, coordinates = {}, {}
    for joint in osim_model.getJointSet():
        child = _base(joint.getChildFrame())
        parent[child] = _base(joint.getParentFrame())
        coordinates[child] = [joint.get_coordinates(i).getName()
                              for i in range(joint.numCoordinates())]
    chains = {}
    for body in [*parent, osim_model.getGround().getName()]:
        chain, at = [], body
        while at in parent and len(chain) <= len(parent):  # a loop in the tree stops here
            chain.append((at, coordinates[at]))
            at = parent[at]
        chains[body] = chain
    return chains


def _path_parts(muscle) -> tuple[set[str], set[str]]:
    """The bodies a muscle's path points and wrap objects sit on, and its moving points'
    coordinates."""
    opensim = quiet_opensim()
    path = muscle.getGeometryPath()
    points, wraps = path.getPathPointSet(), path.getWrapSet()
    bodies, moved = set(), set()
    for index in range(points.getSize()):
        point = points.get(index)
        bodies.add(_base(point.getParentFrame()))
        moving = opensim.MovingPathPoint.safeDownCast(point)
        if moving is not None:
            for has, get in ((moving.hasXCoordinate, moving.getXCoordinate),
                             (moving.hasYCoordinate, moving.getYCoordinate),
                             (moving.hasZCoordinate, moving.getZCoordinate)):
                if has():
                    moved.add(get().getName())
    for index in range(wraps.getSize()):
        bodies.add(_base(wraps.get(index).getWrapObject().getFrame()))
    return bodies, moved


def _couplings(osim_model) -> list[set[str]]:
    """Each coordinate coupler's coordinates (dependent and independent) as one set."""
    opensim, groups = quiet_opensim(), []
    for constraint in osim_model.getConstraintSet():
        coupler = opensim.CoordinateCouplerConstraint.safeDownCast(constraint)
        if coupler is None:
            continue
        names = coupler.getIndependentCoordinateNames()
        groups.append({coupler.getDependentCoordinateName(),
                       *(names.get(i) for i in range(names.getSize()))})
    return groups


def crossed_coordinates(osim_model) -> dict[str, set[str]]:
    """Per muscle name, the names of the coordinates its path can depend on (module docstring)."""
    chains, couplings = _joint_chains(osim_model), _couplings(osim_model)
    crossed = {}
    for muscle in osim_model.getMuscles():
        bodies, names = _path_parts(muscle)
        joints = [{child for child, _ in chains.get(body, [])} for body in bodies]
        between = set().union(*joints) - set.intersection(*joints) if joints else set()
        for body in bodies:
            names.update(name for child, coords in chains.get(body, []) if child in between
                         for name in coords)
        while True:  # a coupler ties its coordinates together, either way
            more = set().union(*(group for group in couplings if group & names)) - names
            if not more:
                break
            names |= more
        crossed[muscle.getName()] = names
    return crossed


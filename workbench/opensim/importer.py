"""An OpenSim 4 model as a ``mujoco.MjSpec`` (``ostrich-import osim``), through OpenSim itself.

Construction, exact where MuJoCo has the same element:

- frames: each MuJoCo body frame is its OpenSim body's frame; gravity is
  OpenSim's vector (y up stays y up), so every position converts unchanged;
- joints: a CustomJoint's coordinate-driven translations become slide joints,
  then its rotations hinge joints (in OpenSim's order, body-fixed, about the
  joint's child frame); each joint is named after its coordinate, with the
  coordinate's range (``limited`` when OpenSim clamps it). PinJoint, SliderJoint
  and WeldJoint are CustomJoints with fewer axes. Constant translations and a
  constant rotation before the first driven one go into the body's placement;
- bodies: mass, centre of mass and the full inertia tensor (as principal
  moments and axes); markers become sites;
- muscles (any OpenSim Muscle: Millard2012, Thelen2003, ...): a spatial tendon
  through a site per path point and a MuJoCo muscle with the max isometric
  force and the activation/deactivation time constants; the architecture
  (optimal fibre and tendon slack lengths, pennation) is returned for the
  tables' architecture columns;
- wrap objects: cylinders and spheres as MuJoCo wrap geoms, with a side site
  for a quadrant; each path wrap goes on the segment of its range whose straight
  line passes closest to the object at the default pose.

Approximated, one note per element: ellipsoids and tori, by a stand-in MuJoCo can wrap over
(``wrap_stand_ins``: by a rule, or as given, e.g. chosen by ``stand_in_choice``; a quadrant's
side site lies along the quadrant's axis of the object's own frame),
moving path points (fixed where they are at the default pose, or carried by coupled slides:
``moving_points``), conditional path points (always on); a coordinate function that is not
linear (a coupled knee's spline) or a CoordinateCouplerConstraint's becomes a joint equality
with a fitted quartic, its largest error noted (``joints``). CoordinateActuators become motors.
Not represented, one note per element: other forces, inactive wrap objects, other constraints,
display geometry; a function of two coordinates is refused by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from workbench.build.inertia import SegmentInertia
from workbench.build.spec_rows import UnsupportedModelError
from workbench.errors import WorkbenchError
from workbench.kinematics import quat_matrix
from workbench.opensim.joints import (
    Axis,
    add_joint_coupling,
    coupler,
    polynomial_range,
    pose,
    rotation_frames,
    transform_axes,
    xyz_body_fixed,
)
from workbench.opensim.paths import add_muscle
from workbench.opensim.wrap_stand_ins import ELLIPSOID, TORUS, StandIn, rule_stand_in
from workbench.osim_files import load_osim, tensor, vec3

SIDE_SITE_DISTANCE = 1.5  # side sites sit this many radii from the wrap axis
WRAP_GROUP, MARKER_GROUP = 5, 4


@dataclass
class OsimModel:
    """A converted model: the spec, the muscles' architecture and the notes."""

    spec: mujoco.MjSpec
    architecture: dict[str, dict[str, float]] = field(default_factory=dict)
    coordinates: dict[str, str] = field(default_factory=dict)  # coordinate -> MuJoCo joint
    notes: list[str] = field(default_factory=list)




def _quat(matrix: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(matrix, float).ravel())
    return quat.tolist()






class _Converter:
    def __init__(self, path: Path | str, torus_via_points: bool = False,
                 moving_points: str = "fixed", stand_ins: dict | None = None,
                 fit_ranges: dict | None = None):
        import opensim

        self.opensim = opensim
        self.model = load_osim(path)
        self.state = self.model.initSystem()
        self.spec = mujoco.MjSpec()
        self.spec.modelname = self.model.getName()
        self.spec.compiler.degree = False
        self.spec.compiler.balanceinertia = True
        self.spec.option.gravity = vec3(self.model.getGravity()).tolist()
        self.bodies = {"ground": self.spec.worldbody}
        self.out = OsimModel(self.spec)
        self.tori: dict[str, tuple[str, np.ndarray]] = {}  # torus -> (body, centre)
        self.torus_via_points, self.moving_points = torus_via_points, moving_points
        self.stand_ins = stand_ins or {}  # wrap object -> (StandIn, why it was chosen)
        self.fit_ranges = fit_ranges or {}  # coordinate -> (low, high) a moving point is fitted
        self.locked = {c.getName(): float(c.getDefaultValue()) for c in self.model.getCoordinateSet()
                       if c.get_locked()}
        self.ranges = {c.getName(): (c.getRangeMin(), c.getRangeMax())
                       for c in self.model.getCoordinateSet()}
        for name, value in self.locked.items():
            self.out.notes.append(f"coordinate {name!r}: locked in OpenSim at {value:g}; built in "
                                  "as a fixed offset (no MuJoCo joint)")

    def fit_range(self, coordinate: str) -> tuple[float, float]:
        """Where a moving point's function of ``coordinate`` is fitted (rad or m)."""
        return self.fit_ranges.get(coordinate, self.ranges[coordinate])

    def convert(self) -> OsimModel:
        for joint in self._joints_parent_first():
            self.add_body(joint)
        for body in self.model.getBodySet():
            self.add_wrap_objects(body)
            if body.getPropertyByName("attached_geometry").size():
                self.out.notes.append(f"body {body.getName()!r}: display geometry not imported")
        for marker in self.model.getMarkerSet():
            self.add_marker(marker)
        self.add_side_camera()
        self.add_muscles()
        self.note_unrepresented()
        orphans = [e.name2 for e in self.spec.equalities if e.name2 not in self.out.coordinates]
        if orphans:
            raise UnsupportedModelError(f"coordinate {orphans[0]!r} drives only coupled axes; "
                                        "it needs an identity axis somewhere to be a MuJoCo joint")
        return self.out

    def _joints_parent_first(self) -> list:
        joints = list(self.model.getJointSet())
        ordered, placed = [], {"ground"}
        while joints:
            ready = [j for j in joints if j.getParentFrame().findBaseFrame().getName() in placed]
            if not ready:
                raise UnsupportedModelError("joints do not form a tree from ground: "
                                            + ", ".join(j.getName() for j in joints))
            for joint in ready:
                ordered.append(joint)
                placed.add(joint.getChildFrame().findBaseFrame().getName())
                joints.remove(joint)
        return ordered

    def add_body(self, joint) -> None:
        parent_pos, parent_rot = pose(joint.getParentFrame().findTransformInBaseFrame())
        child_pos, child_rot = pose(joint.getChildFrame().findTransformInBaseFrame())
        axes = transform_axes(joint, self.opensim, self.locked, self.ranges)
        offset = sum((a.value * a.axis for a in axes if a.kind == "translation"
                      and (a.coordinate is None or a.polynomial is not None)), np.zeros(3))
        rotations = [a for a in axes if a.kind == "rotation"]
        leading, trailing, turned = rotation_frames(rotations)
        # Constant rotations fold into the frames: F' = F R_leading, C'^-1 = R_trailing C^-1.
        frame_rot, child_rot = parent_rot @ leading, child_rot @ trailing.T
        rot = frame_rot @ child_rot.T  # the body's orientation in its parent at q = 0
        pos = parent_pos + parent_rot @ offset - rot @ child_pos
        child = joint.getChildFrame().findBaseFrame()
        body = self.bodies[joint.getParentFrame().findBaseFrame().getName()].add_body(
            name=child.getName(), pos=pos.tolist(), quat=_quat(rot))
        self.bodies[child.getName()] = body
        self.set_inertia(body, self.opensim.Body.safeDownCast(child))
        for item in axes:  # slides first: OpenSim translates in F, then rotates
            if item.kind == "translation" and item.coordinate is not None:
                self.add_joint(body, joint, item, child_pos, child_rot @ leading.T @ item.axis)
        for item, axis in zip(rotations, turned):  # each axis in the frame the ones before
            if axis is not None:                      # turned (see rotation_frames)
                self.add_joint(body, joint, item, child_pos, child_rot @ axis)

    def add_joint(self, body, joint, item: Axis, anchor, axis) -> None:
        if item.polynomial is not None:
            return self.add_coupled_joint(body, joint, item, anchor, axis)
        coordinate = self.model.getCoordinateSet().get(item.coordinate)
        kind = mujoco.mjtJoint.mjJNT_HINGE if item.kind == "rotation" else mujoco.mjtJoint.mjJNT_SLIDE
        lo, hi = coordinate.getRangeMin(), coordinate.getRangeMax()
        mj = body.add_joint(name=item.coordinate, type=kind, pos=np.asarray(anchor).tolist(),
                            axis=np.asarray(axis).tolist(), range=[lo, hi])
        mj.limited = mujoco.mjtLimited.mjLIMITED_TRUE if coordinate.get_clamped() \
            else mujoco.mjtLimited.mjLIMITED_FALSE
        self.out.coordinates[item.coordinate] = item.coordinate
        if coordinate.getDefaultValue() != 0.0:
            self.out.notes.append(f"coordinate {item.coordinate!r}: default value "
                                  f"{coordinate.getDefaultValue():g} not kept (MuJoCo starts at 0)")

    def add_coupled_joint(self, body, joint, item: Axis, anchor, axis) -> None:
        """A joint for a coupled axis, tied to its coordinate's joint by a joint equality."""
        kind = mujoco.mjtJoint.mjJNT_HINGE if item.kind == "rotation" else mujoco.mjtJoint.mjJNT_SLIDE
        name = f"{joint.getName()}_{item.name}"
        body.add_joint(name=name, type=kind, pos=np.asarray(anchor).tolist(),
                       axis=np.asarray(axis).tolist(),
                       range=polynomial_range(item.polynomial, *self.ranges[item.coordinate]))
        add_joint_coupling(self.spec, f"{name}_coupling", name, item.coordinate, item.polynomial)
        how = "exact (linear)" if item.fit_error == 0.0 else \
            f"fitted by a quartic, largest error {item.fit_error:.2e}"
        self.out.notes.append(f"joint {joint.getName()!r}, {item.name}: coupled to "
                              f"{item.coordinate!r} by joint {name!r} and a joint equality; {how}")

    def set_inertia(self, body, source) -> None:
        inertia = source.getInertia()
        moments, products = vec3(inertia.getMoments()), vec3(inertia.getProducts())
        row = dict(zip([f"inertia_{a}_kg_m2" for a in ("xx", "yy", "zz", "xy", "xz", "yz")],
                       [*moments, *products]))
        principal, quat = SegmentInertia(source.getMass(), vec3(source.getMassCenter()),
                                         tensor(row)).principal()
        body.mass, body.ipos = float(source.getMass()), vec3(source.getMassCenter()).tolist()
        body.inertia, body.iquat = np.maximum(principal, 1e-12).tolist(), quat.tolist()
        body.explicitinertial = True

    def add_wrap_objects(self, body) -> None:
        holder = self.bodies[body.getName()]
        for wrap in body.getWrapObjectSet():
            kind, name = wrap.getConcreteClassName(), wrap.getName()
            if not wrap.get_active():
                self.out.notes.append(f"wrap {name!r}: inactive in OpenSim; left out")
                continue
            pos = vec3(wrap.get_translation()).tolist()
            quat = _quat(xyz_body_fixed(vec3(wrap.get_xyz_body_rotation())))
            if kind == "WrapCylinder":
                cylinder = self.opensim.WrapCylinder.safeDownCast(wrap)
                stand_in = StandIn("cylinder", cylinder.get_radius(), 2, cylinder.get_length() / 2)
            elif kind == "WrapSphere":
                stand_in = StandIn("sphere", self.opensim.WrapSphere.safeDownCast(wrap).get_radius())
            elif kind in (ELLIPSOID, TORUS):
                stand_in = self.stand_in(wrap, kind, name)
            else:
                self.out.notes.append(f"wrap {name!r}: {kind} not represented; paths through it "
                                      "go straight")
                continue
            if stand_in.kind == "via_point":
                self.tori[name] = (body.getName(), np.asarray(pos))
            if stand_in.kind in ("via_point", "none"):
                continue
            shape, size, rotation = stand_in.geom(quat)
            holder.add_geom(name=name, type=shape, size=size, pos=pos, quat=_quat(rotation),
                            contype=0, conaffinity=0, group=WRAP_GROUP, rgba=[0, 0, 0.8, 0.5])
            if stand_in.kind == "ring":  # the side site at the centre: MuJoCo's inside wrapping
                holder.add_site(name=f"{name}_side", pos=pos, size=[0.002, 0, 0], group=WRAP_GROUP)
                continue
            self.add_side_site(holder, name, wrap.get_quadrant(), pos, quat, size[0],
                               stand_in.side_axis)

    def stand_in(self, wrap, kind: str, name: str) -> StandIn:
        """The given stand-in of an ellipsoid or torus, else the rule's; noted."""
        what = "WrapTorus"
        torus = self.opensim.WrapTorus.safeDownCast(wrap)
        dimensions = None if torus is None else np.array([torus.get_inner_radius(),
                                                          torus.get_outer_radius()])
        if kind == ELLIPSOID:
            dimensions = vec3(self.opensim.WrapEllipsoid.safeDownCast(wrap).get_dimensions())
            what = f"ellipsoid {dimensions.round(4).tolist()}"
        given = self.stand_ins.get(name)
        stand_in, reason = given if given else (
            rule_stand_in(kind, dimensions, self.torus_via_points), "")
        self.out.notes.append(f"wrap {name!r}: {what} approximated by {stand_in.describe()}"
                              + (f"; {reason}" if reason else ""))
        return stand_in

    def add_side_site(self, holder, name: str, quadrant: str, pos, quat, radius: float,
                      usable=lambda axis: True) -> None:
        """A side site ``SIDE_SITE_DISTANCE`` radii from the object's centre along the
        quadrant's axis of the object's own frame (orientation ``quat``), where ``usable``."""
        quadrant = quadrant.strip().lower()
        if quadrant in ("", "all") or not usable("xyz".index(quadrant[-1])):
            return
        sign = -1.0 if quadrant.startswith("-") else 1.0
        local = np.zeros(3)
        local["xyz".index(quadrant[-1])] = sign * SIDE_SITE_DISTANCE * radius
        site_pos = np.asarray(pos) + quat_matrix(quat) @ local
        holder.add_site(name=f"{name}_side", pos=site_pos.tolist(), size=[0.002, 0, 0],
                        group=WRAP_GROUP)

    def add_side_camera(self, distance_m: float = 3.5) -> None:
        """Camera ``side`` on the root body, following its centre of mass from ``distance_m``
        to the model's right (forward x cross up), upright against gravity (OpenSim: from +z)."""
        root = self.spec.worldbody.first_body()
        gravity = np.asarray(self.spec.option.gravity, float)
        if root is None or not np.linalg.norm(gravity):
            return
        up = -gravity / np.linalg.norm(gravity)
        forward = np.array([1.0, 0.0, 0.0]) - up[0] * up
        if np.linalg.norm(forward) < 1e-9:
            forward = np.array([0.0, 1.0, 0.0]) - up[1] * up
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, up)
        world = quat_matrix(np.asarray(root.quat, float)).T  # world to root-body frame
        root.add_camera(name="side", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                        pos=world @ (distance_m * right + 0.2 * up),
                        quat=_quat(world @ np.column_stack([forward, up, right])))

    def add_marker(self, marker) -> None:
        frame = marker.getParentFrame()
        pos, rot = pose(frame.findTransformInBaseFrame())
        location = pos + rot @ vec3(marker.get_location())
        self.bodies[frame.findBaseFrame().getName()].add_site(
            name=marker.getName(), pos=location.tolist(), size=[0.01, 0, 0], group=MARKER_GROUP,
            rgba=[1, 0.5, 0, 1])

    def note_unrepresented(self) -> None:
        muscles = {m.getName() for m in self.model.getMuscles()}
        for force in self.model.getForceSet():
            if force.getConcreteClassName() == "CoordinateActuator":
                self.add_motor(self.opensim.CoordinateActuator.safeDownCast(force))
            elif force.getName() not in muscles:
                self.out.notes.append(f"force {force.getName()!r} ({force.getConcreteClassName()}) "
                                      "not represented")
        for constraint in self.model.getConstraintSet():
            if constraint.getConcreteClassName() == "CoordinateCouplerConstraint" \
                    and constraint.get_isEnforced():
                self.add_coupler(self.opensim.CoordinateCouplerConstraint.safeDownCast(constraint))
                continue
            self.out.notes.append(f"constraint {constraint.getName()!r} "
                                  f"({constraint.getConcreteClassName()}) not represented")

    def add_coupler(self, constraint) -> None:
        """A CoordinateCouplerConstraint as a joint equality between the two coordinates'
        joints (MuJoCo's starts them at 0, so its constant term is f(0))."""
        dependent, independent, coefficients, error = coupler(constraint, self.opensim, self.ranges)
        absent = [n for n in (dependent, independent) if n not in self.out.coordinates]
        if absent:
            self.out.notes.append(f"constraint {constraint.getName()!r}: coordinate {absent[0]!r} "
                                  "has no MuJoCo joint (locked); not represented")
            return
        add_joint_coupling(self.spec, constraint.getName(), dependent, independent, coefficients)
        how = "exact (linear)" if error == 0.0 else f"fitted by a quartic, largest error {error:.2e}"
        self.out.notes.append(f"constraint {constraint.getName()!r}: {dependent} = f({independent}) "
                              f"by a joint equality; {how}")

    def add_motor(self, actuator) -> None:
        """A CoordinateActuator: a MuJoCo motor on the coordinate's joint, gear = optimal force."""
        coordinate = actuator.get_coordinate()
        if coordinate not in self.out.coordinates:
            self.out.notes.append(f"force {actuator.getName()!r}: coordinate {coordinate!r} has "
                                  "no MuJoCo joint (locked); not represented")
            return
        motor = self.spec.add_actuator(name=actuator.getName(), target=coordinate,
                                       trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.gear = [actuator.getOptimalForce(), 0, 0, 0, 0, 0]
        low, high = actuator.getMinControl(), actuator.getMaxControl()
        if np.isfinite(low) and np.isfinite(high):
            motor.ctrllimited, motor.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [low, high]
        else:
            motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    def add_muscles(self) -> None:
        for muscle in self.model.getMuscles():
            add_muscle(self, muscle)


def osim_to_spec(path: Path | str, torus_via_points: bool = False,
                 moving_points: str = "fixed", stand_ins: dict | None = None,
                 fit_ranges: dict | None = None) -> OsimModel:
    """Convert the OpenSim model at ``path`` (see the module docstring). A torus (an ansa the
    path runs through) is left out (the path goes straight), or with ``torus_via_points``
    replaced by a via point at its centre; on Rankin et al.'s ostrich leaving it out is closer
    to OpenSim (ILFBp 14 vs 56 mm RMS over the walk). ``moving_points``: ``fixed`` (each moving
    path point where the default pose puts it) or ``slides`` (carried, ``opensim.moving_points``).
    ``stand_ins``: wrap object name -> (``StandIn``, reason noted) for ellipsoids and tori,
    overriding the rule (``opensim.wrap_stand_ins``; chosen by ``opensim.stand_in_choice``).
    ``fit_ranges``: coordinate -> (low, high), where moving points' functions are fitted."""
    if moving_points not in ("fixed", "slides"):
        raise WorkbenchError(f"--moving-points {moving_points}: use fixed or slides")
    return _Converter(path, torus_via_points, moving_points, stand_ins,
                      fit_ranges).convert()


def set_length_ranges(spec: mujoco.MjSpec, samples: int = 2000, seed: int = 0) -> None:
    """Each muscle's ``lengthrange``: the shortest and longest tendon length (m) over the zero
    pose and ``samples`` random poses, each joint uniform in its range (clipped to ±π; slides of
    a free root held at 0). MuJoCo's own search is left off (it does not settle on such models)."""
    mode = spec.compiler.LRopt.mode
    spec.compiler.LRopt.mode = mujoco.mjtLRMode.mjLRMODE_NONE
    model = spec.compile()
    spec.compiler.LRopt.mode = mode  # with lengthrange set, MuJoCo keeps it (useexisting)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    low = np.clip(model.jnt_range[:, 0], -np.pi, np.pi)
    high = np.clip(model.jnt_range[:, 1], -np.pi, np.pi)
    angular = model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
    lengths = np.empty((samples + 1, model.ntendon))
    for k in range(samples + 1):
        data.qpos[:] = 0.0
        if k:
            data.qpos[model.jnt_qposadr] = np.where(angular, rng.uniform(low, high), 0.0)
        mujoco.mj_fwdPosition(model, data)
        lengths[k] = data.ten_length
    for actuator in spec.actuators:
        if actuator.trntype == mujoco.mjtTrn.mjTRN_TENDON:
            tendon = model.tendon(actuator.target).id
            actuator.lengthrange = [float(lengths[:, tendon].min()), float(lengths[:, tendon].max())]

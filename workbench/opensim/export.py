"""A built MuJoCo model as an OpenSim 4 model (``ostrich-export osim``), through the opensim API.

Frames stay MuJoCo's (z up; gravity along −z). Each body's joints become one
CustomJoint from its parent: slides as driven translations, hinges as driven
rotations in MuJoCo's order (both body-fixed sequences, as the importer reads
them back), about the joints' common anchor; a body without joints is welded.
Mass, centre of mass and the full inertia tensor are the compiled model's.
Each muscle becomes a Millard2012EquilibriumMuscle with a rigid tendon
(MuJoCo's muscle has none) through the same sites; its optimal fibre length and
tendon slack length are the architecture columns where the table has them,
otherwise MuJoCo's own: L0 = (lengthrange span) / (range span) and
LT = lengthrange_lo − range_lo · L0, so that the fibre spans the same range of
L0 in both. Wrap cylinders (1 m long: MuJoCo's are infinite) and spheres keep
their size; a side site becomes quadrant +x of a copy of the object turned about its
centre so that x points at the site. MuJoCo and OpenSim apply a preferred side by different
rules (``workbench.opensim.wrap_rules``), so for a cylinder between two path points the copy is
turned further where OpenSim then follows MuJoCo's lengths better over 2,000 random poses
within the joint limits; each such turn is named in a note. Activation and deactivation times
carry over.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from workbench.build.spec_rows import UnsupportedModelError
from workbench.kinematics import quat_matrix
from workbench.opensim.export_paths import add_motor, add_muscle
from workbench.osim_files import quiet_opensim

CYLINDER_LENGTH_M = 1.0


def _name(model, kind, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index)


def _euler_xyz(matrix: np.ndarray) -> list[float]:
    """Body-fixed x-y-z angles (OpenSim's ``orientation``) of a rotation matrix."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(matrix).as_euler("XYZ").tolist()


class _Exporter:
    def __init__(self, model: mujoco.MjModel, architecture: dict[str, tuple] | None):
        opensim = quiet_opensim()
        self.osim, self.mj = opensim, model
        self.architecture = architecture or {}
        self.out = opensim.Model()
        self.out.setName(model.names[:model.names.index(b"\0")].decode() or "exported")
        self.out.setGravity(opensim.Vec3(*model.opt.gravity))
        self.bodies = {0: self.out.getGround()}
        self.wraps: dict[int, object] = {}  # geom index -> its OpenSim wrap object
        self.quadrant_copies: dict[tuple, object] = {}  # (geom, side direction) -> copy
        self.samples = None  # (sites, geom centres, geom frames) at sampled poses (osim_export_paths)
        self.notes: list[str] = []

    def vec(self, values):
        return self.osim.Vec3(*[float(v) for v in values])

    def export(self):
        for body in range(1, self.mj.nbody):
            self.add_body(body)
        for index in range(self.mj.ngeom):
            if int(self.mj.geom_type[index]) in (mujoco.mjtGeom.mjGEOM_CYLINDER.value,
                                                 mujoco.mjtGeom.mjGEOM_SPHERE.value):
                self.add_wrap(index)
        for actuator in range(self.mj.nu):
            self.add_actuator(actuator)
        self.out.finalizeConnections()
        return self.out

    def add_body(self, index: int) -> None:
        model, osim = self.mj, self.osim
        rotation = quat_matrix(model.body_iquat[index])
        tensor = rotation @ np.diag(model.body_inertia[index]) @ rotation.T
        inertia = osim.Inertia(tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1],
                               tensor[0, 2], tensor[1, 2])
        body = osim.Body(_name(model, mujoco.mjtObj.mjOBJ_BODY, index),
                         float(model.body_mass[index]), self.vec(model.body_ipos[index]), inertia)
        self.out.addBody(body)
        self.bodies[index] = body
        joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] == index]
        anchor = model.jnt_pos[joints[0]] if joints else np.zeros(3)
        if any(not np.allclose(model.jnt_pos[j], anchor) for j in joints):
            raise UnsupportedModelError(f"body {body.getName()!r}: its joints have different "
                                        "anchors; one CustomJoint cannot hold them")
        parent = self.bodies[model.body_parentid[index]]
        rot = quat_matrix(model.body_quat[index])
        in_parent = model.body_pos[index] + rot @ anchor
        orientation = _euler_xyz(rot)
        name = f"{body.getName()}_joint"
        if not joints:
            joint = osim.WeldJoint(name, parent, self.vec(in_parent), self.vec(orientation), body,
                                   self.vec(anchor), self.vec([0, 0, 0]))
        else:
            joint = osim.CustomJoint(name, parent, self.vec(in_parent), self.vec(orientation), body,
                                     self.vec(anchor), self.vec([0, 0, 0]),
                                     self.transform(joints, body.getName()))
        self.out.addJoint(joint)
        for k, j in enumerate(joints):
            coordinate = joint.upd_coordinates(k)
            low, high = model.jnt_range[j] if model.jnt_limited[j] else (-np.pi, np.pi)
            coordinate.setRangeMin(float(low))
            coordinate.setRangeMax(float(high))
            coordinate.setDefaultClamped(bool(model.jnt_limited[j]))

    def transform(self, joints: list[int], body: str):
        """Slides as translations 1.., hinges as rotations 1.., each the identity of its joint
        (unused axes: constant 0, orthogonal to the used ones)."""
        osim, model = self.osim, self.mj
        transform = osim.SpatialTransform()
        groups = {"rotation": [j for j in joints if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE],
                  "translation": [j for j in joints if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]}
        if len(groups["rotation"]) + len(groups["translation"]) != len(joints) \
                or any(len(g) > 3 for g in groups.values()):
            raise UnsupportedModelError(f"body {body!r}: only up to 3 hinges and 3 slides export")
        if any(joints.index(j) < joints.index(s) for j in groups["rotation"]
               for s in groups["translation"]):
            raise UnsupportedModelError(f"body {body!r}: a slide after a hinge does not export")
        for offset, kind in ((0, "rotation"), (3, "translation")):
            axes = [model.jnt_axis[j] for j in groups[kind]]
            for k in range(3):
                axis = transform.updTransformAxis(offset + k)
                if k < len(axes):
                    names = osim.ArrayStr()
                    names.append(_name(model, mujoco.mjtObj.mjOBJ_JOINT, groups[kind][k]))
                    axis.setCoordinateNames(names)
                    axis.set_function(osim.LinearFunction(1.0, 0.0))
                    axis.setAxis(self.vec(axes[k]))
                else:
                    axis.set_function(osim.Constant(0.0))
                    axis.setAxis(self.vec(_spare_axis(axes, k)))
        return transform

    def add_wrap(self, index: int) -> None:
        model, osim = self.mj, self.osim
        name = _name(model, mujoco.mjtObj.mjOBJ_GEOM, index)
        if model.geom_type[index] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            wrap = osim.WrapCylinder()
            wrap.set_radius(float(model.geom_size[index, 0]))
            wrap.set_length(CYLINDER_LENGTH_M)
        else:
            wrap = osim.WrapSphere()
            wrap.set_radius(float(model.geom_size[index, 0]))
        wrap.setName(name)
        wrap.set_translation(self.vec(model.geom_pos[index]))
        self.turn_wrap(wrap, index, np.eye(3))
        self.bodies[model.geom_bodyid[index]].addWrapObject(wrap)
        self.wraps[index] = wrap

    def turn_wrap(self, wrap, geom: int, turn: np.ndarray) -> None:
        """Orient ``wrap`` as geom ``geom`` followed by the rotation ``turn`` (in its frame)."""
        rotation = quat_matrix(self.mj.geom_quat[geom]) @ turn
        wrap.set_xyz_body_rotation(self.vec(_euler_xyz(rotation)))

    def add_actuator(self, index: int) -> None:
        if self.mj.actuator_dyntype[index] == mujoco.mjtDyn.mjDYN_MUSCLE:
            add_muscle(self, index)
        else:
            add_motor(self, index)


def _spare_axis(used: list[np.ndarray], k: int) -> np.ndarray:
    """Axis ``k`` of the used axes completed to three independent ones (Gram-Schmidt against
    the standard basis): OpenSim wants three independent axes per group."""
    axes = [np.asarray(a, float) / np.linalg.norm(a) for a in used]
    orthonormal = []
    for vector in axes + list(np.eye(3)):
        rest = vector - sum((np.dot(vector, o) * o for o in orthonormal), np.zeros(3))
        if np.linalg.norm(rest) > 1e-6:
            orthonormal.append(rest / np.linalg.norm(rest))
    spares = orthonormal[len(axes):]
    return spares[k - len(axes)]


def export_osim(model: mujoco.MjModel, path: Path | str,
                architecture: dict[str, tuple] | None = None) -> list[str]:
    """Write ``model`` as an .osim file at ``path`` (see module docstring); return the notes.
    ``architecture``: muscle -> (optimal fibre length m, tendon slack length m, pennation rad)."""
    import opensim

    exporter = _Exporter(model, architecture)
    exported = exporter.export()
    # Every property written: OpenSim fills unwritten ones from the <defaults> of whatever
    # model the reading process loaded before, so a sparse file is not self-contained.
    opensim.OpenSimObject.setSerializeAllDefaults(True)
    try:
        exported.printToXML(str(path))
    finally:
        opensim.OpenSimObject.setSerializeAllDefaults(False)
    return exporter.notes

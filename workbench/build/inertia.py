"""Segment inertia from the bone meshes: a flesh envelope around each body's bones.

A row of ``specs/inertia.csv`` marks a body as computed and says how its
envelope is made from the body's bone meshes (all its mesh geoms, or those
named in ``meshes``), placed in the body frame by each geom's pos/quat:

- ``hull``: the minimum convex hull of the bones, scaled by ``expansion``
  (linear, about the hull's centroid), as Sellers et al. (2012) did;
- ``envelope``: the hull scaled by ``radial_scale`` across and ``axial_scale``
  along its long axis (the principal axis of least inertia), about its centroid;

either grown by ``offset_m`` (the Minkowski sum with a sphere of that radius,
a layer of flesh of even thickness). The envelope, solid at ``density_kg_m3``,
gives mass (kg), centre of mass (m, body frame) and the inertia tensor about
the centre of mass (kg m², body axes).

Meshes are checked first (:func:`load_bone_mesh`): a missing or unreadable
file, non-finite vertices, too few points to enclose a volume or a size that
looks like millimetres is refused in one line naming the mesh; degenerate
faces are dropped (the hull does not use faces, so open or inverted meshes
are safe and only noted).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from workbench.errors import WorkbenchError
from workbench.kinematics import quat_matrix

METHODS = ("hull", "envelope")
# A bone of an animal from a mouse to an elephant spans 5 mm to 5 m.
SPAN_LIMITS_M = (0.005, 5.0)
SPHERE_DIRECTIONS = 2  # subdivisions of the icosphere used for offsets (162 directions)


class MeshError(WorkbenchError):
    """A bone mesh that cannot give a segment's inertia."""


@dataclass
class SegmentInertia:
    """Mass (kg), centre of mass (m, body frame), inertia about the COM (kg m², body axes)."""

    mass: float
    com: np.ndarray
    tensor: np.ndarray
    volume: float = 0.0
    notes: list[str] = field(default_factory=list)

    def principal(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (kg m², ascending) and the quaternion (w, x, y, z) of their axes."""
        moments, axes = np.linalg.eigh(self.tensor)
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1.0
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(axes).ravel())
        return moments, quat


def load_bone_mesh(path: Path, name: str):
    """The mesh at ``path`` as a ``trimesh.Trimesh``, checked; ``name`` appears in errors."""
    import trimesh

    if not Path(path).is_file():
        raise MeshError(f"mesh {name!r}: file {path} not found")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as error:  # trimesh raises many types for unreadable files
        raise MeshError(f"mesh {name!r}: {path} is not a readable mesh ({error})") from None
    vertices = np.asarray(mesh.vertices, float)
    if len(vertices) == 0 or not np.isfinite(vertices).all():
        raise MeshError(f"mesh {name!r}: {path} has no vertices or non-finite ones")
    span = float(np.ptp(vertices, axis=0).max())
    if not SPAN_LIMITS_M[0] <= span <= SPAN_LIMITS_M[1]:
        hint = " (millimetres? scale it by 0.001)" if span > SPAN_LIMITS_M[1] else \
            " (kilometres? scale it by 1000)"
        raise MeshError(f"mesh {name!r}: {path} spans {span:g} m, outside "
                        f"{SPAN_LIMITS_M[0]}-{SPAN_LIMITS_M[1]} m{hint}")
    if np.linalg.matrix_rank(vertices - vertices.mean(0), tol=1e-9) < 3:
        raise MeshError(f"mesh {name!r}: {path} is flat (its points enclose no volume)")
    mesh.merge_vertices()  # STL repeats each vertex per face
    return mesh


def mesh_notes(mesh, name: str) -> list[str]:
    """What is wrong but safe with ``mesh`` (faces are not used by the hull); drops
    degenerate faces in place."""
    notes = []
    good = mesh.nondegenerate_faces()
    if not good.all():
        mesh.update_faces(good)
        notes.append(f"mesh {name!r}: dropped {int((~good).sum())} degenerate faces")
    if not mesh.is_watertight:
        notes.append(f"mesh {name!r}: not watertight (its convex hull is used, which is)")
    elif mesh.volume < 0:
        notes.append(f"mesh {name!r}: normals point inwards (its convex hull is used)")
    return notes


def placed_points(vertices: np.ndarray, pos, quat_wxyz) -> np.ndarray:
    """Mesh vertices (mesh frame) in the body frame of a geom at ``pos``, ``quat``."""
    return vertices @ quat_matrix(quat_wxyz).T + np.asarray(pos, float)


def envelope(points: np.ndarray, method: str = "hull", expansion: float = 1.0,
             radial_scale: float = 1.0, axial_scale: float = 1.0, offset_m: float = 0.0):
    """The convex flesh envelope (a ``trimesh.Trimesh``) around ``points`` (N, 3), m."""
    import trimesh

    if method not in METHODS:
        raise WorkbenchError(f"unknown envelope method {method!r}; known: {', '.join(METHODS)}")
    hull = trimesh.convex.convex_hull(points)
    centre = hull.center_mass
    if method == "hull":
        scaled = centre + (hull.vertices - centre) * expansion
    else:
        _, axes = np.linalg.eigh(hull.moment_inertia)  # column 0: the long axis
        local = (hull.vertices - centre) @ axes
        local *= np.array([axial_scale, radial_scale, radial_scale])
        scaled = centre + local @ axes.T
    if offset_m > 0:
        directions = trimesh.creation.icosphere(SPHERE_DIRECTIONS).vertices
        scaled = (scaled[:, None, :] + offset_m * directions[None, :, :]).reshape(-1, 3)
    return trimesh.convex.convex_hull(scaled)


def solid_inertia(mesh, density: float) -> SegmentInertia:
    """Mass properties of the closed ``mesh`` filled at ``density`` (kg/m³)."""
    volume = float(mesh.volume)
    centre = np.asarray(mesh.center_mass, float)
    # trimesh's moment_inertia is about the centre of mass, per unit density.
    tensor = np.asarray(mesh.moment_inertia, float) * density
    return SegmentInertia(density * volume, centre, tensor, volume)


def segment_inertia(parts: list[tuple[Path, str, list, list]], row: dict) -> SegmentInertia:
    """Inertia of one body from its bone meshes ``parts`` = [(path, name, pos, quat)] and
    its ``inertia.csv`` row (method, density and envelope parameters)."""
    points, notes = [], []
    for path, name, pos, quat in parts:
        mesh = load_bone_mesh(path, name)
        notes += mesh_notes(mesh, name)
        points.append(placed_points(np.asarray(mesh.vertices, float), pos, quat))
    shape = envelope(np.vstack(points), row["method"], row["expansion"], row["radial_scale"],
                     row["axial_scale"], row["offset_m"])
    result = solid_inertia(shape, row["density_kg_m3"])
    result.notes = notes
    return result

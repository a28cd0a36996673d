"""Where static optimisation lets the ground push each foot.

``points="geoms"`` (default): at the centre of every collision geom of the foot's
subtree (the ostrich's four phalanges of digit III and its digit IV; a model
imported with ``ostrich-import contact`` has heel and toe spheres), each with a
friction pyramid. Forces at several points give a centre of pressure that moves
along the foot and a free moment about the vertical. ``points="com"``: one
pyramid at the foot's centre of mass (no moment: the earlier model). A foot
without collision geoms falls back to its centre of mass.

Per foot the solution is reported as the total force (N, world frame), its
centre of pressure (m, world: the force-weighted mean of the points along the
up direction) and the moment of the point forces about it (N m, world frame).
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from workbench.errors import WorkbenchError, first_of
from workbench.gait import clip_floor
from workbench.kinematics import collision_geoms, up_direction

Points = Literal["geoms", "com"]
PYRAMID_MU = 0.7
"""Friction coefficient of each contact point's 4-sided pyramid."""


class FootContacts:
    """Contact points, their Jacobians and the per-foot resultants (module docstring)."""

    def __init__(self, model: mujoco.MjModel, bodies: list[int], pyramid: np.ndarray,
                 up: np.ndarray, points: Points = "geoms"):
        if points not in ("geoms", "com"):
            raise WorkbenchError(f"unknown contact points {points!r}; use geoms or com")
        self.model, self.bodies, self.pyramid, self.up = model, bodies, pyramid, up
        self.geoms = []  # per foot: collision geom ids, or [] for the centre of mass
        for body in bodies:
            self.geoms.append(collision_geoms(model, body) if points == "geoms" else [])
        self.counts = np.array([max(1, len(g)) for g in self.geoms])

    def positions(self, data: mujoco.MjData) -> list[np.ndarray]:
        """Per foot, (points, 3) world positions of its contact points."""
        return [data.geom_xpos[g].copy() if g else data.xipos[[b]].copy()
                for b, g in zip(self.bodies, self.geoms)]

    def matrix(self, data: mujoco.MjData) -> np.ndarray:
        """nv x (4 x all points): generalised force of each pyramid edge's unit weight."""
        columns = []
        jacobian = np.zeros((3, self.model.nv))
        for body, points in zip(self.bodies, self.positions(data)):
            for point in points:
                mujoco.mj_jac(self.model, data, jacobian, None, point, body)
                columns.append(jacobian.T @ self.pyramid)
        return np.hstack(columns)

    def open_columns(self, stance: np.ndarray) -> np.ndarray:
        """Which pyramid weights may be non-zero: those of feet in stance."""
        return np.repeat(stance, 4 * self.counts)

    def resultants(self, data, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per foot: total force, centre of pressure and moment about it, from the pyramid
        weights (feet with no force: COP at the first point, zero moment)."""
        feet = len(self.bodies)
        forces, centres, moments = np.zeros((feet, 3)), np.zeros((feet, 3)), np.zeros((feet, 3))
        start = 0
        for foot, points in enumerate(self.positions(data)):
            beta = weights[start:start + 4 * len(points)].reshape(len(points), 4)
            start += 4 * len(points)
            point_forces = beta @ self.pyramid.T
            forces[foot] = point_forces.sum(axis=0)
            normal = point_forces @ self.up
            centres[foot] = normal @ points / normal.sum() if normal.sum() > 1e-9 else points[0]
            moments[foot] = np.cross(points - centres[foot], point_forces).sum(axis=0)
        return forces, centres, moments


def ground_frame(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors: up (against gravity) and two horizontal axes (world frame)."""
    up = up_direction(model)
    axis = np.eye(3)[int(np.argmin(np.abs(up)))]  # the world axis most nearly horizontal
    first = axis - np.dot(axis, up) * up
    first /= np.linalg.norm(first)
    return up, first, np.cross(up, first)


def foot_contacts(model: mujoco.MjModel, feet, points: Points = "geoms",
                  mu: float = PYRAMID_MU) -> FootContacts:
    """The contact points of the named foot bodies, each with a 4-sided friction pyramid of
    coefficient ``mu`` about the up direction (edges in the world frame)."""
    bodies = []
    for name in feet:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0:
            raise WorkbenchError(f"--feet {name}: no such body in the model; the valid ones: "
                                 f"{first_of([model.body(i).name for i in range(1, model.nbody)], 20)}")
        bodies.append(body)
    up, first, second = ground_frame(model)
    edges = [mu * first, -mu * first, mu * second, -mu * second]
    pyramid = np.array([up + e for e in edges]).T  # 3 x 4, world frame
    return FootContacts(model, bodies, pyramid, up, points)


TOE_HEIGHT_M = 0.05
"""A foot's lowest contact point counts as on the floor within this height above the clip's
floor (the lowest 5 % of the lowest points' heights): a few centimetres of marker and IK error."""
TOE_SPEED_M_S = 1.0
"""...and as planted while slower than this: a foot in swing moves at 5–11 m/s, a planted toe
at 0.1–0.7 m/s in the published running clips (the foot rolling over it)."""
FLOOR_OFFSET_M = 0.15
"""The clip's floor is taken for the ground only within this height of the world's (z = 0; a
foot's height): the published clips' floors lie between -3 and +9 cm. A clip whose feet stay
higher never stands on its toes (it is not on the ground, e.g. a clip lifted off it)."""


def toe_stance(model: mujoco.MjModel, contacts: FootContacts, qpos: np.ndarray,
               timestep_s: float, height_m: float = TOE_HEIGHT_M,
               speed_m_s: float = TOE_SPEED_M_S,
               floor_offset_m: float = FLOOR_OFFSET_M) -> np.ndarray:
    """(frames, feet) True where a foot's lowest contact point (along ``contacts.up``) is on
    the floor and planted: within ``height_m`` of the clip's floor (the 5th percentile over
    frames of the lowest point of all feet) and slower than ``speed_m_s`` (central
    differences, m/s). At toe-off the toes stay down while the rest of the foot rises. No
    frame stands if the clip's floor is more than ``floor_offset_m`` from the world's."""
    data = mujoco.MjData(model)
    per_frame = []
    for values in qpos:
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        per_frame.append(contacts.positions(data))
    stance = np.zeros((len(qpos), len(contacts.bodies)), dtype=bool)
    heights = [np.array([f[foot] @ contacts.up for f in per_frame])
               for foot in range(len(contacts.bodies))]
    floor = clip_floor(np.min([h.min(axis=1) for h in heights], axis=0))
    if abs(floor) > floor_offset_m:
        return stance
    for foot, height in enumerate(heights):
        points = np.array([f[foot] for f in per_frame])  # frames, points, 3
        speed = (np.linalg.norm(np.gradient(points, timestep_s, axis=0), axis=2)
                 if len(points) > 1 else np.zeros(points.shape[:2]))
        lowest = height.argmin(axis=1)
        frames = np.arange(len(qpos))
        stance[:, foot] = ((height[frames, lowest] < floor + height_m)
                           & (speed[frames, lowest] < speed_m_s))
    return stance

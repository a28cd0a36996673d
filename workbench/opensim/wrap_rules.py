"""MuJoCo's and OpenSim's rules for a path wrapping a cylinder with a preferred side, in the
cylinder's cross-section, and the OpenSim quadrant that best imitates MuJoCo's side site.

Both engines wrap the straight segment between two path points ``e0`` and ``e1`` around a
circle of radius ``r`` centred at the origin (the cylinder's axis); they differ in how a
preferred side is stated and applied:

* MuJoCo (``wrap_circle`` in its engine, 3.x–4.x): the side site, projected onto the circle,
  makes the polyline e0 → side → e1. The path wraps when the segment crosses the circle, or
  when the segment and that polyline pass the axis on different sides (their winding angles
  about the axis differ by π or more); it then winds the way the polyline winds.
* OpenSim (``WrapCylinder::wrapLine``, 4.x): a quadrant makes the half-plane ``x·u > 0``
  active. With either point on the active side, the path wraps when the segment crosses the
  circle, or when the points lie on opposite sides and the segment's point nearest the axis
  lies on the inactive side; with both points inactive it always wraps. The tangent points
  are chosen on the active side; the arc is the angle between them, or its complement when
  the tangents' directions oppose the radii ("long wrap").

Because MuJoCo's rule depends on where both path points are and OpenSim's on fixed signs, no
fixed quadrant reproduces MuJoCo everywhere; ``fit_active_direction`` picks the direction
``u`` that best reproduces MuJoCo's lengths over sampled positions. Positions in m, in the
cylinder's frame (axis z; only x, y are used); orientation +1 counter-clockwise about z,
-1 clockwise, 0 no wrap.
"""

from __future__ import annotations

import numpy as np


def _winding(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Signed angle swept from ``p`` to ``q`` about the origin, rad in (-π, π]."""
    return np.arctan2(p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0], np.sum(p * q, axis=-1))


def _turn(vectors: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * vectors[..., 0] - s * vectors[..., 1],
                     s * vectors[..., 0] + c * vectors[..., 1]], axis=-1)


def tangent_points(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The circle's two tangent points seen from ``points`` (N, 2): the one a path leaving
    the point counter-clockwise touches, and the clockwise one."""
    distance = np.linalg.norm(points, axis=-1)
    half_angle = np.arccos(np.clip(radius / distance, -1.0, 1.0))
    foot = points / distance[:, None] * radius
    return _turn(foot, half_angle), _turn(foot, -half_angle)


def _outside(e0, e1, radius) -> np.ndarray:
    return (np.linalg.norm(e0, axis=-1) >= radius) & (np.linalg.norm(e1, axis=-1) >= radius)


def _segment_clears(e0, e1, radius) -> np.ndarray:
    """The segment e0–e1 stays outside the circle."""
    step = e1 - e0
    along = np.clip(-np.sum(step * e0, axis=-1) / np.sum(step * step, axis=-1), 0.0, 1.0)
    nearest = e0 + along[:, None] * step
    return np.sum(nearest * nearest, axis=-1) > radius * radius


def mujoco_orientation(e0, e1, side, radius: float) -> np.ndarray:
    """MuJoCo's wrap orientation (+1, -1, 0) for path points ``e0``, ``e1`` and side site
    ``side`` (all (N, 2), the side site outside the circle)."""
    e0, e1, side = (np.atleast_2d(np.asarray(a, float)) for a in (e0, e1, side))
    on_circle = side / np.linalg.norm(side, axis=-1, keepdims=True) * radius
    polyline = _winding(e0, on_circle) + _winding(on_circle, e1)
    same_side = np.abs(polyline - _winding(e0, e1)) < np.pi
    orientation = np.where(polyline > 0, 1, -1)
    orientation[(_segment_clears(e0, e1, radius) & same_side) | ~_outside(e0, e1, radius)] = 0
    return orientation


def consistent_length(e0, e1, radius: float, orientation) -> np.ndarray:
    """Length (m) of the taut path from ``e0`` to ``e1`` winding as ``orientation`` says
    (straight where 0): tangent segments plus the arc swept in that sense."""
    e0, e1 = np.atleast_2d(e0), np.atleast_2d(e1)
    orientation = np.broadcast_to(orientation, len(e0))
    length = np.linalg.norm(e1 - e0, axis=-1)
    ccw0, cw0 = tangent_points(e0, radius)
    ccw1, cw1 = tangent_points(e1, radius)
    leave = np.where((orientation > 0)[:, None], ccw0, cw0)
    arrive = np.where((orientation > 0)[:, None], cw1, ccw1)
    swept = _winding(leave, arrive)
    swept = np.where(orientation > 0, np.mod(swept, 2 * np.pi), np.mod(-swept, 2 * np.pi))
    wrapped = (np.linalg.norm(e0 - leave, axis=-1) + np.linalg.norm(e1 - arrive, axis=-1)
               + radius * swept)
    return np.where(orientation != 0, wrapped, length)


class OpenSimCylinder:
    """OpenSim's wraps of the segments ``e0``–``e1`` (N, 2) around the circle, for any
    quadrant: what does not depend on the quadrant is computed once."""

    def __init__(self, e0, e1, radius: float):
        e0, e1 = np.atleast_2d(np.asarray(e0, float)), np.atleast_2d(np.asarray(e1, float))
        step = e1 - e0
        along = -np.sum(step * e0, axis=-1) / np.sum(step * step, axis=-1)
        self.nearest = e0 + along[:, None] * step
        self.crosses = ((np.sum(self.nearest ** 2, axis=-1) < radius ** 2)
                        & (along > 0) & (along < 1))
        self.outside, self.e0, self.e1, self.radius = _outside(e0, e1, radius), e0, e1, radius
        self.ccw0, self.cw0 = tangent_points(e0, radius)
        self.ccw1, self.cw1 = tangent_points(e1, radius)
        def angle(p, q):
            return np.arccos(np.clip(np.sum(p * q, -1) / radius ** 2, -1, 1))

        self.by_angle = np.where(angle(self.ccw0, self.cw1) > angle(self.cw0, self.ccw1), 1, -1)
        self.straight = np.linalg.norm(step, axis=-1)
        self.paths = {1: self._path(self.ccw0, self.cw1, radius),
                      -1: self._path(self.cw0, self.ccw1, radius)}

    def _path(self, leave, arrive, radius):
        """(arc rad, tangent segments m) leaving at ``leave`` and arriving at ``arrive``: the
        angle between them, or its complement for a long wrap (tangents against the radii)."""
        arc = np.arccos(np.clip(np.sum(leave * arrive, -1) / radius ** 2, -1.0, 1.0))
        long_wrap = np.sum(((leave - self.e0) + (arrive - self.e1)) * (leave + arrive), -1) < 0
        tangents = (np.linalg.norm(self.e0 - leave, axis=-1)
                    + np.linalg.norm(self.e1 - arrive, axis=-1))
        return np.where(long_wrap, 2 * np.pi - arc, arc), tangents

    def orientation(self, active) -> np.ndarray:
        """+1, -1 or 0 with the side ``x·active > 0`` active (``active``: unit (2,))."""
        on = lambda p: p @ active > 0  # noqa: E731
        first, second = on(self.e0), on(self.e1)
        wraps = np.where(first | second, self.crosses | ((first != second) & ~on(self.nearest)),
                         True)
        ccw0, cw0, ccw1, cw1 = on(self.ccw0), on(self.cw0), on(self.ccw1), on(self.cw1)
        by_second = np.where(ccw1, -1, np.where(cw1, 1, self.by_angle))
        orientation = np.where(ccw0 & cw0, np.where(ccw1, -1, 1),
                               np.where(ccw0, 1, np.where(cw0, -1, by_second)))
        return np.where(wraps & self.outside, orientation, 0)

    def arc(self, active) -> tuple[np.ndarray, np.ndarray]:
        """The arc (rad; 0 where it does not wrap) and the length of the two tangent segments
        (m; the straight length where it does not wrap)."""
        orientation = self.orientation(active)
        arc = np.where(orientation > 0, self.paths[1][0], self.paths[-1][0])
        tangents = np.where(orientation > 0, self.paths[1][1], self.paths[-1][1])
        wraps = orientation != 0
        return np.where(wraps, arc, 0.0), np.where(wraps, tangents, self.straight)

    def length(self, active) -> np.ndarray:
        """Path length (m) in the cross-section."""
        arc, straight = self.arc(active)
        return straight + self.radius * arc


def opensim_arc(e0, e1, active, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's arc (rad) and tangent segments (m); see ``OpenSimCylinder.arc``."""
    return OpenSimCylinder(e0, e1, radius).arc(active)


def fit_active_direction(e0, e1, side, radius: float, start: np.ndarray,
                         step_deg: float = 1.0) -> tuple[np.ndarray, float, float]:
    """The quadrant direction (unit (2,)) whose OpenSim lengths best match MuJoCo's over the
    sampled positions ``e0``, ``e1``, ``side`` (N, 2): the RMS-minimising turn of ``start``
    on a ``step_deg`` grid refined fortyfold around its best (see ``_best_turn`` for ties).
    Returns it with the RMS
    error (m) of ``start`` and of the result."""
    target = consistent_length(e0, e1, radius, mujoco_orientation(e0, e1, side, radius))
    base = np.arctan2(start[1], start[0])

    paths = OpenSimCylinder(e0, e1, radius)

    def rms(turn: float) -> float:
        active = np.array([np.cos(base + turn), np.sin(base + turn)])
        return float(np.sqrt(np.mean((paths.length(active) - target) ** 2)))

    before = rms(0.0)
    if before < 1e-6:
        return np.asarray(start, float), before, before
    turn, _ = _best_turn(rms, np.radians(np.arange(-180.0, 180.0, step_deg)))
    # MuJoCo's path jumps where a path point passes opposite the side site; OpenSim's where
    # a point or tangent point crosses the quadrant's edge. Aligning the two needs a finer turn.
    fine = turn + np.radians(np.linspace(-step_deg, step_deg, 81))
    turn, error = _best_turn(rms, fine)
    if error >= before - 1e-6:  # no turn does better than the side site's own direction
        return np.asarray(start, float), before, before
    return np.array([np.cos(base + turn), np.sin(base + turn)]), before, error


def _best_turn(rms, turns: np.ndarray) -> tuple[float, float]:
    """The turn of least ``rms`` and its error: the middle of the run of equal minima that
    holds the smallest such turn (so a jump between two samples is matched half-way)."""
    errors = np.array([rms(turn) for turn in turns])
    best = errors <= errors.min() + 1e-6
    first = int(np.flatnonzero(best)[np.argmin(np.abs(turns[best]))])
    low, high = first, first
    while low > 0 and best[low - 1]:
        low -= 1
    while high < len(turns) - 1 and best[high + 1]:
        high += 1
    return float(turns[(low + high) // 2]), float(errors.min())

"""Repairs of the wrapping that makes muscle–tendon lengths jump (``ostrich-repair-paths``).

A jump (``workbench.calibrate.jumps``) has one of two mechanical causes:

- **end inside**: a path point next to a wrap geom passes into it, and MuJoCo stops wrapping.
  Candidates keep the geom's role but put it where the point cannot enter: the same cylinder
  with a smaller radius (*shrink*); a cylinder of the same axis direction through the centre
  of the joint the wrap serves (*through joint*), whose distance to points on the two bodies the
  joint connects only changes with the joint's other axes; a sphere at that centre (*sphere at
  joint*), to which such points keep a constant distance. The radius is at most
  ``CLEARANCE`` times the nearest approach of the neighbouring path points over sampled poses.
- **side switch / wrap dropped**: the side site stops forcing the side before the joint limit.
  Candidates turn the side site about the cylinder's axis by ``TURNS_DEG``.

For each wrap geom with jumps, every candidate is tried; those whose muscles (all that use the
geom or its side sites) show no jump over ``jump_poses`` base poses are kept, and the one that
changes those muscles' lengths least over random poses within the joint limits is chosen: the
repair stays as close to the original path as a jump-free path allows. Lengths in metres,
positions in the frame of the element's body.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.build.fidelity import random_poses
from workbench.build.source import ModelSource
from workbench.calibrate.anatomy import muscle_joints
from workbench.calibrate.jumps import dedupe, scan_jumps
from workbench.kinematics import dense_tendon_jacobian

CLEARANCE = 0.9
"""A repaired radius is at most this fraction of the neighbouring points' nearest approach."""
TURNS_DEG = tuple(sign * angle for angle in range(10, 91, 10) for sign in (1, -1))
SCORE_POSES = 300
"""Random poses over which a candidate's length change is measured."""
_WRAP_GEOMS = (int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER))


@dataclass
class Repair:
    """One chosen change: ``geom_row``/``site_rows`` are the new cells by column."""

    geom: str
    kind: str
    description: str
    muscles: list[str]
    geom_row: dict = field(default_factory=dict)
    site_rows: dict[str, dict] = field(default_factory=dict)
    length_change_rms_m: float = float("nan")
    moment_arm_change_rms_m: float = float("nan")


@dataclass
class _Use:
    tendon: int
    before: int
    after: int
    side: int


def wrap_uses(model: mujoco.MjModel, geom: int) -> list[_Use]:
    """Each wrap of ``geom`` in a tendon path: the tendon, the sites before and after it, and
    its side site (-1: none)."""
    uses = []
    for tendon in range(model.ntendon):
        start = model.tendon_adr[tendon]
        for k in range(start, start + model.tendon_num[tendon]):
            if int(model.wrap_type[k]) in _WRAP_GEOMS and model.wrap_objid[k] == geom:
                side = int(model.wrap_prm[k]) if model.wrap_prm[k] >= 0 else -1
                uses.append(_Use(tendon, int(model.wrap_objid[k - 1]),
                                 int(model.wrap_objid[k + 1]), side))
    return uses


def joint_centre_body(model: mujoco.MjModel, geom: int) -> int:
    """The body whose origin is the centre of the joint the geom's wraps cross: the child of the
    geom's body toward the farther path point, or the geom's own body where the path comes from
    its parent's side."""
    own = int(model.geom_bodyid[geom])
    for use in wrap_uses(model, geom):
        for site in (use.before, use.after):
            chain = [int(model.site_bodyid[site])]
            while chain[-1] != 0:
                chain.append(int(model.body_parentid[chain[-1]]))
            if own in chain and chain[0] != own:
                return chain[chain.index(own) - 1]
    return own


def _axis(row: dict) -> np.ndarray:
    matrix = np.zeros(9)
    quat = np.array([row[f"quat_{c}"] for c in "wxyz"], dtype=float)
    mujoco.mju_quat2Mat(matrix, quat / np.linalg.norm(quat))
    return matrix.reshape(3, 3)[:, 2]


def nearest_approach(model: mujoco.MjModel, poses: np.ndarray, geom: int, centre_local,
                     axis_local) -> float:
    """Smallest distance (m) of the geom's neighbouring path points to a point (``axis_local``
    None) or to the line through ``centre_local`` along ``axis_local`` (both in the geom
    body's frame), over ``poses``."""
    sites = sorted({s for u in wrap_uses(model, geom) for s in (u.before, u.after)})
    body, data, nearest = int(model.geom_bodyid[geom]), mujoco.MjData(model), np.inf
    for pose in poses:
        data.qpos[:] = pose
        mujoco.mj_kinematics(model, data)
        frame = data.xmat[body].reshape(3, 3)
        offsets = data.site_xpos[sites] - (data.xpos[body] + frame @ centre_local)
        if axis_local is not None:
            axis = frame @ axis_local
            offsets = offsets - np.outer(offsets @ axis, axis)
        nearest = min(nearest, float(np.linalg.norm(offsets, axis=1).min()))
    return nearest


def _end_inside_candidates(model, poses, geom: int, row: dict) -> list[tuple[str, str, dict]]:
    radius, centre = float(row["size_m"][0]), np.array([row[f"pos_{c}_m"] for c in "xyz"])
    joint_body = joint_centre_body(model, geom)
    joint = (np.zeros(3) if joint_body == model.geom_bodyid[geom]
             else model.body_pos[joint_body].copy())
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, joint_body)
    found = []
    if row["type"] == "cylinder":
        axis = _axis(row)
        for kind, where in (("shrink", centre), ("through joint", joint)):
            new = min(radius, CLEARANCE * nearest_approach(model, poses, geom, where, axis))
            place = (f"through {_text(where)} (the {name} joint centre)"
                     if kind == "through joint" else "in place")
            found.append((kind, f"cylinder {place}, radius {new * 1000:.1f} mm (was "
                          f"{radius * 1000:.1f})", _moved(row, where, new)))
    new = min(radius, CLEARANCE * nearest_approach(model, poses, geom, joint, None))
    sphere = _moved(row, joint, new)
    sphere.update(type="sphere", size_m=(new, 0.0, 0.0))
    found.append(("sphere at joint", f"sphere at {_text(joint)} (the {name} joint centre), "
                  f"radius {new * 1000:.1f} mm (was a cylinder of {radius * 1000:.1f})",
                  sphere))
    return found


def _moved(row: dict, centre, radius: float) -> dict:
    cells = {f"pos_{c}_m": float(v) for c, v in zip("xyz", centre)}
    cells["size_m"] = (float(radius), *row["size_m"][1:])
    return cells


def _text(vector) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in vector) + ") m"


def _side_candidates(model, geom: int, row: dict, sites: pd.DataFrame,
                     variant: str) -> list[tuple[str, str, dict]]:
    """Side sites of ``geom`` on its own body (their rows of ``variant``), turned about its axis
    (cylinders only)."""
    if row["type"] != "cylinder":
        return []
    centre, axis = np.array([row[f"pos_{c}_m"] for c in "xyz"]), _axis(row)
    own = int(model.geom_bodyid[geom])
    found = []
    for side in sorted({u.side for u in wrap_uses(model, geom) if u.side >= 0}):
        if model.site_bodyid[side] != own:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, side)
        site_row = _row(sites, name, variant)
        start = np.array([site_row[f"pos_{c}_m"] for c in "xyz"], dtype=float)
        for degrees in TURNS_DEG:
            turned = centre + _turn(axis, np.radians(degrees)) @ (start - centre)
            found.append(("turn side site", f"side site {name} turned {degrees:+d}° about the "
                          "axis", {name: {f"pos_{c}_m": float(v) for c, v in zip("xyz", turned)}}))
    return found


def _turn(axis: np.ndarray, angle: float) -> np.ndarray:
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


@dataclass
class _Workbench:
    """The source being repaired, its variant, and the poses every candidate is judged on."""

    source: ModelSource
    variant: str
    jump_poses: int
    jump_steps: int
    seed: int

    def model(self, source: ModelSource | None = None) -> mujoco.MjModel:
        return build_model(self.variant, source or self.source)

    def with_changes(self, changes: list[tuple[str, dict, dict]]) -> ModelSource:
        """A copy of the source with (geom, its new cells, {side site: new cells}) applied."""
        changed = self.source.copy()
        for geom, geom_cells, site_cells in changes:
            _set_cells(changed.tables["geoms"], geom, geom_cells, self.variant)
            for site, cells in site_cells.items():
                _set_cells(changed.tables["sites"], site, cells, self.variant)
        return changed

    def jumps(self, model: mujoco.MjModel, muscles: list[str]) -> pd.DataFrame:
        chosen = [m for m in muscle_joints(model) if m.muscle in muscles]
        return dedupe(scan_jumps(model, chosen, self.jump_poses, self.jump_steps, self.seed))


def _named_in(table: pd.DataFrame, name: str, variant: str) -> pd.Series:
    """Which rows of ``table`` are ``name``'s in ``variant``."""
    return (table.name == name) & table.variants.map(lambda v: v == "*" or variant in v.split())


def _set_cells(table: pd.DataFrame, name: str, cells: dict, variant: str) -> None:
    rows = table.index[_named_in(table, name, variant)]
    for column, value in cells.items():
        for row in rows:
            table.at[row, column] = value


def _changes(before: mujoco.MjModel, after: mujoco.MjModel, tendons: list[int],
             poses: np.ndarray) -> tuple[float, float]:
    """RMS change (m) of the tendons' lengths, and of their moment arms on the dofs each
    crosses (non-zero before or after), over ``poses``."""
    lengths, arms = [], []
    for model in (before, after):
        data, found, jacobians = mujoco.MjData(model), [], []
        for pose in poses:
            data.qpos[:] = pose
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_tendon(model, data)
            found.append(data.ten_length[tendons].copy())
            jacobians.append(dense_tendon_jacobian(model, data)[tendons])
        lengths.append(np.array(found))
        arms.append(np.array(jacobians))
    crossed = (np.abs(arms[0]).max(axis=0) + np.abs(arms[1]).max(axis=0)) > 0
    return (float(np.sqrt(np.mean((lengths[1] - lengths[0]) ** 2))),
            float(np.sqrt(np.mean((arms[1] - arms[0])[:, crossed] ** 2))))


def _geom_names(model: mujoco.MjModel) -> set[str]:
    return {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(model.ngeom)}


def _tendon_muscles(model: mujoco.MjModel) -> dict[int, str]:
    return {m.tendon: m.muscle for m in muscle_joints(model)}


def _affected(model: mujoco.MjModel, geom: int) -> list[int]:
    """Tendons that wrap ``geom`` or use one of its side sites anywhere."""
    sides = {u.side for u in wrap_uses(model, geom) if u.side >= 0}
    found = set()
    for other in range(model.ngeom):
        found |= {u.tendon for u in wrap_uses(model, other) if other == geom or u.side in sides}
    return sorted(found)


def _row(table: pd.DataFrame, name: str, variant: str) -> dict:
    return table[_named_in(table, name, variant)].iloc[0].to_dict()


def _candidates(bench: _Workbench, model, geom_name: str, causes: set[str]) -> list:
    geom = model.geom(geom_name).id
    row = _row(bench.source.tables["geoms"], geom_name, bench.variant)
    found = []
    if "end inside" in causes:
        found += _end_inside_candidates(model, random_poses(model, 2000, bench.seed), geom, row)
    if causes - {"end inside"}:
        found += _side_candidates(model, geom, row, bench.source.tables["sites"], bench.variant)
    return found


def _watched(model, geom_names: list[str], site_cells: dict) -> set[str]:
    """The geoms, and for a turned side site every geom wrapped with it."""
    turned = {model.site(name).id for name in site_cells}
    return set(geom_names) | {model.geom(g).name for g in range(model.ngeom)
                              if any(u.side in turned for u in wrap_uses(model, g))}


def repair_group(bench: _Workbench, geom_names: list[str], causes: set[str]) -> list[Repair]:
    """The least-change candidate (module docstring) for ``geom_names``, a left/right pair
    repaired alike (or one geom): no jump left at the geoms (nor at any geom wrapped with a
    turned side site) and no more elsewhere among their muscles. Empty if none qualifies."""
    model = bench.model()
    geom_names = [n for n in geom_names if wrap_uses(model, model.geom(n).id)]
    per_geom = [_candidates(bench, model, name, causes) for name in geom_names]
    if len({len(c) for c in per_geom}) > 1:  # not a mirrored pair: one at a time
        return [r for name in geom_names for r in repair_group(bench, [name], causes)]
    tendons = sorted({t for name in geom_names for t in _affected(model, model.geom(name).id)})
    names = _tendon_muscles(model)
    muscles = [names[t] for t in tendons if t in names]
    before = bench.jumps(model, muscles)
    if not involving(before, set(geom_names)):
        return []  # an earlier repair removed these jumps
    score_poses, best, best_length = random_poses(model, SCORE_POSES, bench.seed + 1), [], np.inf
    for choice in zip(*per_geom):
        changes = [(name, {}, cells) if kind == "turn side site" else (name, cells, {})
                   for name, (kind, _, cells) in zip(geom_names, choice)]
        trial = bench.model(bench.with_changes(changes))
        found = bench.jumps(trial, muscles)
        watched = _watched(model, geom_names, {k: v for c in changes for k, v in c[2].items()})
        if involving(found, watched) or \
                len(found) > len(before) - involving(before, watched):
            continue
        length, arm = _changes(model, trial, tendons, score_poses)
        if length < best_length:
            best_length = length
            best = [Repair(name, kind, text, muscles, geom_cells, site_cells, length, arm)
                    for (name, geom_cells, site_cells), (kind, text, _) in zip(changes, choice)]
    return best


def involving(jumps: pd.DataFrame, geoms: set[str]) -> int:
    """Jumps of the table at any of ``geoms``."""
    return sum(bool(set(str(g).split()) & geoms) for g in jumps.wrap_geoms)


def _mirrored_groups(table: pd.DataFrame, known: set[str]) -> list[tuple[list[str], set[str]]]:
    """``_geoms_with_jumps`` with each left/right pair (names r_X and l_X, both ``known``) as
    one group."""
    groups: dict[str, tuple[list[str], set[str]]] = {}
    for geom, causes, _ in _geoms_with_jumps(table):
        key = geom[2:] if geom[:2] in ("r_", "l_") else geom
        names, found = groups.get(key, ([], set()))
        groups[key] = (names + [geom], found | causes)
    for key, (names, _causes) in list(groups.items()):
        mirror = {"r_": "l_", "l_": "r_"}.get(names[0][:2])
        if len(names) == 1 and mirror and mirror + key in known:
            names.append(mirror + key)  # repair the other side alike, jumps found or not
    return list(groups.values())


def _geoms_with_jumps(table: pd.DataFrame) -> list[tuple[str, set[str], int]]:
    """(geom, causes, jumps) for each wrap geom named in a jump table: those whose path ends
    enter them first, then those with most jumps."""
    found: dict[str, list] = {}
    for row in table.itertuples():
        for geom in str(row.wrap_geoms).split():
            found.setdefault(geom, []).append(row.cause)
    ordered = sorted(found.items(), key=lambda item: ("end inside" not in item[1],
                                                      -len(item[1]), item[0]))
    return [(geom, set(causes), len(causes)) for geom, causes in ordered]


@dataclass
class PathRepairs:
    """What ``repair_paths`` found and changed (one variant)."""

    variant: str
    source: ModelSource
    """The working source: the variant's rows carry the repairs."""
    repairs: list[Repair]
    before: pd.DataFrame
    """Jumps found before any repair (``path_jumps.csv`` columns)."""
    after: pd.DataFrame
    unrepaired: list[str]
    """Wrap geoms with jumps for which no candidate was free of them."""


def repair_paths(source: ModelSource, variant: str, jump_poses: int = 10,
                 jump_steps: int = 100, seed: int = 0, rounds: int = 3,
                 verify_poses: int = 20, progress=None) -> PathRepairs:
    """Scan ``variant`` for jumps from ``jump_poses`` base poses and repair each wrap geom
    involved (module docstring); repeat on what remains from new base poses, at most
    ``rounds`` times; then scan the result from ``verify_poses`` further base poses (``after``).
    ``source`` is not changed."""
    bench = _Workbench(source.copy(), variant, jump_poses, jump_steps, seed)
    everything = [m.muscle for m in muscle_joints(bench.model())]
    before = current = bench.jumps(bench.model(), everything)
    repairs, unrepaired = [], []
    for round_ in range(rounds):
        if not len(current):
            break
        known = _geom_names(bench.model())
        for geoms, causes in _mirrored_groups(current, known):
            found = repair_group(bench, geoms, causes)
            if progress:
                progress(1)
            if not found:
                unrepaired += geoms  # kept only where jumps remain at the end
                continue
            bench.source = bench.with_changes([(r.geom, r.geom_row, r.site_rows) for r in found])
            repairs += found
        bench.seed = seed + 1000 * (round_ + 1)  # new base poses: find what these missed
        current = bench.jumps(bench.model(), everything)
    verify = _Workbench(bench.source, variant, verify_poses, jump_steps, seed + 12345)
    after = verify.jumps(verify.model(), everything)
    return PathRepairs(variant, bench.source, repairs, before, after,
                       sorted(set(unrepaired) & {g for g, _, _ in _geoms_with_jumps(after)}))

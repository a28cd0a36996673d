"""Each ellipsoid's and torus's MuJoCo stand-in chosen by the length error against OpenSim.

For every such wrap object (``opensim.wrap_stand_ins.candidates``), the model is converted with
each candidate in its place, the others as chosen so far, and the candidate whose lengths of the
muscles wrapping over the object are closest to OpenSim's over the given poses (RMS over those
muscles and poses) is kept. Objects are visited in model order, twice over when muscles share
objects (a later choice can change an earlier one's best). The reason noted per object names
each of its muscles' RMS error with the chosen stand-in, the rule's and the runner-up's.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.opensim.importer import osim_to_spec
from workbench.opensim.validation import mujoco_lengths, opensim_lengths
from workbench.opensim.wrap_stand_ins import ELLIPSOID, TORUS, StandIn, candidates, rule_stand_in
from workbench.osim_files import load_osim, vec3


def stand_in_objects(osim_model) -> dict[str, tuple[str, np.ndarray | None, list[str]]]:
    """Active ellipsoids and tori: name -> (kind, semi-axes or inner and outer radius (m),
    muscles over it)."""
    import opensim

    found = {}
    for body in osim_model.getBodySet():
        for wrap in body.getWrapObjectSet():
            kind = wrap.getConcreteClassName()
            if kind not in (ELLIPSOID, TORUS) or not wrap.get_active():
                continue
            if kind == ELLIPSOID:
                dimensions = vec3(opensim.WrapEllipsoid.safeDownCast(wrap).get_dimensions())
            else:
                torus = opensim.WrapTorus.safeDownCast(wrap)
                dimensions = np.array([torus.get_inner_radius(), torus.get_outer_radius()])
            found[wrap.getName()] = (kind, dimensions, [])
    for muscle in osim_model.getMuscles():
        wraps = muscle.getGeometryPath().getWrapSet()
        for index in range(wraps.getSize()):
            name = wraps.get(index).getWrapObjectName()
            if name in found and muscle.getName() not in found[name][2]:
                found[name][2].append(muscle.getName())
    return found


def _lengths(path, chosen: dict[str, StandIn], poses, muscles, moving_points,
             fit_ranges) -> np.ndarray:
    converted = osim_to_spec(path, moving_points=moving_points, fit_ranges=fit_ranges,
                             stand_ins={name: (stand_in, "") for name, stand_in in chosen.items()})
    converted.spec.compiler.LRopt.mode = mujoco.mjtLRMode.mjLRMODE_NONE
    return mujoco_lengths(converted.spec.compile(), poses, muscles)


def _rms_mm(lengths: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per muscle (column), the RMS difference in mm."""
    return 1000 * np.sqrt(((lengths - target) ** 2).mean(axis=0))


def choose_stand_ins(path: Path | str, poses: pd.DataFrame, pose_label: str,
                     moving_points: str = "fixed", fit_ranges: dict | None = None,
                     progress=None) -> dict[str, tuple[StandIn, str]]:
    """Per ellipsoid and torus of the model at ``path``: the chosen stand-in and the reason
    (noted by the import), chosen over ``poses`` (coordinate columns, rad or m; described by
    ``pose_label`` in the reason), the model converted as the import will (``moving_points``,
    ``fit_ranges``: ``osim_to_spec``'s). Objects no muscle wraps over keep the rule's stand-in.
    ``progress``: called with a line per object tried (about 1 s per candidate on Rankin's)."""
    osim_model = load_osim(path)
    objects = stand_in_objects(osim_model)
    chosen = {name: rule_stand_in(kind, dims) for name, (kind, dims, _) in objects.items()}
    rule, scores = dict(chosen), {}
    muscles = sorted({m for _, _, used in objects.values() for m in used})
    if not muscles:
        return {}
    target = opensim_lengths(osim_model, poses, muscles)
    shared = len(muscles) < sum(len(used) for _, _, used in objects.values())
    for _ in range(2 if shared else 1):
        for name, (kind, dims, used) in objects.items():
            if not used:
                continue
            columns = [muscles.index(m) for m in used]
            if progress is not None:
                progress(f"stand-ins: trying {len(candidates(kind, dims))} for {name!r} "
                         f"({', '.join(used)})")
            scores[name] = {}
            for candidate in candidates(kind, dims):
                lengths = _lengths(path, chosen | {name: candidate}, poses, muscles,
                                   moving_points, fit_ranges)
                scores[name][candidate] = _rms_mm(lengths[:, columns], target[:, columns])
            chosen[name] = min(scores[name], key=lambda c: float(np.sqrt(
                (scores[name][c] ** 2).mean())))
    return {name: (chosen[name], _reason(objects[name][2], scores, name, chosen[name],
                                         rule[name], pose_label))
            for name in objects if name in scores}


def _reason(muscles, scores, name, best: StandIn, rule: StandIn, pose_label: str) -> str:
    """The chosen stand-in's RMS error per muscle, the rule's and the runner-up's."""
    def errors(stand_in):
        return ", ".join(f"{e:.1f}" for e in scores[name][stand_in])

    overall = {c: float(np.sqrt((e ** 2).mean())) for c, e in scores[name].items()}
    ranked = sorted(overall, key=overall.get)
    ours = ", ".join(f"{m} {e:.1f}" for m, e in zip(muscles, scores[name][best]))
    against = "the default rule's choice too" if best == rule else \
        f"the default rule's {rule.describe()}: {errors(rule)} mm"
    if len(ranked) > 1 and ranked[1] != rule:
        against += f"; next best {ranked[1].describe()}: {errors(ranked[1])} mm"
    return (f"chosen of {len(scores[name])} stand-ins by the length against OpenSim over "
            f"{pose_label}: RMS {ours} mm ({against})")

"""Another order for a body's hinges: the same joint, parametrised differently.

A body turned by three hinges about its own x, y and z axes (the published ostrich's hips: x, y, z
in that order) reaches the same orientations in any order of the three, but its angles mean
different things, its limits bound a different set of orientations, and its gimbal lock sits
elsewhere: a hip that flexes by its middle hinge (x, y, z) locks at 90 degrees of flexion, where
a running bird's femur is; flexion first (y, x, z, as OpenSim's hips turn) locks at 90 degrees
of abduction instead.

:func:`with_hinge_order` gives a copy of a :class:`~workbench.build.source.ModelSource` whose
``joints`` table lists the named bodies' hinges in a new order (and, optionally, new limits);
everything else, muscles included, is unchanged, so the built model has the same bodies, paths
and actuators. :func:`workbench.kinematics.reordered_qpos` converts joint positions between the
two parametrisations, orientation for orientation.
"""

from __future__ import annotations

from workbench.build.source import ModelSource


def with_hinge_order(source: ModelSource, orders: dict[str, tuple[str, ...]],
                     ranges: dict[str, tuple[float, float]] | None = None) -> ModelSource:
    """A copy of ``source`` with each body's hinges in ``orders`` (body name -> its joints'
    names, first applied first), and the joint limits in ``ranges`` (joint name -> (low, high),
    rad) replaced. A body's order must name each of its joints once, in every variant that has
    them; raises ValueError naming the body or joint otherwise."""
    moved = source.copy()
    joints = moved.tables["joints"]
    for body, order in orders.items():
        rows = joints.index[joints.body == body].tolist()
        if not rows:
            raise ValueError(f"with_hinge_order: no joints on body {body!r}")
        names = joints.loc[rows, "name"].tolist()
        if sorted(names) != sorted(order) or len(set(order)) != len(order):
            raise ValueError(f"with_hinge_order: body {body!r} has the joints "
                             f"{', '.join(names)}; the order {', '.join(order)} must name each once")
        if any(joints.loc[rows, "type"] != "hinge"):
            raise ValueError(f"with_hinge_order: body {body!r} has joints other than hinges")
        if joints.loc[rows, "variants"].nunique() != 1:
            raise ValueError(f"with_hinge_order: body {body!r}'s joints belong to different "
                             "variants; reorder them in the tables instead")
        index = joints.index.tolist()
        label = dict(zip(names, rows))
        for position, name in zip(sorted(rows), order):
            index[position] = label[name]
        joints = moved.tables["joints"] = joints.loc[index].reset_index(drop=True)
    for name, (low, high) in (ranges or {}).items():
        row = joints.index[joints.name == name]
        if len(row) == 0:
            raise ValueError(f"with_hinge_order: no joint {name!r} to give a range")
        if not low < high:
            raise ValueError(f"with_hinge_order: joint {name!r}'s range {low}…{high} is empty")
        joints.loc[row, ["range_lo", "range_hi"]] = [low, high]
        joints.loc[row, "limited"] = "true"
    return moved


DERIVED_KEYS = {"model_name", "base", "hinge_order", "joint_ranges_rad", "description"}


def derived_variant(source: ModelSource, variant: str) -> tuple[ModelSource, str]:
    """The source and variant to build for ``variant``: itself, or, for a variant that
    ``model.yaml`` derives from another (``base``) by a ``hinge_order`` (body -> its joints in
    order) and ``joint_ranges_rad`` (joint -> [low, high]), that other variant of the source
    ``with_hinge_order`` gives. Raises TableError naming model.yaml on a bad entry."""
    from workbench.build.tables import TableError

    entry = source.settings.get("variants", {}).get(variant) or {}
    if "base" not in entry:
        return source, variant
    where = source.origin.get("settings", "model.yaml")
    unknown = sorted(set(entry) - DERIVED_KEYS)
    base = entry["base"]
    problem = (f"unknown key(s) {', '.join(unknown)} (a derived variant takes "
               f"{', '.join(sorted(DERIVED_KEYS))})" if unknown else
               f"base {base!r} is not a variant of its own tables"
               if base not in source.variants or "base" in (source.settings["variants"][base] or {})
               else None)
    if problem:
        raise TableError(where, f"variant {variant}: {problem}")
    try:
        orders = {body: tuple(joints) for body, joints in (entry.get("hinge_order") or {}).items()}
        ranges = {joint: (float(low), float(high))
                  for joint, (low, high) in (entry.get("joint_ranges_rad") or {}).items()}
        return with_hinge_order(source, orders, ranges), base
    except (TypeError, ValueError) as error:
        raise TableError(where, f"variant {variant}: {error}") from None

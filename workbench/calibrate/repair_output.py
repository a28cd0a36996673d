"""Repaired tables as a new variant beside the original, and the repair report.

``split_variant`` keeps the original rows under a new variant name (``keep_as``, e.g.
``published``) and gives the repaired variant (e.g. ``full``) new rows wherever a repair changed
one, so the original model stays buildable and comparable. Lengths in metres.
"""

from __future__ import annotations

import io

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.build.importer import merge_variants
from workbench.build.source import TABLE_COLUMNS, ModelSource
from workbench.calibrate.path_repairs import PathRepairs, Repair, involving
from workbench.errors import WorkbenchError
from workbench.kinematics import dense_tendon_jacobian


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (np.isnan(a) and np.isnan(b))
    return a == b


def _row_changed(before: pd.Series, after: pd.Series) -> bool:
    return any(not _same(before[c], after[c]) for c in before.index if c != "variants")


def split_variant(original: ModelSource, repaired: PathRepairs, keep_as: str) -> ModelSource:
    """``original`` plus variant ``keep_as`` (the repaired variant's rows as they were); rows
    that a repair changed become new rows of the repaired variant only."""
    variant, every = repaired.variant, original.table_variants
    if keep_as in original.variants:
        raise WorkbenchError(f"variant {keep_as!r} exists already; name another to keep the "
                             f"original {variant!r} as")
    out = original.copy()
    out.settings["variants"][keep_as] = dict(out.settings["variants"][variant])
    order = out.table_variants  # variant names listed in this order, as imported
    for name, frame in out.tables.items():
        if "variants" not in frame.columns:
            continue
        work, rows = repaired.source.tables[name], []
        for index in frame.index:
            row, text = frame.loc[index].copy(), frame.at[index, "variants"]
            names = every if text == "*" else text.split()
            rows.append(row)
            if variant not in names:
                continue
            if _row_changed(frame.loc[index], work.loc[index]):
                row["variants"] = _listed([keep_as if v == variant else v for v in names], order)
                new = work.loc[index].copy()
                new["variants"] = variant
                rows.append(new)
            elif text != "*":
                row["variants"] = _listed(names + [keep_as], order)
        out.tables[name] = as_imported(pd.DataFrame(rows, columns=frame.columns), name, order)
    return out


def _listed(names: list[str], order: list[str]) -> str:
    return " ".join(sorted(set(names), key=order.index))


def as_imported(frame: pd.DataFrame, table: str, order: list[str]) -> pd.DataFrame:
    """A table's rows as ``ostrich-import`` would write them from the built variants (``order``):
    rows equal but for their variants merged, each variant's rows in its order, ``*`` for a row
    in all of them; so that an import of the built models gives the tables back."""
    per_variant = {v: {t: [] for t in TABLE_COLUMNS} for v in order}
    for row in frame.to_dict("records"):
        names = order if row["variants"] == "*" else row["variants"].split()
        plain = {k: v for k, v in row.items() if k != "variants"}
        for variant in names:
            per_variant[variant][table].append(plain)
    return pd.DataFrame(merge_variants(per_variant)[table], columns=frame.columns)


def repairs_table(results: list[PathRepairs]) -> pd.DataFrame:
    """One row per repaired geom and variant: the last change made to it."""
    rows = {}
    for result in results:
        for repair in result.repairs:
            rows[(result.variant, repair.geom)] = {
                "variant": result.variant, "geom": repair.geom, "repair": repair.kind,
                "change": repair.description, "muscles": " ".join(repair.muscles),
                "jumps_before": involving(result.before, {repair.geom}),
                "jumps_after": involving(result.after, {repair.geom}),
                "length_change_rms_m": repair.length_change_rms_m,
                "moment_arm_change_rms_m": repair.moment_arm_change_rms_m}
    return pd.DataFrame(list(rows.values()))


def _reference_pose(model: mujoco.MjModel) -> np.ndarray:
    """qpos0 with every limited joint clipped into its range."""
    pose = model.qpos0.copy()
    for joint in np.flatnonzero(model.jnt_limited):
        address = model.jnt_qposadr[joint]
        pose[address] = np.clip(pose[address], *model.jnt_range[joint])
    return pose


def sweep(model: mujoco.MjModel, muscle: str, joint: str, points: int = 181):
    """(angles, lengths, moment arms) of ``muscle`` over ``joint``'s range from the reference
    pose (rad, m, m; moment arm = -dL/dq)."""
    index, tendon = model.joint(joint).id, model.actuator(muscle).trnid[0]
    address, dof = model.jnt_qposadr[index], model.jnt_dofadr[index]
    angles = np.linspace(*model.jnt_range[index], points)
    data, base, lengths, arms = mujoco.MjData(model), _reference_pose(model), [], []
    for angle in angles:
        data.qpos[:] = base
        data.qpos[address] = angle
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        lengths.append(data.ten_length[tendon])
        arms.append(-dense_tendon_jacobian(model, data)[tendon, dof])
    return angles, np.array(lengths), np.array(arms)


def _shown(result: PathRepairs) -> list[tuple[str, str, Repair]]:
    """One (muscle, joint) per repaired geom of a right/left pair or alone: the muscle and joint
    with most jumps at that geom before the repair."""
    shown, seen = [], set()
    for repair in result.repairs:
        key = repair.geom[2:] if repair.geom[:2] in ("r_", "l_") else repair.geom
        jumps = result.before[result.before.wrap_geoms.str.split().map(
            lambda g, name=repair.geom: name in g)]
        if key in seen or not len(jumps):
            continue
        seen.add(key)
        muscle, joint = jumps.groupby(["muscle", "joint"]).size().idxmax()
        shown.append((muscle, joint, repair))
    return shown


def curves_png(repaired: ModelSource, result: PathRepairs,
               keep_as: str) -> bytes:
    """Length and moment arm before (``keep_as``) and after (the variant) for ``_shown``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    before, after = build_model(keep_as, repaired), build_model(result.variant, repaired)
    shown = _shown(result)
    columns = min(5, max(len(shown), 1))
    groups = -(-max(len(shown), 1) // columns)
    figure, axes = plt.subplots(2 * groups, columns, figsize=(3.3 * columns, 5.0 * groups),
                                squeeze=False)
    for panel, (muscle, joint, repair) in enumerate(shown):
        top, column = 2 * (panel // columns), panel % columns
        for model, label, style in ((before, keep_as, "-"), (after, "repaired", "--")):
            angles, lengths, arms = sweep(model, muscle, joint)
            axes[top, column].plot(angles, lengths, style, label=label)
            axes[top + 1, column].plot(angles, arms * 1000, style, label=label)
        axes[top, column].set_title(f"{muscle}: {repair.kind}\n({repair.geom})", fontsize=8)
        axes[top + 1, column].set_xlabel(f"{joint} (rad)", fontsize=8)
        axes[top, column].set_ylabel("length (m)", fontsize=8)
        axes[top + 1, column].set_ylabel("moment arm (mm)", fontsize=8)
    for panel in range(len(shown), groups * columns):
        for row in (0, 1):
            axes[2 * (panel // columns) + row, panel % columns].axis("off")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"{result.variant}: muscle paths before and after the wrap repairs (one "
                    "muscle and joint per repair, other joints at the reference pose)", fontsize=9)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=80)
    plt.close(figure)
    return buffer.getvalue()

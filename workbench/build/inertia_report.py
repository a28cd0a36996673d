"""The inertia report: computed segment inertia against the published MuJoCo model and an
OpenSim model, per segment (``ostrich-inertia-report``).

For every body that ``specs/inertia.csv`` computes: mass (kg), centre of mass
(m, MuJoCo body frame) and principal moments (kg m², ascending) of the flesh
envelope, of the tabulated (published) model, and of the matching body of an
OpenSim model when one is given. OpenSim's body frames differ from MuJoCo's,
so against OpenSim the COM is compared as its distance from the body origin
and the moments as principal values (both frame-free).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.build.builder import build_model, build_spec
from workbench.build.source import PROJECT_ROOT, load_source
from workbench.config import ModelOptions, option, path_field
from workbench.errors import WorkbenchError, check_names
from workbench.figures import png_bytes
from workbench.osim_files import read_osim_bodies, tensor
from workbench.outputs import FORCE_HELP

RANKIN_OSIM = PROJECT_ROOT / "reference_data" / "rankin2016" / "Rankin2016_Ostrich.osim"


@dataclass
class InertiaReportConfig(ModelOptions):
    """What ``ostrich-inertia-report`` compares and where it writes ``inertia.csv`` and
    ``inertia.png``."""

    out: Path | None = path_field("folder for inertia.csv and inertia.png", required=True)
    osim: str = option("OpenSim model to compare with, or 'none' (default: Rankin et al. "
                       "2016's ostrich, vendored in reference_data/rankin2016/)", str(RANKIN_OSIM))
    osim_body: list[str] = option("MuJoCo body matched to an OpenSim body, as MUJOCO=OSIM "
                                  "(others match by name, ignoring case)", ["ostrich=pelvis"])
    force: bool = option(FORCE_HELP, False)


@dataclass
class InertiaReport:
    table: pd.DataFrame
    figure_png: bytes
    notes: list[str] = field(default_factory=list)


def _properties(model: mujoco.MjModel, body: str) -> tuple[float, np.ndarray, np.ndarray]:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    return (float(model.body_mass[index]), model.body_ipos[index].copy(),
            np.sort(model.body_inertia[index]))


def _osim_rows(config: InertiaReportConfig, bodies: list[str]) -> dict[str, pd.Series]:
    frame = read_osim_bodies(config.osim)
    by_lower = {name.lower(): row for name, row in frame.set_index("body").iterrows()}
    for item in config.osim_body:
        if "=" not in item:
            raise WorkbenchError(f"--osim-body {item}: give MUJOCO=OSIM (e.g. ostrich=pelvis)")
    pairs = dict(item.split("=", 1) for item in config.osim_body)
    check_names(pairs, bodies, "body of the model", "--osim-body")
    check_names([name.lower() for name in pairs.values()], by_lower, "OpenSim body (any case)",
                "--osim-body")
    matched = {}
    for body in bodies:
        row = by_lower.get(pairs.get(body, body).lower())
        if row is not None:
            matched[body] = row
    return matched


def _segment_row(body: str, computed, tabulated, osim_row) -> dict:
    mass, com, moments = _properties(computed, body)
    mass_pub, com_pub, moments_pub = _properties(tabulated, body)
    row = {"body": body, "computed_mass_kg": mass, "published_mass_kg": mass_pub,
           "mass_error_pct": 100 * (mass / mass_pub - 1),
           **{f"computed_com_{a}_m": v for a, v in zip("xyz", com)},
           **{f"published_com_{a}_m": v for a, v in zip("xyz", com_pub)},
           "com_error_mm": 1000 * float(np.linalg.norm(com - com_pub))}
    for k in range(3):
        row[f"computed_i{k + 1}_kg_m2"], row[f"published_i{k + 1}_kg_m2"] = moments[k], moments_pub[k]
        row[f"i{k + 1}_error_pct"] = 100 * (moments[k] / moments_pub[k] - 1)
    if osim_row is not None:
        osim_com = np.array([osim_row[f"com_{a}_m"] for a in "xyz"])
        row.update({"osim_body": osim_row.name, "osim_mass_kg": osim_row["mass_kg"],
                    "osim_mass_error_pct": 100 * (mass / osim_row["mass_kg"] - 1),
                    "computed_com_distance_m": float(np.linalg.norm(com)),
                    "osim_com_distance_m": float(np.linalg.norm(osim_com))})
        for k, value in enumerate(np.linalg.eigvalsh(tensor(osim_row))):
            row[f"osim_i{k + 1}_kg_m2"] = value
    return row


def run(config: InertiaReportConfig) -> InertiaReport:
    """Compare the computed inertia of every ``inertia.csv`` body (see module docstring)."""
    source = load_source(config.tables, config.specs)
    notes: list[str] = []
    listed = list(source.tables["inertia"]["body"])  # names checked before the builds
    osim = {} if config.osim.lower() == "none" else _osim_rows(config, listed)
    computed = build_spec(config.variant, source, "computed", notes).compile()
    tabulated = build_model(config.variant, source)
    present = {mujoco.mj_id2name(computed, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(computed.nbody)}
    bodies = [b for b in source.tables["inertia"]["body"] if b in present]
    if not bodies:
        raise WorkbenchError(f"no body of variant {config.variant!r} is listed in inertia.csv")
    rows = [_segment_row(b, computed, tabulated, osim.get(b)) for b in bodies]
    table = pd.DataFrame(rows)
    total = {"body": "total (listed bodies)", "computed_mass_kg": table.computed_mass_kg.sum(),
             "published_mass_kg": table.published_mass_kg.sum()}
    total["mass_error_pct"] = 100 * (total["computed_mass_kg"] / total["published_mass_kg"] - 1)
    whole = {"body": "whole model", "computed_mass_kg": float(computed.body_mass.sum()),
             "published_mass_kg": float(tabulated.body_mass.sum())}
    whole["mass_error_pct"] = 100 * (whole["computed_mass_kg"] / whole["published_mass_kg"] - 1)
    table = pd.concat([table, pd.DataFrame([total, whole])], ignore_index=True)
    return InertiaReport(table, _figure(table.iloc[:-2]), notes)


def _figure(table: pd.DataFrame) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = table[~table.body.str.startswith("l_")].reset_index(drop=True)
    x = np.arange(len(shown))
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    width = 0.28
    axes[0].bar(x - width, shown.computed_mass_kg, width, label="computed (envelope)")
    axes[0].bar(x, shown.published_mass_kg, width, label="published MuJoCo model")
    if "osim_mass_kg" in shown:
        axes[0].bar(x + width, shown.osim_mass_kg, width, label="OpenSim model")
    axes[0].set(yscale="log", ylabel="mass (kg)")
    axes[0].legend(fontsize=8, loc="upper right")
    for k, marker in enumerate("ov^"):
        axes[1].plot(x, shown[f"computed_i{k + 1}_kg_m2"] / shown[f"published_i{k + 1}_kg_m2"],
                     marker, label=f"principal moment {k + 1} (ascending)")
    axes[1].axhline(1.0, color="grey", lw=0.8)
    axes[1].set(yscale="log", ylabel="computed / published")
    axes[1].legend(fontsize=8)
    axes[2].bar(x, shown.com_error_mm, 0.6, color="C3")
    axes[2].set(ylabel="COM offset from\npublished (mm)")
    axes[2].set_xticks(x, shown.body, rotation=60, ha="right", fontsize=8)
    fig.suptitle("Segment inertia from flesh envelopes around the bone meshes (left side "
                 "mirrors the right)")
    fig.tight_layout()
    return png_bytes(fig)

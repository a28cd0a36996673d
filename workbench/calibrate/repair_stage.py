"""``ostrich-repair-paths``: find the wrap geoms that make muscle lengths jump, repair them, and
write the repaired tables (the original variant kept under a new name) with a report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from workbench.build.source import load_source
from workbench.build.writer import source_files
from workbench.calibrate.path_repairs import repair_paths
from workbench.calibrate.repair_output import curves_png, repairs_table, split_variant
from workbench.config import option, path_field
from workbench.errors import WorkbenchError
from workbench.outputs import FORCE_HELP, check_new_output

REPORT = "path_repairs"
"""The report's folder inside ``--out``."""


@dataclass
class RepairPathsConfig:
    """What ``ostrich-repair-paths`` reads, repairs and writes."""

    out: Path | None = path_field("new folder: muscle_tables/ and specs/ (the repaired tables) "
                                  f"and {REPORT}/ (the report)", required=True)
    force: bool = option(FORCE_HELP, False)
    tables: Path | None = path_field("muscle tables folder (default: the project's muscle_tables/)")
    specs: Path | None = path_field("skeleton specs folder (default: the project's specs/)")
    repair: list[str] = option("VARIANT=KEEP_AS: repair VARIANT, keeping its original rows as "
                               "variant KEEP_AS (repeatable)", ["full=published"])
    jump_poses: int = option("random base poses from which every crossed joint is swept for "
                             "muscle-length jumps, per repair round", 10)
    jump_steps: int = option("steps of each path-jump sweep over a joint's range", 100)
    verify_poses: int = option("further base poses of the final scan of the repaired model", 20)
    rounds: int = option("repair rounds, each from new base poses", 3)
    seed: int = option("random seed of the base poses", 0)
    progress: bool = option("show progress bars", False)


@dataclass
class RepairPathsResult:
    results: list
    """One ``PathRepairs`` per repaired variant."""
    files: dict[Path, bytes | str]


def _pairs(config: RepairPathsConfig) -> list[tuple[str, str]]:
    pairs = []
    for item in config.repair:
        variant, _, keep = item.partition("=")
        if not variant or not keep:
            raise WorkbenchError(f"--repair {item!r}: give VARIANT=KEEP_AS, e.g. full=published")
        pairs.append((variant, keep))
    return pairs


def _checked_pairs(config: RepairPathsConfig, source) -> list[tuple[str, str]]:
    """The ``--repair`` pairs, each naming a variant of the tables (not one ``model.yaml``
    derives from another) and a new name to keep it."""
    pairs, variants = _pairs(config), source.table_variants
    keeps = [keep for _, keep in pairs]
    for variant, keep in pairs:
        if variant not in variants:
            raise WorkbenchError(f"--repair {variant}={keep}: no variant {variant!r} with rows of "
                                 f"its own (the tables have {', '.join(variants)})")
        if keep in source.variants or keeps.count(keep) > 1:
            raise WorkbenchError(f"--repair {variant}={keep}: variant {keep!r} exists already; "
                                 f"name another to keep the original {variant!r} as")
    return pairs


def run_repair(config: RepairPathsConfig) -> RepairPathsResult:
    """Repair each ``--repair`` variant in turn (``workbench.calibrate.path_repairs``)."""
    if config.out is None:
        raise WorkbenchError("give --out FOLDER (a new folder)")
    for name in ("jump_poses", "jump_steps", "verify_poses", "rounds"):
        if getattr(config, name) < 1:
            raise WorkbenchError(f"--{name.replace('_', '-')} must be at least 1")
    check_new_output(config.out, directory=True, force=config.force)
    source = load_source(config.tables, config.specs)
    pairs = _checked_pairs(config, source)
    results, report = [], Path(config.out) / REPORT
    files: dict[Path, bytes | str] = {}
    for variant, keep in pairs:
        with tqdm(desc=f"repairing {variant}", disable=not config.progress) as bar:
            result = repair_paths(source, variant, config.jump_poses, config.jump_steps,
                                  config.seed, config.rounds, config.verify_poses, bar.update)
        source = split_variant(source, result, keep)
        results.append(result)
        files[report / f"{variant}_moment_arms.png"] = curves_png(source, result, keep)
        for name, table in (("before", result.before), ("after", result.after)):
            files[report / f"{variant}_path_jumps_{name}.csv"] = table.to_csv(index=False)
    table = repairs_table(results)
    files[report / "repairs.csv"] = table.to_csv(index=False, float_format="%.6g")
    files[report / "README.md"] = readme(config, results, table)
    files.update(source_files(source, Path(config.out) / "muscle_tables",
                              Path(config.out) / "specs", _header(config, source)))
    return RepairPathsResult(results, files)


def _header(config: RepairPathsConfig, source) -> str:
    previous = Path(source.origin.get("bodies", "specs/bodies.csv")).parent / "model.yaml"
    lines = [line[2:] for line in previous.read_text().splitlines() if line.startswith("# ")] \
        if previous.is_file() else []
    return "\n".join(lines + [f"Wrap repairs by ostrich-repair-paths --repair "
                              f"{' --repair '.join(config.repair)} (report: path_repairs/ of its --out)."])



def readme(config: RepairPathsConfig, results: list, table) -> str:
    """The report's summary: the command, jumps before and after, each repair."""
    lines = ["# Wrap repairs", "",
             f"Made by `ostrich-repair-paths --repair {' --repair '.join(config.repair)}` "
             f"(base poses: {config.jump_poses} per round, at most {config.rounds} rounds, "
             f"then {config.verify_poses} others; seed {config.seed}). Method: the module "
             "docstring of `workbench.calibrate.path_repairs`.", ""]
    for result in results:
        lines += [f"- `{result.variant}`: {len(result.before)} jumps in "
                  f"{result.before.muscle.nunique() if len(result.before) else 0} muscles "
                  f"before; {len(result.after)} in the final scan; "
                  f"{len(result.repairs)} wrap geoms repaired"
                  + (f"; not repaired: {', '.join(result.unrepaired)}" if result.unrepaired
                     else "") + "."]
    lines += ["", "| variant | wrap geom | repair | change | jumps before | length change "
              "RMS (mm) | moment-arm change RMS (mm) |", "|---|---|---|---|---|---|---|"]
    for row in table.itertuples():
        lines.append(f"| {row.variant} | `{row.geom}` | {row.repair} | {row.change} | "
                     f"{row.jumps_before} | {row.length_change_rms_m * 1000:.1f} | "
                     f"{row.moment_arm_change_rms_m * 1000:.1f} |")
    lines += ["", "Changes are RMS over random poses within the joint limits, over the muscles "
              "that use the geom or its side site, against the path before the repair. "
              "Files: `repairs.csv` (this table), `VARIANT_path_jumps_before.csv` and "
              "`_after.csv` (columns as `ostrich-calibrate`'s `path_jumps.csv`), "
              "`VARIANT_moment_arms.png` (length and moment arm before and after, one muscle "
              "and joint per repair)."]
    return "\n".join(lines) + "\n"

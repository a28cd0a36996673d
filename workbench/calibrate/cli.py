"""``ostrich-calibrate``: parse, calibrate, write the report, optionally the tables."""

from __future__ import annotations

from workbench.build.source import DEFAULT_TABLES
from workbench.calibrate.repair_stage import REPORT, RepairPathsConfig, run_repair
from workbench.calibrate.report import write_outputs
from workbench.calibrate.stage import CalibrateConfig, run
from workbench.calibrate.writeback import write_back
from workbench.config import parse_config, run_cli
from workbench.outputs import replace_directory


def main(argv: list[str] | None = None) -> int:
    config = parse_config(CalibrateConfig, argv, "ostrich-calibrate",
                          "Calibrate muscle length ranges by sampling joint poses within their "
                          "limits and refining each extreme with the tendon Jacobian.")

    def calibrate():
        result = run(config)
        ok = int((result.ranges.status == "ok").sum())
        timing = ", ".join(f"{k} {v:.1f} s" for k, v in result.seconds.items())
        print(f"calibrated {ok} of {len(result.ranges)} muscles ({timing}, "
              f"{result.evaluations} model evaluations)")
        for problem in result.problems:
            print(f"problem: {problem}")
        if config.out:
            write_outputs(result, config.out, config.figures, force=config.force)
            print(f"wrote {config.out}/length_ranges.csv and {config.out}/report.html")
        if config.write_tables:
            table = (config.tables or DEFAULT_TABLES) / "muscles.csv"
            diff = write_back(result.ranges, table)
            for line in diff:
                print(f"  {line}")
            print(f"updated {len(diff)} value(s) in {table}" if diff else f"{table} unchanged")

    return run_cli(calibrate)


def repair_main(argv: list[str] | None = None) -> int:
    """``ostrich-repair-paths``: see ``workbench.calibrate.repair_stage``."""
    config = parse_config(RepairPathsConfig, argv, "ostrich-repair-paths",
                          "Find the wrap geoms that make muscle-tendon lengths jump within the "
                          "joint limits, repair each with the least change that removes its "
                          "jumps, and write the repaired tables with the original variant kept "
                          "under another name.")

    def repair():
        result = run_repair(config)
        for found in result.results:
            print(f"{found.variant}: {len(found.before)} jumps before, {len(found.repairs)} "
                  f"repairs, {len(found.after)} jumps in the final scan"
                  + (f"; not repaired: {', '.join(found.unrepaired)}" if found.unrepaired else ""))
            for repair in found.repairs:
                print(f"  {repair.geom}: {repair.kind}, {repair.description} (lengths change "
                      f"{repair.length_change_rms_m * 1000:.1f} mm RMS)")
        replace_directory(config.out, result.files, f"{REPORT}/repairs.csv", force=config.force)
        print(f"wrote {config.out}")

    return run_cli(repair)

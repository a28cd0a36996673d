"""``ostrich-calibrate``: parse, calibrate, write the report, optionally the tables."""

from __future__ import annotations


from workbench.build.source import DEFAULT_TABLES
from workbench.errors import TableError
from workbench.calibrate.report import write_outputs
from workbench.calibrate.stage import CalibrateConfig, run
from workbench.calibrate.writeback import write_back
from workbench.config import parse_config, run_cli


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
            write_outputs(result, config.out, config.figures)
            print(f"wrote {config.out}/length_ranges.csv and {config.out}/report.html")
        if config.write_tables:
            table = (config.tables or DEFAULT_TABLES) / "muscles.csv"
            diff = write_back(result.ranges, table)
            for line in diff:
                print(f"  {line}")
            print(f"updated {len(diff)} value(s) in {table}" if diff else f"{table} unchanged")

    return run_cli(calibrate, (TableError, ValueError, FileNotFoundError))

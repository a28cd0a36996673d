"""``ostrich-emg-report``: excitations file -> EMG comparison report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from workbench.build.tables import TableError
from workbench.config import option, parse_config, path_field, run_cli


@dataclass
class EmgReportConfig:
    """What ``ostrich-emg-report`` reads and writes."""

    excitations: Path = path_field("per-frame excitations (.npz from ostrich-static-opt or a rollout)")
    out: Path = path_field("folder for report.html, timing.csv, metrics.csv and figures/",
                           Path("out/emg_report"))
    on: float = option("an excitation counts as on above this", 0.1)
    off: float = option("... and off again below this", 0.05)
    muscle_map: Path | None = path_field("reference-to-model muscle map (default: the project's)")


def main(argv: list[str] | None = None) -> int:
    config = parse_config(EmgReportConfig, argv, "ostrich-emg-report",
                          "Compare simulated excitations with bird EMG timing; write a report.")

    def report():
        from workbench.emg.compare import ExcitationFileError, compare, load_excitations, peer_metrics
        from workbench.emg.reference import load_muscle_map
        from workbench.emg.report import write_report

        if config.excitations is None:
            raise ExcitationFileError("--excitations FILE is required")
        comparison = compare(load_excitations(config.excitations), config.on, config.off,
                             mapping=load_muscle_map(config.muscle_map))
        write_report(comparison, peer_metrics(), config.out)
        emg = comparison.metrics[comparison.metrics.source.str.startswith("EMG")]
        print(f"{comparison.strides} strides; mean Jaccard with EMG {emg.jaccard.mean():.2f}, "
              f"mean onset error {emg.onset_error_pct.mean():.1f} % of the cycle")
        for ref, missing in comparison.unmapped.items():
            print(f"unmapped: {ref} -> {' '.join(missing)} (not in the model)")
        print(f"wrote {config.out}/report.html")

    return run_cli(report, (ValueError, FileNotFoundError, TableError))

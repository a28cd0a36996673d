"""The EMG report of several static optimisations, as files for a study's output, and the
per-variant Jaccard it gives (what ``ostrich-emg-report`` writes for the same results)."""

from __future__ import annotations

import io
from pathlib import Path

import pandas as pd

from workbench.emg.compare import combine, compare, peer_metrics
from workbench.emg.reference import load_muscle_map, load_reference
from workbench.emg.report import report_files
from workbench.inverse.static_optimization import StaticOptimizationResult, result_arrays


def emg_report(results: dict[str, StaticOptimizationResult], folder: str,
               muscle_map: Path | None = None, command: str = "") -> tuple[dict, pd.DataFrame]:
    """The EMG report (``workbench.emg.report``) of ``results`` (label: result) as files under
    ``folder`` (relative names), and its per-muscle summary table (the report's
    ``summary.csv``: a ``jaccard (LABEL)`` column per result)."""
    reference, described = load_reference()
    mapping = load_muscle_map(muscle_map)
    comparison = combine([compare(result_arrays(result), reference=reference, mapping=mapping,
                                  source=label, sources=described)
                          for label, result in results.items()])
    files = report_files(comparison, peer_metrics(reference, described), Path(folder),
                         provenance={"command": command,
                                     "inputs": [str(muscle_map)] if muscle_map else []})
    files = {str(path): content for path, content in files.items()}
    return files, pd.read_csv(io.StringIO(files[f"{folder}/summary.csv"]))


def with_jaccard(rows: list[dict], summary: pd.DataFrame) -> list[dict]:
    """``rows`` (one per ``variant``) with the mean and per-muscle Jaccard of an EMG report's
    ``summary`` table."""
    for row in rows:
        column = summary[f"jaccard ({row['variant']})"]
        row.update(jaccard_mean=float(column.mean()),
                   **{f"jaccard_{muscle}": value
                      for muscle, value in zip(summary.reference_muscle, column)})
    return rows

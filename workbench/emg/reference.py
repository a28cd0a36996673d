"""Reference EMG timing (Rankin et al. 2016, Figure 3), its sources and the muscle-name mapping.

See ``reference_data/emg/README.md`` for the data's provenance. Bursts that
the published table splits at the cycle's end are joined into one wrapping
interval (``offset_pct < onset_pct``).

Every timing table has a ``sources.csv`` beside it: one row per source it names,
saying whether it is measured EMG (``kind`` emg) or a published simulation
(``simulation``), with the label, the colour (any matplotlib colour) and the
reference the report prints, and optionally the species, speed (m/s), method,
citation, licence and the timing ``file`` that holds it. Adding another study's
timing needs only its two files, no code.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from workbench.errors import TableError, WorkbenchError

DATA = Path(__file__).resolve().parents[2] / "reference_data" / "emg"
TIMING_COLUMNS = ["muscle", "source", "burst", "onset_pct", "offset_pct", "touches_start",
                  "touches_end"]
SOURCE_COLUMNS = ["source", "kind", "label", "colour", "reference"]
SOURCE_DETAILS = ["species", "speed_m_s", "method", "citation", "licence", "file"]
"""Optional columns of a sources table (the project's own has them all): what the report
says of each source; ``file`` names the timing table (beside the sources table) holding it."""
SOURCE_KINDS = ("emg", "simulation")
DEFAULT_TIMING = DATA / "rankin2016_fig3_timing.csv"


def _check_columns(frame: pd.DataFrame, columns: list[str], path: Path) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise TableError(str(path), f"missing column(s) {', '.join(missing)}", column=missing[0])


def _join_split_bursts(rows: pd.DataFrame) -> list[dict]:
    bursts = rows.sort_values("onset_pct").to_dict("records")
    head = [b for b in bursts if b["touches_start"]]
    tail = [b for b in bursts if b["touches_end"]]
    if head and tail and head[0] is not tail[-1]:
        joined = dict(tail[-1], offset_pct=head[0]["offset_pct"])
        bursts = [b for b in bursts if b is not head[0] and b is not tail[-1]] + [joined]
    return sorted(bursts, key=lambda b: b["onset_pct"])


def load_reference_timing(path: Path | str | None = None) -> pd.DataFrame:
    """Timing table: muscle, source, burst (renumbered), onset_pct, offset_pct (joined bursts)."""
    path = Path(path) if path else DEFAULT_TIMING
    if not path.is_file():
        raise FileNotFoundError(f"{path}: reference timing file not found")
    frame = pd.read_csv(path)
    _check_columns(frame, TIMING_COLUMNS, path)
    rows = []
    for (muscle, source), group in frame.groupby(["muscle", "source"], sort=False):
        for number, burst in enumerate(_join_split_bursts(group), start=1):
            rows.append({"muscle": muscle, "source": source, "burst": number,
                         "onset_pct": float(burst["onset_pct"]),
                         "offset_pct": float(burst["offset_pct"])})
    return pd.DataFrame(rows)


def intervals_of(timing: pd.DataFrame, muscle: str, source: str) -> list[tuple[float, float]]:
    """On-intervals (% of cycle) of one reference muscle in one source."""
    mine = timing[(timing.muscle == muscle) & (timing.source == source)]
    return list(zip(mine.onset_pct, mine.offset_pct))


def load_muscle_map(path: Path | str | None = None) -> dict[str, list[str]]:
    """Reference muscle name -> model muscle names (``reference_data/emg/muscle_map.csv``)."""
    path = Path(path) if path else DATA / "muscle_map.csv"
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    _check_columns(frame, ["reference_muscle", "model_muscles"], path)
    return {row.reference_muscle: row.model_muscles.split() for row in frame.itertuples()}


def unmapped(mapping: dict[str, list[str]], model_muscles: set[str]) -> dict[str, list[str]]:
    """Reference muscles whose mapped names are missing from ``model_muscles``."""
    missing = {ref: [m for m in names if m not in model_muscles] for ref, names in mapping.items()}
    return {ref: names for ref, names in missing.items() if names or not mapping[ref]}


def load_sources(path: Path | str) -> pd.DataFrame:
    """A ``sources.csv`` (``SOURCE_COLUMNS``), checked: TableError naming the row and column."""
    path = Path(path)
    if not path.is_file():
        raise TableError(str(path), "not found: every reference timing table needs a "
                         "sources.csv beside it (source, kind, label, colour, reference)")
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    _check_columns(frame, SOURCE_COLUMNS, path)
    for row, record in enumerate(frame.itertuples(), start=2):
        if record.kind not in SOURCE_KINDS:
            raise TableError(str(path), f"kind {record.kind!r} is not one of "
                             f"{', '.join(SOURCE_KINDS)}", line=row, column="kind")
        if not record.source or not record.label:
            raise TableError(str(path), "source and label must not be empty", line=row,
                             column="source" if not record.source else "label")
    duplicated = frame.source[frame.source.duplicated()]
    if len(duplicated):
        raise TableError(str(path), f"source {duplicated.iloc[0]!r} is described twice",
                         column="source")
    _check_details(frame, path)
    return frame[SOURCE_COLUMNS + [c for c in SOURCE_DETAILS if c in frame.columns]]


def _check_details(frame: pd.DataFrame, path: Path) -> None:
    """A speed that is not a number, or a ``file`` that is not there: TableError naming the
    row and column."""
    for row, record in enumerate(frame.to_dict("records"), start=2):
        speed = record.get("speed_m_s", "")
        if speed:
            try:
                value = float(speed)
            except ValueError:
                value = float("nan")
            if not (value >= 0 and value < 100):
                raise TableError(str(path), f"speed_m_s {speed!r} is not a speed in m/s",
                                 line=row, column="speed_m_s")
        name = record.get("file", "")
        if name and not (path.parent / name).is_file():
            raise TableError(str(path), f"file {name!r} is not in {path.parent}", line=row,
                             column="file")


def load_reference(paths=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Timing and source descriptions of one or more timing tables (default: Rankin et al.'s
    Fig. 3), each with the ``sources.csv`` of its folder. A source may appear in one table only,
    and every source a table names must be described."""
    paths = [Path(p) for p in (paths or [DEFAULT_TIMING])]
    timings, described = [], []
    for path in paths:
        timing = load_reference_timing(path)
        sources = load_sources(path.parent / "sources.csv")
        missing = sorted(set(timing.source) - set(sources.source))
        if missing:
            raise TableError(str(path.parent / "sources.csv"), f"no row for source "
                             f"{missing[0]!r} of {path.name}", column="source")
        timings.append(timing)
        described.append(sources[sources.source.isin(set(timing.source))])
    timing, sources = pd.concat(timings, ignore_index=True), pd.concat(described, ignore_index=True)
    twice = sources.source[sources.source.duplicated()]
    if len(twice):
        raise WorkbenchError(f"source {twice.iloc[0]!r} appears in two --reference-timing tables")
    return timing, sources


def measured_sources(sources: pd.DataFrame) -> list[str]:
    """The sources that are measured EMG."""
    return sources.source[sources.kind == "emg"].tolist()

"""``ostrich-emg-report``: excitations file -> EMG comparison report."""

from __future__ import annotations

import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from workbench.config import option, parse_config, path_field, run_cli
from workbench.emg.compare import (
    SIMULATED_SOURCE,
    ExcitationFileError,
    combine,
    compare,
    joint_damping_note,
    joint_damping_text,
    load_excitations,
    peer_metrics,
)
from workbench.emg.raw import emg_timing, load_emg_c3d, load_emg_csv, load_events_csv
from workbench.emg.reference import load_muscle_map, load_reference
from workbench.emg.report import write_report
from workbench.errors import WorkbenchError
from workbench.gait import NoStrideError
from workbench.outputs import FORCE_HELP, check_output


@dataclass
class EmgReportConfig:
    """What ``ostrich-emg-report`` reads and writes."""

    excitations: list[str] = option("per-frame excitations (.npz from ostrich-static-opt or a "
                                    "rollout), as FILE or LABEL=FILE; repeat to compare several",
                                    [], required=True)
    out: Path = path_field("folder for report.html, timing.csv, metrics.csv and figures/",
                           Path("out/emg_report"))
    on: float = option("an excitation counts as on above this", 0.1)
    off: float = option("... and off again below this", 0.05)
    muscle_map: Path | None = path_field("reference-to-model muscle map (default: the project's)")
    reference_timing: list[Path] = option(
        "published timing table (CSV: muscle, source, burst, onset_pct, offset_pct, "
        "touches_start, touches_end) with a sources.csv beside it saying which sources are "
        "measured EMG; repeat to add studies (default: Rankin et al. 2016 Fig. 3)", [])
    emg_csv: Path | None = path_field("your own raw EMG: CSV of time_s and one column per muscle")
    emg_events: Path | None = path_field("gait events of that EMG: CSV of event (strike/toe_off), time_s")
    emg_c3d: Path | None = path_field("your own raw EMG as C3D (analog channels named by muscle, "
                                      "with Foot Strike / Foot Off events)")
    emg_side: str = option("which foot's events of the C3D file to use", "Right")
    emg_name: str = option("source name of that EMG in the report", "EMG_lab")
    emg_fraction: float = option("that EMG counts as on above this fraction of its peak", 0.2)
    force: bool = option(FORCE_HELP, False)


def main(argv: list[str] | None = None) -> int:
    config = parse_config(EmgReportConfig, argv, "ostrich-emg-report",
                          "Compare simulated excitations with bird EMG timing; write a report.")

    def report():
        if not 0 < config.emg_fraction < 1:
            raise WorkbenchError(f"--emg-fraction must lie between 0 and 1, got {config.emg_fraction}")
        check_output(config.out, directory=True)
        sources = excitation_sources(config.excitations)
        (reference, described), envelopes = load_reference(config.reference_timing or None), {}
        peers = peer_metrics(reference, described)
        if config.emg_csv or config.emg_events or config.emg_c3d:
            reference, described, envelopes = _with_lab_emg(reference, described, config)
        comparisons, left_out, damping = _compare_each(
            sources, config, (reference, described), load_muscle_map(config.muscle_map), envelopes)
        comparison = combine(comparisons)
        inputs = [str(path) for path in sources.values()] + [
            str(path) for path in (config.reference_timing or [])] + [
            str(path) for path in (config.muscle_map, config.emg_csv, config.emg_events,
                                   config.emg_c3d) if path]
        command = shlex.join(["ostrich-emg-report", *(sys.argv[1:] if argv is None else argv)])
        write_report(comparison, peers, config.out,
                     notes=[f"Left out: {note}." for note in left_out] + [damping],
                     force=config.force,
                     provenance={"command": command, "inputs": inputs})
        emg = comparison.emg_metrics()
        for label, strides in comparison.stride_counts.items():
            mine = emg[emg.simulation == label]
            print(f"{label}: {strides} strides, mean Jaccard with EMG {mine.jaccard.mean():.2f}, "
                  f"mean onset error {mine.onset_error_pct.mean():.1f} % of the cycle")
        for ref, missing in comparison.unmapped.items():
            print(f"unmapped: {ref} -> {' '.join(missing)} (not in the model)")
        print(f"wrote {config.out}/report.html")

    return run_cli(report)


def _compare_each(sources: dict, config: EmgReportConfig, reference, mapping, envelopes):
    """Each file's comparison; files without a stride are left out (named) when there are
    several, and are an error alone. Also a sentence on each compared file's joint damping."""
    comparisons, left_out, damping = [], [], {}
    for label, path in sources.items():
        arrays = load_excitations(path)
        try:
            comparisons.append(compare(arrays, config.on, config.off, reference=reference[0],
                                       mapping=mapping, envelopes=envelopes, source=label,
                                       sources=reference[1]))
            damping[label] = joint_damping_text(arrays)
        except NoStrideError as error:
            if len(sources) == 1:
                raise NoStrideError(f"{path}: {error}") from error
            left_out.append(f"{label} ({path}, {arrays['time_s'][-1]:.2f} s): {error}")
    for note in left_out:
        print(f"left out: {note}")
    if not comparisons:
        raise NoStrideError("no --excitations file has a complete stride")
    return comparisons, left_out, joint_damping_note(damping)


def excitation_sources(values) -> dict[str, Path]:
    """``FILE`` or ``LABEL=FILE`` entries -> {label: path}; one unlabelled file is "this
    model", several are labelled by their file names."""
    values = [values] if isinstance(values, (str, Path)) else list(values or [])
    if not values:
        raise ExcitationFileError("--excitations FILE is required")
    sources: dict[str, Path] = {}
    for value in map(str, values):
        label, _, path = value.rpartition("=") if "=" in value else ("", "", value)
        label = label or (SIMULATED_SOURCE if len(values) == 1 else Path(path).stem)
        if label in sources:
            raise ExcitationFileError(f"--excitations: label {label!r} given twice")
        sources[label] = Path(path)
    return sources


def _with_lab_emg(reference, described, config: EmgReportConfig):
    """The reference timing and sources with the lab's own EMG added (a measured source)."""
    if config.emg_c3d:
        time, channels, strikes, toe_offs = load_emg_c3d(config.emg_c3d, config.emg_side)
    elif not (config.emg_csv and config.emg_events):
        raise WorkbenchError("--emg-csv and --emg-events go together")
    else:
        time, channels = load_emg_csv(config.emg_csv)
        strikes, toe_offs = load_events_csv(config.emg_events)

    source = config.emg_c3d or config.emg_csv
    known = set(load_muscle_map(config.muscle_map))
    unknown = [str(c) for c in channels.columns if str(c) not in known]
    if unknown:
        raise WorkbenchError(f"{source}: EMG channel(s) {', '.join(unknown)} name no muscle of the "
                             f"muscle map; use one of {', '.join(sorted(known))}")
    try:
        timing, mean = emg_timing(time, channels, strikes, toe_offs, config.emg_name,
                                  config.emg_fraction)
    except NoStrideError as error:
        raise NoStrideError(f"{config.emg_c3d or config.emg_events}: {error}") from error
    if config.emg_name in set(described.source):
        raise WorkbenchError(f"--emg-name {config.emg_name!r} names a reference source already")
    lab = pd.DataFrame([{"source": config.emg_name, "kind": "emg", "label": config.emg_name,
                         "colour": "", "reference": str(source)}])
    return (pd.concat([reference, timing], ignore_index=True),
            pd.concat([described, lab], ignore_index=True), {config.emg_name: mean})

"""Simulated excitations against EMG timing, muscle by muscle and source by source.

Input: a per-frame excitation file (static optimisation or rollout: ``time_s``,
``excitations``, ``actuator_names``, and ``stance`` (frames, feet) or foot
kinematics). The right foot's strides define the cycle (the reference data
are of the right leg); stance maps onto 0–50 % and swing onto 50–100 %.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.emg.reference import intervals_of, load_muscle_map, load_reference, measured_sources
from workbench.emg.timing import best_shift_correlation, jaccard, on_intervals, timing_errors
from workbench.errors import WorkbenchError
from workbench.gait import contact_events, normalise, segment_strides
from workbench.npz_files import read_npz

SIMULATED_SOURCE = "this model"


class ExcitationFileError(WorkbenchError):
    """An excitation file that cannot be compared (names the problem)."""


@dataclass
class Comparison:
    """Normalised excitations and the comparison tables."""

    cycle_pct: np.ndarray
    mean: pd.DataFrame
    """Mean excitation over strides, one column per model muscle, indexed by cycle %."""
    sd: pd.DataFrame
    strides: int
    dropped_strides: list[tuple[float, float]]
    timing: pd.DataFrame
    """muscle, source, burst, onset_pct, offset_pct (reference sources and this model)."""
    metrics: pd.DataFrame
    """reference muscle, model muscle, source, Jaccard, mean |onset|/|offset| error (% cycle)."""
    unmapped: dict[str, list[str]]
    mapping: dict[str, list[str]]
    simulations: dict[str, tuple[pd.DataFrame, pd.DataFrame]] | None = None
    """Per simulated source label: (mean, sd) over its strides; None: only ``mean``/``sd``
    under ``SIMULATED_SOURCE``."""

    stride_counts: dict[str, int] | None = None
    """Strides behind each simulated source's mean."""
    sources: pd.DataFrame | None = None
    """Descriptions of the reference sources (``workbench.emg.reference.SOURCE_COLUMNS``)."""

    def measured(self) -> list[str]:
        """The reference sources that are measured EMG."""
        return measured_sources(self.sources) if self.sources is not None else []

    def emg_metrics(self) -> pd.DataFrame:
        """The metric rows against measured EMG."""
        return self.metrics[self.metrics.source.isin(self.measured())]

    def simulated(self) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
        """Every simulated source with its (mean, sd) excitations."""
        return self.simulations or {SIMULATED_SOURCE: (self.mean, self.sd)}


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    return read_npz(path, what="an .npz of time_s, excitations, actuator_names and stance",
                    error=ExcitationFileError)


def _check_shapes(path: Path, arrays: dict[str, np.ndarray]) -> None:
    for key in ("time_s", "excitations", "actuator_names", "stance"):
        if key not in arrays:
            raise ExcitationFileError(f"{path}: no '{key}' array")
    time, excitations = arrays["time_s"], arrays["excitations"]
    if arrays["stance"].ndim != 2 or len(arrays["stance"]) != len(time):
        raise ExcitationFileError(f"{path}: stance has shape {arrays['stance'].shape}, expected "
                                  f"({len(time)} frames, feet)")
    if time.ndim != 1 or len(time) < 2 or not np.all(np.isfinite(time)):
        raise ExcitationFileError(f"{path}: time_s must hold at least two finite times")
    if excitations.shape != (len(time), len(arrays["actuator_names"])):
        raise ExcitationFileError(f"{path}: excitations have shape {excitations.shape}, expected "
                                  f"({len(time)} frames, {len(arrays['actuator_names'])} actuators)")


def _check_values(path: Path, arrays: dict[str, np.ndarray]) -> None:
    excitations, time, names = arrays["excitations"], arrays["time_s"], arrays["actuator_names"]
    if not np.all(np.isfinite(excitations)):
        bad = np.argwhere(~np.isfinite(excitations))[0]
        raise ExcitationFileError(f"{path}: excitation of {names[bad[1]]} is "
                                  f"not finite at frame {bad[0]} (t = {time[bad[0]]:.3f} s)")
    outside = np.argwhere((excitations < 0) | (excitations > 1))
    if outside.size:
        frame, column = outside[0]
        raise ExcitationFileError(f"{path}: excitation of {names[column]} is "
                                  f"{excitations[frame, column]:.3g} at frame {frame}, outside [0, 1]")
    steps = np.diff(time)
    backwards = np.flatnonzero(steps <= 0)
    if backwards.size:
        frame = int(backwards[0]) + 1
        raise ExcitationFileError(f"{path}: time goes backwards at frame {frame} (t = "
                                  f"{time[frame]:.3f} s after {time[frame - 1]:.3f} s): several "
                                  "episodes? record one (ostrich-rollout --first-episode)")
    gaps = np.flatnonzero(steps > 1.5 * np.median(steps))
    if gaps.size:
        frame = int(gaps[0]) + 1
        raise ExcitationFileError(f"{path}: time has a gap at frame {frame} (t = "
                                  f"{time[frame]:.3f} s after {time[frame - 1]:.3f} s)")


def load_excitations(path: Path | str) -> dict[str, np.ndarray]:
    """Read and check a per-frame file (.npz); raise ExcitationFileError naming the problem."""
    path = Path(path)
    if not path.is_file():
        raise ExcitationFileError(f"{path}: file not found")
    arrays = _read_npz(path)
    _check_shapes(path, arrays)
    _check_values(path, arrays)
    return arrays


def joint_damping_text(arrays: dict[str, np.ndarray]) -> str:
    """How a file's dynamics damped the joints: its ``joint_damping`` (per degree of freedom,
    N m s/rad; rollouts and static optimisation write it) as its median, or "not recorded"."""
    if "joint_damping" not in arrays:
        return "joint damping not recorded"
    median = float(np.median(arrays["joint_damping"]))
    return "no joint damping" if median == 0 else f"joint damping {median:.3g} N m s/rad"


def joint_damping_note(texts: dict[str, str]) -> str:
    """The report's sentence on the dynamics behind each source: ``texts`` maps each compared
    source's label to its :func:`joint_damping_text`."""
    return ("Dynamics behind each source (median over its degrees of freedom): "
            + "; ".join(f"{label}: {text}" for label, text in texts.items())
            + ". Simulations use the model's joint damping; static optimisation leaves it out "
            "unless given --model-damping (the published 5 N m s/rad is a simulation aid, not a "
            "tissue property).")


def compare(arrays: dict[str, np.ndarray], on: float = 0.1, off: float = 0.05,
            foot: int = 0, reference: pd.DataFrame | None = None,
            mapping: dict[str, list[str]] | None = None,
            envelopes: dict[str, pd.DataFrame] | None = None,
            source: str = SIMULATED_SOURCE, sources: pd.DataFrame | None = None) -> Comparison:
    """Normalise the excitations over ``foot``'s strides and compare their timing.

    ``envelopes``: per extra EMG source, its mean normalised envelopes (see
    ``workbench.emg.raw``); their Pearson r at the best shift joins the metrics.
    ``source``: the name of these excitations in the timing and metric tables.
    ``reference``/``sources``: timing and source descriptions (default: ``load_reference()``).
    """
    if reference is None:
        reference, sources = load_reference()
    mapping = load_muscle_map() if mapping is None else mapping
    names = [str(n) for n in arrays["actuator_names"]]
    strikes, toe_offs = contact_events(arrays["time_s"], arrays["stance"][:, foot])
    strides = segment_strides(strikes, toe_offs)
    cycle, normalised = normalise(arrays["time_s"], arrays["excitations"], strides)
    mean = pd.DataFrame(normalised.mean(axis=0), index=cycle, columns=names)
    sd = pd.DataFrame(normalised.std(axis=0), index=cycle, columns=names)
    unmapped = {ref: [m for m in muscles if m not in names] for ref, muscles in mapping.items()}
    unmapped = {ref: missing for ref, missing in unmapped.items() if missing}
    timing_rows, metric_rows = [], []
    for ref, muscles in mapping.items():
        for muscle in (m for m in muscles if m in names):
            simulated = on_intervals(cycle, mean[muscle].to_numpy(), on, off)
            timing_rows += [{"muscle": muscle, "source": source, "burst": i,
                             "onset_pct": a, "offset_pct": b} for i, (a, b) in enumerate(simulated, 1)]
            metric_rows += [{"simulation": source, **row}
                            for row in _metrics(ref, muscle, simulated, reference)]
            for source, envelope in (envelopes or {}).items():
                if ref in envelope:
                    r, shift = best_shift_correlation(
                        np.interp(cycle, envelope.index, envelope[ref]), mean[muscle].to_numpy())
                    for row in metric_rows:
                        if row["model_muscle"] == muscle and row["source"] == source:
                            row.update(pearson_r=r, best_shift_pct=shift)
    timing = pd.concat([reference, pd.DataFrame(timing_rows)], ignore_index=True)
    return Comparison(cycle, mean, sd, len(strides.strikes), strides.dropped, timing,
                      pd.DataFrame(metric_rows), unmapped, mapping, {source: (mean, sd)},
                      {source: len(strides.strikes)}, sources)


def combine(comparisons: list[Comparison]) -> Comparison:
    """Several simulations' comparisons (made with distinct ``source`` names against the same
    reference) as one: their timing and metrics side by side; strides are the first's."""
    first = comparisons[0]
    labels = [label for c in comparisons for label in c.simulated()]
    if len(set(labels)) != len(labels):
        raise WorkbenchError(f"excitation labels must differ, got {', '.join(labels)}")
    simulated = set(labels)
    reference = first.timing[~first.timing.source.isin(simulated)]
    timing = pd.concat([reference] + [c.timing[c.timing.source.isin(set(c.simulated()))]
                                      for c in comparisons], ignore_index=True)
    metrics = pd.concat([c.metrics for c in comparisons], ignore_index=True)
    simulations = {label: pair for c in comparisons for label, pair in c.simulated().items()}
    counts = {label: count for c in comparisons for label, count in (c.stride_counts or {}).items()}
    return Comparison(first.cycle_pct, first.mean, first.sd, first.strides, first.dropped_strides,
                      timing, metrics, first.unmapped, first.mapping, simulations, counts,
                      first.sources)


def _metrics(ref: str, muscle: str, simulated, reference: pd.DataFrame) -> list[dict]:
    rows = []
    for source in sorted(reference[reference.muscle == ref].source.unique()):
        measured = intervals_of(reference, ref, source)
        errors = pd.DataFrame(timing_errors(simulated, measured))
        rows.append({"reference_muscle": ref, "model_muscle": muscle, "source": source,
                     "jaccard": jaccard(simulated, measured),
                     "onset_error_pct": float(errors.onset_error_pct.abs().mean()),
                     "offset_error_pct": float(errors.offset_error_pct.abs().mean())})
    return rows


def peer_metrics(reference: pd.DataFrame | None = None,
                 sources: pd.DataFrame | None = None) -> pd.DataFrame:
    """Agreement of each published simulation's timing with each measured EMG source (the peer
    result), as the sources table sorts them (default: ``load_reference()``)."""
    if reference is None or sources is None:
        reference, sources = load_reference()
    simulations = sources.source[sources.kind == "simulation"]
    rows = []
    for muscle in sorted(reference.muscle.unique()):
        for simulation in simulations:
            predicted = intervals_of(reference, muscle, simulation)
            for source in measured_sources(sources):
                measured = intervals_of(reference, muscle, source)
                if not measured:
                    continue
                errors = pd.DataFrame(timing_errors(predicted, measured))
                rows.append({"reference_muscle": muscle, "simulation": simulation, "source": source,
                             "jaccard": jaccard(predicted, measured),
                             "onset_error_pct": float(errors.onset_error_pct.abs().mean())})
    return pd.DataFrame(rows)

"""The EMG report: the paper's timing figure made automatically, tables and text.

``report_files(comparison, peers)`` prepares ``report.html``, ``timing.csv``,
``metrics.csv``, ``peer_metrics.csv`` and ``figures/timing.{png,pdf}``;
``write_report`` writes them atomically (all or nothing).
"""

from __future__ import annotations

import html
import io
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.emg.compare import Comparison
from workbench.emg.page import figure_html, page, provenance_html, summary_table, table_html
from workbench.outputs import replace_directory

SIMULATION_COLOURS = ("tab:red", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
"""Colours of this workbench's simulated sources, in the order they are given."""


def _bars(axis, intervals, row: float, colour) -> None:
    for onset, offset in intervals:
        spans = [(onset, offset)] if offset >= onset else [(onset, 100.0), (0.0, offset)]
        for start, end in spans:
            axis.broken_barh([(start, end - start)], (row - 0.35, 0.7), color=colour)


def _muscle_panel(axis, comparison: Comparison, ref: str, colours: dict) -> None:
    """One reference muscle: each simulation's mean ± sd excitation above the on-bars."""
    sources, simulations, timing = list(colours), comparison.simulated(), comparison.timing
    model_muscles = [m for m in comparison.mapping[ref] if m in comparison.mean.columns]
    for label, (mean, sd) in simulations.items():
        for muscle in model_muscles:
            base, scale = len(sources) + 0.5, 2.5
            axis.plot(comparison.cycle_pct, base + scale * mean[muscle], color=colours[label], lw=1)
            axis.fill_between(comparison.cycle_pct, base + scale * (mean[muscle] - sd[muscle]),
                              base + scale * (mean[muscle] + sd[muscle]), color=colours[label],
                              alpha=0.15, lw=0)
    for row, source in enumerate(sources):
        rows = timing[(timing.source == source) & (timing.muscle.isin(model_muscles)
                                                   if source in simulations else
                                                   (timing.muscle == ref))]
        _bars(axis, zip(rows.onset_pct, rows.offset_pct), len(sources) - 1 - row, colours[source])
    axis.axvspan(0, 50, color="0.5", alpha=0.08, lw=0)  # stance
    axis.axvline(50, color="k", lw=0.6, ls="--")
    axis.set_yticks([])
    axis.set_ylabel(f"{ref}\n{' '.join(model_muscles) or 'unmapped'}", rotation=0, ha="right",
                    va="center", fontsize=7)
    axis.set_xlim(0, 100)


def timing_figure(comparison: Comparison, formats=("png", "pdf")) -> dict[str, bytes]:
    """Per reference muscle: excitation over the cycle and the on-bars of every source."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    muscles = list(comparison.mapping)
    figure, axes = plt.subplots(len(muscles), 1, figsize=(8, 1.15 * len(muscles) + 1), sharex=True)
    colours = source_colours(comparison)
    for axis, ref in zip(np.atleast_1d(axes), muscles):
        _muscle_panel(axis, comparison, ref, colours)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours.values()]
    names = source_labels(comparison)
    figure.legend(handles, [names.get(s, s) for s in colours], loc="upper center", ncol=3,
                  fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("per cent of the stride from foot strike: stance "
                                       "(shaded) 0–50, swing 50–100")
    top = np.atleast_1d(axes)[0]
    for x, name in ((25, "stance"), (75, "swing")):
        top.text(x, 1.02, name, transform=top.get_xaxis_transform(), ha="center", fontsize=7)
    figure.subplots_adjust(left=0.2, top=1 - 0.6 / (1.15 * len(muscles) + 1), hspace=0.15)
    out = {}
    for fmt in formats:
        buffer = io.BytesIO()
        figure.savefig(buffer, format=fmt, dpi=120)
        out[fmt] = buffer.getvalue()
    plt.close(figure)
    return out


def source_colours(comparison: Comparison) -> dict[str, str]:
    """Colour of every source in the figure: the sources table's for reference sources (purple
    where it gives none), then this workbench's simulations in ``SIMULATION_COLOURS``."""
    simulations = comparison.simulated()
    described = {} if comparison.sources is None else dict(zip(comparison.sources.source,
                                                               comparison.sources.colour))
    reference = [s for s in dict.fromkeys(comparison.timing.source) if s not in simulations]
    return {**{s: described.get(s) or "tab:purple" for s in reference},
            **dict(zip(simulations, SIMULATION_COLOURS * 3))}


def source_labels(comparison: Comparison) -> dict[str, str]:
    """Source id -> the label the sources table gives it (this workbench's simulations are
    named by their own labels already)."""
    sources = comparison.sources
    return {} if sources is None else dict(zip(sources.source, sources.label))


def _readable(table: pd.DataFrame, comparison: Comparison) -> pd.DataFrame:
    """The summary with source ids in its headers replaced by the sources' labels."""
    names = source_labels(comparison)
    return table.rename(columns={f"jaccard_{source}": f"Jaccard of {label}"
                                 for source, label in names.items()})


SOURCE_TABLE = {"label": "source", "kind": "kind", "species": "species",
                "speed_m_s": "speed (m/s)", "method": "method", "citation": "citation",
                "licence": "licence"}
"""The sources table's columns the report shows, with their headers."""


def _labels(comparison: Comparison, kind: str) -> list[str]:
    sources = comparison.sources
    return [] if sources is None else sources.label[sources.kind == kind].tolist()


def _summary(comparison: Comparison, peers: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """Per reference muscle: each simulation's mean agreement with the EMG sources, and the
    peers'. A single simulation keeps the plain column names (jaccard, onset/offset errors)."""
    emg = comparison.emg_metrics()
    columns = ["jaccard", "onset_error_pct", "offset_error_pct"]
    labels = list(comparison.simulated())
    parts = []
    for label in labels:
        part = emg[emg.simulation == label].groupby("reference_muscle")[columns].mean()
        parts.append(part if len(labels) == 1 else part.add_suffix(f" ({label})"))
    theirs = peers.groupby(["reference_muscle", "simulation"]).jaccard.mean().unstack()
    table = pd.concat(parts, axis=1).join(theirs.add_prefix("jaccard_"), how="left")
    first = emg[emg.simulation == labels[0]].groupby("reference_muscle").jaccard.mean()
    worst = first.sort_values().head(4).index.tolist()
    return table, worst


def _agreement_sentence(comparison: Comparison, peers: pd.DataFrame) -> str:
    """The report's first sentence, naming the sources from the sources table."""
    emg = comparison.emg_metrics()
    counts = comparison.stride_counts or {}
    ours = "; ".join(f"{html.escape(label)} {emg[emg.simulation == label].jaccard.mean():.2f} "
                     f"(mean onset error {emg[emg.simulation == label].onset_error_pct.mean():.1f} "
                     f"% of the cycle, {counts.get(label, comparison.strides)} strides)"
                     for label in comparison.simulated())
    measured = ", ".join(_labels(comparison, "emg")) or "no measured EMG"
    sources = comparison.sources if comparison.sources is not None else pd.DataFrame(
        columns=["source", "kind", "label"])
    published = [f"{label} {peers[peers.simulation == source].jaccard.mean():.2f}"
                 for source, label in zip(sources.source[sources.kind == "simulation"],
                                          sources.label[sources.kind == "simulation"])
                 if len(peers) and (peers.simulation == source).any()]
    peers_text = f"; published simulations: {', '.join(published)}" if published else ""
    return (f"Mean Jaccard overlap with the measured EMG ({html.escape(measured)}): {ours}"
            f"{html.escape(peers_text)}.")


FILES = ["timing.csv", "metrics.csv", "peer_metrics.csv", "summary.csv", "figures/timing.png",
         "figures/timing.pdf"]
"""The report's files beside report.html (linked from it)."""
FIGURE_CAPTION = (
    "Each panel is one reference muscle (the model muscles it maps to under its name). Bars: "
    "the stride's on-intervals of every source in the legend, measured EMG and published "
    "simulations in the sources table's colours, this workbench's excitation sources below "
    "them; lines above the bars: each excitation source's mean excitation over the strides "
    "(shaded: ± 1 sd). x: per cent of the stride from foot strike; stance (shaded grey) is "
    "normalised to 0–50 %, swing to 50–100 %.")


def _html(comparison: Comparison, table: pd.DataFrame, worst: list[str], peers: pd.DataFrame,
          notes: list[str] = (), provenance: dict | None = None) -> str:
    labels = source_labels(comparison)
    strides = (f"{comparison.strides} strides of the right foot"
               + (f" ({len(comparison.dropped_strides)} dropped for lasting beyond ±2 sd)"
                  if comparison.dropped_strides else "")
               + "; stance normalised to 0–50 % and swing to 50–100 % of the stride.")
    body = ["<h1>Simulated excitations against bird EMG</h1>",
            f"<p class='lead'>{_agreement_sentence(comparison, peers)}</p>",
            f"<p class='muted'>{html.escape(strides)} The muscles that disagree most with the "
            f"EMG ({html.escape(next(iter(comparison.simulated())))}): "
            f"{html.escape(', '.join(worst))}.</p>"]
    if comparison.unmapped:
        body.append("<p class='muted'>Reference muscles not found in the model (check "
                    "muscle_map.csv): " + html.escape(", ".join(
                        f"{k} → {' '.join(v)}" for k, v in comparison.unmapped.items())) + "</p>")
    body += [f"<p class='muted'>{html.escape(note)}</p>" for note in notes]
    body.append("<h2>Summary</h2><p>Mean over the reference muscles of each excitation source's "
                "agreement with each measured EMG source: Jaccard overlap of the on-intervals "
                "(1 = the same), and onset and offset errors (per cent of the stride, the "
                "nearest burst's).</p>"
                + table_html(summary_table(comparison.emg_metrics(), labels), index=False))
    body.append("<h2>Timing per muscle</h2>" + figure_html("figures/timing.png", FIGURE_CAPTION)
                + "<p class='muted'>The same figure as vector graphics: "
                  "<a href='figures/timing.pdf'>figures/timing.pdf</a>.</p>")
    if comparison.sources is not None:
        shown = [c for c in SOURCE_TABLE if c in comparison.sources.columns]
        body.append("<h2>Reference sources</h2>" + table_html(
            comparison.sources[shown].rename(columns=SOURCE_TABLE), index=False))
    body.append("<h2>Agreement per muscle (mean over EMG sources)</h2>"
                + table_html(_readable(table, comparison)))
    metrics = comparison.metrics.assign(source=comparison.metrics.source.map(
        lambda source: labels.get(source, source)))
    body.append("<h2>All metrics</h2>" + table_html(metrics, index=False))
    provenance = provenance or {}
    body.append(provenance_html(provenance.get("command"), provenance.get("inputs", []), FILES))
    return page("EMG comparison", body)


def report_files(comparison: Comparison, peers: pd.DataFrame, out: Path,
                 notes: list[str] = (), provenance: dict | None = None) -> dict[Path, bytes | str]:
    table, worst = _summary(comparison, peers)
    figures = timing_figure(comparison)
    return {out / "report.html": _html(comparison, table, worst, peers, notes, provenance),
            out / "timing.csv": comparison.timing[["muscle", "source", "burst", "onset_pct",
                                                   "offset_pct"]].to_csv(index=False),
            out / "metrics.csv": comparison.metrics.to_csv(index=False),
            out / "peer_metrics.csv": peers.to_csv(index=False),
            out / "summary.csv": table.to_csv(),
            out / "figures" / "timing.png": figures["png"],
            out / "figures" / "timing.pdf": figures["pdf"]}


def write_report(comparison: Comparison, peers: pd.DataFrame, out: Path | str,
                 notes: list[str] = (), force: bool = False,
                 provenance: dict | None = None) -> list[Path]:
    """Write the report (see module docstring); ``notes``: sentences added to its text;
    ``provenance``: the ``command`` (a string) and ``inputs`` (file names) it names."""
    files = report_files(comparison, peers, Path(out), notes, provenance)
    replace_directory(Path(out), files, marker="report.html", force=force)
    return list(files)

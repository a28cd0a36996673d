"""Learning curves: test (and train) return against steps, mean ± sd over runs.

``curve_png(logs, title)`` draws one or several runs' ``log.csv`` tables;
several runs are interpolated onto common steps and drawn as mean ± sd. ``changes``
(rows of a run's ``changes.csv``: steps, option, before, after) are drawn as dashed vertical
lines where a resume changed a method option, labelled with the option's new value.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.figures import png_bytes


def mean_and_sd(logs: list[pd.DataFrame], column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps common to all runs, and the mean and sd of ``column`` over the runs there."""
    usable = [log.dropna(subset=[column]) for log in logs if column in log]
    usable = [log for log in usable if len(log)]
    if not usable:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    end = min(log["steps"].max() for log in usable)
    steps = np.unique(np.concatenate([log["steps"].to_numpy() for log in usable]))
    steps = steps[steps <= end]
    values = np.array([np.interp(steps, log["steps"], log[column]) for log in usable])
    return steps, values.mean(axis=0), values.std(axis=0)


def mark_changes(axes, changes: pd.DataFrame | None) -> None:
    """A dashed grey line on each of ``axes`` at each change's step, labelled on the first."""
    if changes is None:
        return
    for row in changes.drop_duplicates(["steps", "option", "after"]).itertuples():
        for index, axis in enumerate(axes):
            axis.axvline(row.steps, color="grey", linestyle="--", linewidth=0.8)
            if index == 0:
                axis.annotate(f"{row.option} {row.after}", (row.steps, 1.0), xycoords=(
                    "data", "axes fraction"), xytext=(2, -2), textcoords="offset points",
                    fontsize=7, color="grey", va="top", rotation=90,
                    bbox=dict(facecolor="white", edgecolor="none", alpha=0.8, pad=1))


def curve_figure(logs: list[pd.DataFrame], title: str, labels: list[str] | None = None,
                 changes: pd.DataFrame | None = None):
    """A matplotlib Figure: test return (and success rate where defined) against steps;
    ``changes``: see the module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    groups = {"": logs} if labels is None else {}
    for log, label in zip(logs, labels or []):
        groups.setdefault(label, []).append(log)
    success = any(log["test_success_rate"].notna().any() for log in logs
                  if "test_success_rate" in log)
    figure, axes = pyplot.subplots(1, 2 if success else 1, figsize=(11 if success else 6, 4),
                                   squeeze=False)
    panels = [("test_return", "test return"), ("train_return", "train return")]
    for label, group in groups.items():
        colour = None
        for column, name in panels:
            steps, mean, sd = mean_and_sd(group, column)
            if not len(steps):
                continue
            line, = axes[0, 0].plot(steps, mean, label=f"{label} {name}".strip(), color=colour,
                                    linestyle="-" if column == "test_return" else ":")
            colour = line.get_color()
            if len(group) > 1:
                axes[0, 0].fill_between(steps, mean - sd, mean + sd, alpha=0.2,
                                        color=line.get_color())
        if success:
            steps, mean, sd = mean_and_sd(group, "test_success_rate")
            axes[0, 1].plot(steps, mean, label=label or "test", color=colour)
            if len(group) > 1:
                axes[0, 1].fill_between(steps, mean - sd, mean + sd, alpha=0.2, color=colour)
    mark_changes(axes[0], changes)
    axes[0, 0].set(xlabel="steps", ylabel="episode return", title=title)
    axes[0, 0].legend(fontsize=8)
    if success:
        axes[0, 1].set(xlabel="steps", ylabel="test success rate", ylim=(-0.02, 1.02))
    figure.tight_layout()
    return figure


def curve_png(logs: list[pd.DataFrame], title: str, labels: list[str] | None = None,
              changes: pd.DataFrame | None = None) -> bytes:
    """PNG bytes of :func:`curve_figure`."""
    return png_bytes(curve_figure(logs, title, labels, changes), dpi=100)

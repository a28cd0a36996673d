"""The shipped policies in one table: steps trained, wall time, the last test and the
evaluation (``scripts/evaluate_policies.sh``), as Markdown for ``policies/README.md``.

Run: ostrich-study policies --out DIR (policies.md and policies.csv)
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from workbench.build.source import PROJECT_ROOT
from workbench.config import path_field
from workbench.errors import WorkbenchError
from workbench.studies.output import StudyOutput, csv_text


@dataclass
class PoliciesConfig:
    policies: Path = path_field("folder of policy folders (each with log.csv, config.json)",
                                PROJECT_ROOT / "policies")


def _mean(table: pd.DataFrame, column: str, digits: int):
    """The column's mean rounded, or "" where it holds no value (the task does not report it)."""
    return round(float(table[column].mean()), digits) if table[column].notna().any() else ""


def policy_row(folder: Path) -> dict:
    """One policy's row: its training log's last test and its evaluation's means."""
    log = pd.read_csv(folder / "log.csv")
    config = json.loads((folder / "config.json").read_text())
    last = log.iloc[-1]
    row = {"policy": folder.name, "task": config["task"], "steps": int(last["steps"]),
           "wall time (h)": round(last["wall_time_s"] / 3600, 2),
           "last test return": round(float(last["test_return"]), 2),
           "last test length (steps)": round(float(last["test_episode_length"]), 1)}
    evaluation = folder / "evaluation.csv"
    if evaluation.is_file():
        table = pd.read_csv(evaluation)
        row.update({"episodes": len(table), "mean return": _mean(table, "return", 2),
                    "mean length (steps)": _mean(table, "steps", 1),
                    "success": _mean(table, "success", 2),
                    "forward velocity (m/s)": _mean(table, "mean_forward_velocity_m_s", 2)})
    return row


def markdown(table: pd.DataFrame) -> str:
    """``table`` as a Markdown table."""
    lines = ["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(str(v) for v in values) + " |"
              for values in table.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def run(config: PoliciesConfig) -> StudyOutput:
    """policies.md and policies.csv over every policy folder with a log."""
    folders = [f for f in sorted(Path(config.policies).iterdir()) if (f / "log.csv").is_file()] \
        if Path(config.policies).is_dir() else []
    if not folders:
        raise WorkbenchError(f"--policies {config.policies}: no policy folder with a log.csv")
    table = pd.DataFrame([policy_row(folder) for folder in folders]).fillna("")
    text = markdown(table)
    return StudyOutput({"policies.md": text, "policies.csv": csv_text(table)}, text,
                       {"policies": table})

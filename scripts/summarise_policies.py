"""Print a Markdown table of the shipped policies: steps trained, wall time, last test epoch and
the evaluation (scripts/evaluate_policies.sh). Paste it into policies/README.md.

Run: .venv/bin/python scripts/summarise_policies.py
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1] / "policies"


def row(folder: Path) -> dict:
    log = pd.read_csv(folder / "log.csv")
    config = json.loads((folder / "config.json").read_text())
    last = log.iloc[-1]
    summary = {"policy": folder.name, "task": config["task"], "steps": int(last["steps"]),
               "wall time (h)": round(last["wall_time_s"] / 3600, 2),
               "last test return": round(float(last["test_return"]), 2),
               "last test length (steps)": round(float(last["test_episode_length"]), 1)}
    evaluation = folder / "evaluation.csv"
    if evaluation.is_file():
        table = pd.read_csv(evaluation)
        summary.update({"episodes": len(table), "mean return": round(table["return"].mean(), 2),
                        "mean length (steps)": round(table["steps"].mean(), 1),
                        "success": (round(table["success"].mean(), 2)
                                    if table["success"].notna().any() else ""),
                        "forward velocity (m/s)": (round(table["mean_forward_velocity_m_s"].mean(), 2)
                                                   if table["mean_forward_velocity_m_s"].notna().any()
                                                   else "")})
    return summary


def main() -> None:
    rows = [row(folder) for folder in sorted(ROOT.iterdir()) if (folder / "log.csv").is_file()]
    table = pd.DataFrame(rows).fillna("")
    print("| " + " | ".join(table.columns) + " |")
    print("|" + "---|" * len(table.columns))
    for values in table.itertuples(index=False):
        print("| " + " | ".join(str(v) for v in values) + " |")


if __name__ == "__main__":
    main()

"""Summarise the learning ablation (scripts/ablation.sh) into reports/rl/ablation/.

    python scripts/ablation_report.py [--runs runs/ablation] [--out reports/rl/ablation]

Writes table.csv (workbench.studies.rl_ablation), one curve figure per task, and each run's
light artefacts (log.csv, config.json, learning_curve.png) under OUT/runs/TASK/RUN/.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from workbench.outputs import write_files_atomically
from workbench.studies.rl_ablation import AblationConfig, curves_png, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs/ablation"))
    parser.add_argument("--out", type=Path, default=Path("reports/rl/ablation"))
    parser.add_argument("--budget", type=int, default=200_000)
    args = parser.parse_args()
    table = run(AblationConfig(args.runs, args.budget))
    files: dict[Path, bytes | str] = {args.out / "table.csv": table.round(4).to_csv(index=False)}
    for task in sorted(set(table.task)):
        files[args.out / f"{task}.png"] = curves_png(args.runs, task, args.budget)
        for folder in sorted((args.runs / task).iterdir()):
            for name in ("log.csv", "config.json", "learning_curve.png"):
                if (folder / name).is_file():
                    files[args.out / "runs" / task / folder.name / name] = (folder / name).read_bytes()
    write_files_atomically(files)
    print(table.round(3).to_string(index=False))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

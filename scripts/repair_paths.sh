#!/usr/bin/env bash
# Repair the wrapping that makes muscle-tendon lengths jump in the project's tables: `full` and
# `neck` get the repaired paths, the published OstrichRL paths stay as variants `published` and
# `published-neck` (ostrich-study published-comparison measures those against the published
# files). Run from the repository root after scripts/import_published.sh; ~10 min on 2 cores.
#   bash scripts/repair_paths.sh [REPORT_FOLDER]     (default reports/path_repairs)
set -euo pipefail
bin=${OSTRICH_BIN:-.venv/bin}
report=${1:-reports/path_repairs}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin/ostrich-repair-paths" --tables muscle_tables --specs specs \
  --repair full=published --repair neck=published-neck --out "$tmp/out"
# only the tables whose rows name variants change (the others are rewritten alike)
cp "$tmp"/out/muscle_tables/muscles.csv muscle_tables/
for table in bodies cameras geoms joints lights motors sensors sites; do
  cp "$tmp/out/specs/$table.csv" specs/
done
cp "$tmp"/out/specs/model.yaml specs/
rm -rf "$report"
cp -r "$tmp"/out/path_repairs "$report"  # with its README.md

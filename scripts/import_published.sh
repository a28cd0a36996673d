#!/usr/bin/env bash
# Re-create the committed specs/ and muscle_tables/ from the published OstrichRL
# model (MIT licence). Run from the repository root with the shared data beside it:
#   bash scripts/import_published.sh [PATH_TO_ostrichrl/models/ostrich]
# The product never reads the published files; this conversion is run once and
# its output committed (see specs/PROVENANCE.md).
set -euo pipefail
src=${1:-../shared/reference/ostrichrl/models/ostrich}
bin=${OSTRICH_BIN:-.venv/bin}
"$bin/ostrich-import" mjcf "$src/ostrich.xml" --name full \
  --variant "neck=$src/ostrich_neck.xml" \
  --variant "legs-torque=$src/ostrich_legs_torque.xml" \
  --group r_femur=leg --group l_femur=leg --group vertebra1=neck \
  --out-tables muscle_tables --out-specs specs --force \
  --header "Imported by scripts/import_published.sh (ostrich-import mjcf) from the OstrichRL
model, commit 206a603: ostrich.xml (full), ostrich_neck.xml (neck),
ostrich_legs_torque.xml (legs-torque). MIT licence; see specs/PROVENANCE.md."
# The published wrapping makes 27 muscles' lengths jump within the joint limits; repair it
# (full and neck repaired, the published paths kept as variants published and published-neck).
bash "$(dirname "$0")/repair_paths.sh"
# The flexion-first hip (full with the hips' hinges reordered, Rankin's ranges): a derived variant in model.yaml.
"$bin/python" "$(dirname "$0")/hip_flexion_first.py" --add-variant specs

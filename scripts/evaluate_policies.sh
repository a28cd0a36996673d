#!/usr/bin/env bash
# Evaluate every shipped policy under policies/ (test episodes, deterministic actions) into
# policies/NAME/evaluation.csv: one row per episode (return, steps, success, forward speed).
set -euo pipefail
cd "$(dirname "$0")/.."
EPISODES=${EPISODES:-100}
for dir in policies/*/; do
  name=$(basename "$dir")
  [ -f "$dir/policy.pt" ] || continue
  mode=()
  case "$name" in mocap_tracking*) mode=(--mode test) ;; esac
  .venv/bin/ostrich-evaluate --policy "$dir" --episodes "$EPISODES" --seed 12345 "${mode[@]}" \
      --out "$dir/evaluation.csv"
done

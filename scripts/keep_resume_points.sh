#!/usr/bin/env bash
# Copy each shipped run's latest checkpoint, without its replay buffer, to policies/NAME/resume/
# (state.pt, log.csv, step), small enough to commit, so a fresh clone can resume the run with
# scripts/train_policies.sh NAME (the replay buffer then refills from fresh episodes).
set -euo pipefail
cd "$(dirname "$0")/.."
for dir in policies/*/; do
  latest="$dir/checkpoints/latest"
  [ -f "$latest" ] || continue
  step=$(cat "$latest")
  mkdir -p "$dir/resume"
  cp "$dir/checkpoints/$step/state.pt" "$dir/checkpoints/$step/log.csv" "$dir/resume/"
  echo "$step" > "$dir/resume/step"
  echo "$dir: $step"
done

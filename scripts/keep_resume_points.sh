#!/usr/bin/env bash
# Copy each shipped run's latest checkpoint, without its replay buffer and its target networks
# (workbench.control.checkpoints.lean_state: the targets restart as copies of the networks), to
# policies/NAME/resume/ (state.pt, log.csv, step), small enough to commit, so a fresh clone can
# resume the run with scripts/train_policies.sh NAME (the replay buffer refills from fresh
# episodes).
set -euo pipefail
cd "$(dirname "$0")/.."
for dir in policies/*/; do
  latest="$dir/checkpoints/latest"
  [ -f "$latest" ] || continue
  step=$(cat "$latest")
  mkdir -p "$dir/resume"
  .venv/bin/python -c "import sys; from workbench.control.checkpoints import lean_state; lean_state(*sys.argv[1:])" \
      "$dir/checkpoints/$step/state.pt" "$dir/resume/state.pt"
  cp "$dir/checkpoints/$step/log.csv" "$dir/resume/"
  echo "$step" > "$dir/resume/step"
  echo "$dir: $step"
done

#!/usr/bin/env bash
# A short video (video.mp4) and a strip of frames (strip.png) of each shipped policy under
# policies/ (what policies/README.md shows), rendered offscreen by ostrich-rollout with the
# policy's deterministic actions, seed 12345 (as the evaluations), 448x336, side camera:
#   neck reaching and the run tasks: 10 s (400 control steps; neck episodes of 3 s follow on);
#   tracking on cyclic: test mode from frame 0 until the first episode ends (as the EMG report).
# Each run replaces the two files (--force); about 1 min per policy on 2 cores.
#   bash scripts/policy_pictures.sh [NAME ...]      (default: every policy with a policy.pt)
set -euo pipefail
cd "$(dirname "$0")/.."
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for dir in policies/*/; do [ -f "$dir/policy.pt" ] && names+=("$(basename "$dir")"); done
fi
for name in "${names[@]}"; do
  dir=policies/$name
  task=$(.venv/bin/python -c "import json,sys; print(json.load(open(sys.argv[1]))['task'])" "$dir/config.json")
  case "$name" in
    mocap_tracking*) extra=(--clip cyclic --mode test --first-episode --steps 1000) ;;
    *) extra=(--steps 400) ;;
  esac
  .venv/bin/ostrich-rollout --task "$task" --policy "$dir" --seed 12345 --width 448 --height 336 \
      --video "$dir/video.mp4" --strip "$dir/strip.png" --force "${extra[@]}"
done

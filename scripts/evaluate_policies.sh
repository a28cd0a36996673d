#!/usr/bin/env bash
# Evaluate every shipped policy under policies/ with deterministic actions into
# policies/NAME/evaluation.csv (one row per episode: return, steps, success, forward speed).
# Tracking policies: test mode (clip start, no noise) is one deterministic episode, written to
# evaluation_test_mode.csv with the tracking goals (mean tracking reward, lowest pelvis, complete
# strides, whether all are met: workbench.control.evaluation); evaluation.csv holds 100
# train-mode episodes (random start frames and joint noise), the spread a user sees. Each run replaces the evaluation files (--force).
set -euo pipefail
cd "$(dirname "$0")/.."
EPISODES=${EPISODES:-100}
for dir in policies/*/; do
  dir=${dir%/}
  [ -f "$dir/policy.pt" ] || continue
  case "$(basename "$dir")" in
    mocap_tracking*)
      .venv/bin/ostrich-evaluate --policy "$dir" --episodes 1 --mode test --seed 12345 \
          --out-file "$dir/evaluation_test_mode.csv" --force
      .venv/bin/ostrich-evaluate --policy "$dir" --episodes "$EPISODES" --mode train \
          --seed 12345 --out-file "$dir/evaluation.csv" --force ;;
    *)
      .venv/bin/ostrich-evaluate --policy "$dir" --episodes "$EPISODES" --seed 12345 \
          --out-file "$dir/evaluation.csv" --force ;;
  esac
done

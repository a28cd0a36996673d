#!/usr/bin/env bash
# Run ablation lines one after another in the background, so a session can queue the next runs
# behind the ones it starts:
#   nohup bash scripts/ablation_queue.sh tracking dep 0 tracking td4 1 > /dev/null 2>&1 &
# Each line (TASK VARIANT SEED, as scripts/ablation.sh takes them; STEPS as there) writes its
# output to runs/ablation/logs/TASK_VARIANT_SEED.out. `touch runs/ablation/stop` stops the queue
# before its next line (the running one goes on; stop it with kill -TERM, which checkpoints it).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $(($# % 3)) -ne 0 ] || [ $# -eq 0 ]; then
  echo "usage: ablation_queue.sh TASK VARIANT SEED [TASK VARIANT SEED ...]" >&2; exit 2
fi
mkdir -p runs/ablation/logs
rm -f runs/ablation/stop
while [ $# -ge 3 ]; do
  [ -f runs/ablation/stop ] && exit 0
  bash scripts/ablation.sh "$1" "$2" "$3" > "runs/ablation/logs/$1_$2_$3.out" 2>&1 || true
  shift 3
done

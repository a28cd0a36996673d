#!/usr/bin/env bash
# The exact commands that trained the shipped policies under policies/ (run in the background:
# `nohup bash scripts/train_policies.sh TASK > policies/TASK/train.out 2>&1 &`). Each one resumes its
# run when policies/TASK already holds a checkpoint, so the same line continues training; raise
# STEPS to train further. In a fresh clone, where only the light checkpoints under
# policies/NAME/resume/ exist (networks, optimisers, normaliser, counters; no replay buffer, see
# scripts/keep_resume_points.sh), training resumes from those.
set -euo pipefail
cd "$(dirname "$0")/.."
TRAIN=.venv/bin/ostrich-train
changed=()  # options a policy took up after it started: given again on every resume
run() {  # run NAME STEPS OPTIONS...
  local name=$1 steps=$2; shift 2
  local light="policies/$name/resume" ckpt="policies/$name/checkpoints"
  has_checkpoint() { [ -f "$ckpt/latest" ] && [ -d "$ckpt/$(cat "$ckpt/latest")" ]; }
  if ! has_checkpoint && [ -f "$light/state.pt" ]; then
    # A fresh clone has only the shipped light checkpoint (no replay buffer): start from it.
    local step; step=$(cat "$light/step")
    mkdir -p "policies/$name/checkpoints/$step"
    cp "$light/state.pt" "$light/log.csv" "policies/$name/checkpoints/$step/"
    echo "$step" > "policies/$name/checkpoints/latest"
  fi
  if has_checkpoint; then
    exec "$TRAIN" --out "policies/$name" --resume --steps "$steps" "${changed[@]}"
  fi
  exec "$TRAIN" --out "policies/$name" --steps "$steps" "$@" "${changed[@]}"
}
case "${1:?usage: train_policies.sh neck_reach|neck_reach_simba|run_torque|mocap_tracking_cyclic|mocap_tracking_cyclic_feedforward|mocap_tracking_cyclic_cold|run}" in
  # Returns are discounted sums of -distance (m): at most 100 x 1.6 m below zero.
  neck_reach) run neck_reach "${STEPS:-3000000}" --task ostrich/neck_reach \
      --value-min -150 --value-max 0 --checkpoint-every 50000 ;;
  # The learning ablation's neck leader over two seeds (reports/rl/ablation, round 3): TD4 with
  # SimBa actor and critics, mean test return -163 at 200k steps against TD4's -219, at TD4's speed.
  # From 608,370 steps (2026-12-22) with hindsight relabelling too, round 5's leader (SimBa + HER).
  neck_reach_simba) changed=(--hindsight-fraction 0.8)
    run neck_reach_simba "${STEPS:-3000000}" --task ostrich/neck_reach \
      --network simba --value-min -150 --value-max 0 --checkpoint-every 50000 ;;
  # Forward speed (m/s) per step: returns between -100 (backwards) and 500 (5 m/s for ever).
  run_torque) run run_torque "${STEPS:-3000000}" --task ostrich/run_torque \
      --value-min -100 --value-max 500 --checkpoint-every 50000 ;;
  run) run run "${STEPS:-3000000}" --task ostrich/run \
      --value-min -100 --value-max 500 --checkpoint-every 50000 ;;
  # Tracking reward in [0, 1] per step: returns between 0 and 100. The shipped policy starts from
  # the actor pretrained on static optimisation of the same clip and explores around it from the
  # first step; mocap_tracking_cyclic_cold is the same run without the warm start, for comparison.
  mocap_tracking_cyclic)
    [ -f runs/cyclic_static_opt.npz ] || .venv/bin/ostrich-static-opt --clip cyclic --out-file runs/cyclic_static_opt.npz
    run mocap_tracking_cyclic "${STEPS:-3000000}" --task ostrich/mocap_tracking --clip cyclic \
      --value-min 0 --value-max 100 --checkpoint-every 50000 \
      --init-from-static-opt runs/cyclic_static_opt.npz --initial-random-steps 0 ;;
  # The learning ablation's tracking lever (reports/rl/ablation, round 8): TD4 learning a
  # residual of +-0.5 excitation per unit action around static optimisation's excitations of
  # the clip (solved with the model's joint damping, which the policy is simulated with). The
  # run keeps its own copy of those excitations (feedforward.npz), so the folder is self-contained.
  mocap_tracking_cyclic_feedforward)
    ff=runs/cyclic_static_opt_damped.npz
    [ -f "$ff" ] || .venv/bin/ostrich-static-opt --clip cyclic --model-damping --out-file "$ff"
    run mocap_tracking_cyclic_feedforward "${STEPS:-3000000}" --task ostrich/mocap_tracking \
      --clip cyclic --value-min 0 --value-max 100 --checkpoint-every 50000 \
      --action-space feedforward --feedforward "$ff" ;;
  mocap_tracking_cyclic_cold) run mocap_tracking_cyclic_cold "${STEPS:-150000}" \
      --task ostrich/mocap_tracking --clip cyclic --value-min 0 --value-max 100 \
      --checkpoint-every 50000 ;;
  *) echo "unknown policy $1" >&2; exit 2 ;;
esac

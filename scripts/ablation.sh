#!/usr/bin/env bash
# The exact commands of the learning ablation (issue 26; reports/rl/ablation/README.md).
# Each variant trains 200,000 control steps and tests every 20,000 (neck_reach: 10 test episodes
# with the run's own test seed, success = beak within 0.05 m; mocap_tracking on cyclic: one
# test-mode episode from frame 0 without noise, whose length / 1,000 is the tracked fraction).
# usage: scripts/ablation.sh TASK VARIANT SEED      (runs into runs/ablation/TASK/VARIANT_seedSEED,
#        resumable: the same line continues an interrupted run)
set -euo pipefail
cd "$(dirname "$0")/.."
task=${1:?usage: ablation.sh neck|tracking VARIANT SEED} variant=${2:?variant} seed=${3:-0}
out="runs/ablation/$task/${variant}_seed$seed"
STEPS=${STEPS:-200000}
case "$task" in
  neck) base=(--task ostrich/neck_reach --value-min -150 --value-max 0 --test-episodes 10) ;;
  tracking) base=(--task ostrich/mocap_tracking --clip cyclic --value-min 0 --value-max 100
                  --test-episodes 1) ;;
  *) echo "unknown task $task" >&2; exit 2 ;;
esac
feedforward_file() {  # static optimisation of the clip with the model's joint damping (~2 min)
  local ff=runs/cyclic_static_opt_damped.npz
  [ -f "$ff" ] || .venv/bin/ostrich-static-opt --clip cyclic --model-damping --out-file "$ff" >&2
  echo "$ff"
}
case "$variant" in
  td4) lever=() ;;                                    # the paper's TD4: the baseline
  published) lever=(--action-mapping published) ;;    # action 0 = no excitation
  simba) lever=(--network simba) ;;                   # SimBa actor and critics
  sac) lever=(--agent sac) ;;                         # SAC, tanh-Gaussian actor
  sac_simba) lever=(--agent sac --network simba) ;;
  crossq) lever=(--agent crossq) ;;                   # batch-renormalised critics, no targets
  crossq_published) lever=(--agent crossq --action-mapping published) ;;  # both neck leaders
  early) lever=(--learning-starts 10000) ;;           # updates from 10k instead of 50k steps
  her) lever=(--hindsight-fraction 0.8) ;;            # hindsight goals, HER's k = 4 (neck)
  dep) lever=(--exploration dep) ;;                   # DEP on the muscle lengths (DEP-RL)
  simba_her) lever=(--network simba --hindsight-fraction 0.8) ;;  # the neck leader with HER
  # 5-step returns, as Tonic's TD4 (tonic/tensorflow/agents/td4.py: replays.Buffer(return_steps=5)),
  # which the paper's runs used; this project's td4 had taken 1-step returns from TD3.
  nstep) lever=(--return-steps 5) ;;
  simba_nstep) lever=(--network simba --return-steps 5) ;;  # with tracking's best lever
  # A quarter of the updates per step (50 every 200 steps, batch 50): the learner is this
  # machine's bottleneck (SimBa: ~15 ms an update, the neck's simulation ~3 ms a step), so it
  # trades learning per step for steps per hour; compared at equal wall time and updates.
  simba_utd4) lever=(--network simba --update-every 200) ;;
  # Residual root forces up to 0.5 body weights (about static optimisation's p95 root residual
  # on the running clips), cost 0.1 per unit mean square (a tenth of the best tracking reward),
  # falling to none at 150,000 steps: the last 50,000 steps and their tests are without help.
  legs) lever=(--variant legs) ;;                     # 68 leg muscles, neck welded
  muscle_length) lever=(--action-space muscle_length) ;;  # target lengths + feedback law
  reference) lever=(--action-space reference) ;;      # lengths around the clip's own
  # The clip's next frame less the bird's joint positions and velocities in the observation
  # (DeepMimic-style trackers see their target; the published task sees only time left).
  simba_observe) lever=(--network simba --observe-reference) ;;
  # Joint damping 0.5 N m s/rad instead of the published 5 (root kept): a human knee's passive
  # damping from pendulum tests is ~0.3 (decay 0.64 per 1.1 s cycle of a ~0.35 kg m2 shank);
  # with 5, static optimisation of cyclic needs 43 % more mean activation (0.163 vs 0.114).
  simba_damping) lever=(--network simba --joint-damping 0.5) ;;
  residual) lever=(--residual-force-bw 0.5 --residual-cost 0.1 --residual-anneal-steps 150000) ;;
  # A residual around static optimisation's excitations of the clip, solved with the model's
  # joint damping (the policy is simulated with it): action 0 plays the solution open-loop
  # (22-27 control steps from frame 0), so learning starts where the other levers end.
  feedforward) lever=(--action-space feedforward --feedforward "$(feedforward_file)") ;;
  # The same on the legs variant (the full bird's solution serves its 68 leg muscles by name):
  # the neck, which holds 54-56 % of the reward's exponent when tracking fails (round 7's
  # tracking-terms study), is welded, so the residual has only the legs to correct.
  legs_feedforward) lever=(--variant legs --action-space feedforward
                           --feedforward "$(feedforward_file)") ;;
  # Round 8's two tracking leaders at the budget together: the feedforward residual learnt by
  # SimBa networks with 5-step returns.
  feedforward_simba_nstep) lever=(--action-space feedforward --feedforward "$(feedforward_file)"
                                  --network simba --return-steps 5) ;;
  *) echo "unknown variant $variant" >&2; exit 2 ;;
esac
light="reports/rl/ablation/runs/$task/${variant}_seed$seed/resume"
has_checkpoint() { [ -f "$out/checkpoints/latest" ] && [ -d "$out/checkpoints/$(cat "$out/checkpoints/latest")" ]; }
if ! has_checkpoint && [ -f "$light/state.pt" ]; then
  # A fresh clone has only the committed light checkpoint of an unfinished run (no replay
  # buffer: it refills from new episodes, so the run is not bit-identical to an uninterrupted one).
  step=$(cat "$light/step"); mkdir -p "$out/checkpoints/$step"
  cp "$light/state.pt" "$light/log.csv" "$out/checkpoints/$step/"
  cp "$light/config.json" "$out/"; echo "$step" > "$out/checkpoints/latest"
fi
if has_checkpoint; then
  exec .venv/bin/ostrich-train --out "$out" --resume --steps "$STEPS"
fi
exec .venv/bin/ostrich-train --out "$out" --steps "$STEPS" --seed "$seed" \
  --checkpoint-every 50000 "${base[@]}" "${lever[@]}"

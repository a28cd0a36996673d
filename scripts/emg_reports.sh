#!/usr/bin/env bash
# The committed EMG reports of static optimisation on `cyclic`, compared with the guinea-fowl EMG:
#   reports/emg_cyclic       the defaults (uniform weighting, toe stance, contact at the foot geoms)
#   reports/emg_path_repair  the published wrapping against the repaired one, otherwise the defaults
#   reports/emg_variants     uniform and volume weighting, with and without the activation-
#                            dynamics bounds; uniform on the clip after residual reduction;
#                            uniform with the model's joint damping kept (the default before
#                            2026-12-18, a simulation aid of the published model)
# Parameters are mechanical choices; none is tuned on the EMG. Run: bash scripts/emg_reports.sh [ROOT]
# (ROOT: where the three folders go, default reports; each folder's README.md is kept)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
ROOT=${1:-reports}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN/ostrich-static-opt" --clip cyclic --out-file "$WORK/uniform.npz"
"$BIN/ostrich-static-opt" --clip cyclic --variant published --out-file "$WORK/published.npz"
"$BIN/ostrich-static-opt" --clip cyclic --weighting volume --out-file "$WORK/volume.npz"
"$BIN/ostrich-static-opt" --clip cyclic --activation-dynamics --out-file "$WORK/dynamics.npz"
"$BIN/ostrich-static-opt" --clip cyclic --weighting volume --activation-dynamics \
    --out-file "$WORK/volume_dynamics.npz"
"$BIN/ostrich-static-opt" --clip cyclic --residual-passes 2 --out-file "$WORK/reduced.npz"
"$BIN/ostrich-static-opt" --clip cyclic --model-damping --out-file "$WORK/damped.npz"
"$BIN/ostrich-emg-report" --out "$ROOT/emg_cyclic" --force --excitations "$WORK/uniform.npz"
"$BIN/ostrich-emg-report" --out "$ROOT/emg_path_repair" --force \
    --excitations "published_paths=$WORK/published.npz" \
    --excitations "repaired_paths=$WORK/uniform.npz"
"$BIN/ostrich-emg-report" --out "$ROOT/emg_variants" --force \
    --excitations "uniform=$WORK/uniform.npz" --excitations "volume=$WORK/volume.npz" \
    --excitations "dynamics=$WORK/dynamics.npz" \
    --excitations "volume_dynamics=$WORK/volume_dynamics.npz" \
    --excitations "residuals_reduced=$WORK/reduced.npz" \
    --excitations "model_damping=$WORK/damped.npz"

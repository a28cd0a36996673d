#!/usr/bin/env bash
# Static optimisation of `cyclic` with uniform and volume weighting, with and without the
# activation-dynamics bounds, compared with the guinea-fowl EMG in one report
# (reports/emg_variants/). Parameters are mechanical choices; none is tuned on the EMG.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN/ostrich-static-opt" --clip cyclic --out-file "$WORK/uniform.npz"
"$BIN/ostrich-static-opt" --clip cyclic --weighting volume --out-file "$WORK/volume.npz"
"$BIN/ostrich-static-opt" --clip cyclic --activation-dynamics --out-file "$WORK/dynamics.npz"
"$BIN/ostrich-static-opt" --clip cyclic --weighting volume --activation-dynamics \
    --out-file "$WORK/volume_dynamics.npz"
"$BIN/ostrich-emg-report" --out reports/emg_variants \
    --excitations "uniform=$WORK/uniform.npz" --excitations "volume=$WORK/volume.npz" \
    --excitations "dynamics=$WORK/dynamics.npz" \
    --excitations "volume_dynamics=$WORK/volume_dynamics.npz"

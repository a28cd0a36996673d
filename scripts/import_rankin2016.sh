#!/usr/bin/env bash
# Rankin et al.'s (2016) OpenSim ostrich (reference_data/rankin2016/, CC0) as workbench tables
# (models/rankin2016/) with its validation report, a floor and foot contact spheres placed from
# the walk's measured ground forces, and its walk and run as 40 Hz clips.
#   bash scripts/import_rankin2016.sh [REPORT_FOLDER]     (default reports/osim_rankin2016)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
SRC=reference_data/rankin2016
OUT=models/rankin2016
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN/ostrich-import" osim "$SRC/Rankin2016_Ostrich.osim" --out-tables "$OUT/tables" --out-specs "$WORK/specs" \
    --group R_femur=leg --group L_femur=leg --report "${1:-reports/osim_rankin2016}" \
    --motion "$SRC/Ostrich_Walk.mot" --motion "$SRC/Ostrich_Run.mot" --stand-ins chosen --force
rm -rf "$OUT/specs"
"$BIN/ostrich-import" contact "$SRC/Ostrich_Walk_GRF_ground.xml" --motion "$SRC/Ostrich_Walk.mot" \
    --tables "$OUT/tables" --specs "$WORK/specs" --out "$OUT/specs"
mkdir -p clips/Rankin2016_Ostrich
for motion in Walk Run; do
    name=rankin2016_$(echo "$motion" | tr 'A-Z' 'a-z')
    rm -f "clips/Rankin2016_Ostrich/$name.npz"
    "$BIN/ostrich-import" mot "$SRC/Ostrich_$motion.mot" --tables "$OUT/tables" --specs "$OUT/specs" \
        --name "$name" --out-file "clips/Rankin2016_Ostrich/$name.npz"
done
# The run is one stride (0.75 s) that starts and ends in the right leg's swing: repeated three
# times so that static optimisation and the EMG report see whole strides (strike to strike).
rm -f clips/Rankin2016_Ostrich/rankin2016_run_cyclic.npz
"$BIN/ostrich-mocap" cyclic --clip rankin2016_run --model Rankin2016_Ostrich --tables "$OUT/tables" \
    --specs "$OUT/specs" --frames 0:30 --repeats 3 \
    --out-file clips/Rankin2016_Ostrich/rankin2016_run_cyclic.npz

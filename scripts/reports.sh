#!/usr/bin/env bash
# make reports: rebuild the folders under reports/ from the project's own models, clips and
# reference data. Each folder is made afresh in a scratch folder, gets the old one's README.md
# (written by hand: it names the folder's commands) and then takes its place, whole or not at all.
#   bash scripts/reports.sh [FOLDER ...]     (default: every folder below; about 3 h on 2 cores,
#                                             mocap_fill's training alone 40 min)
# Two folders are made with the project's own inputs: path_repairs rewrites muscle_tables/ and
# specs/ (scripts/repair_paths.sh) and osim_rankin2016 rewrites models/rankin2016 and its clips
# (scripts/import_rankin2016.sh); mocap_fill retrains the gap filler into models/mocap_fill.
# fidelity needs the published OstrichRL model: PUBLISHED=FOLDER (default ../shared/...); without
# it that folder is left as it is. rl/ablation is redrawn from the runs' committed logs (or
# RUNS=runs/ablation after training); the rest of rl/ needs training and is left as it is.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
PUBLISHED=${PUBLISHED:-../shared/reference/ostrichrl/models/ostrich}
RUNS=${RUNS:-reports/rl/ablation/runs}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
ALL=(architecture calibration emg_cyclic emg_path_repair emg_variants emg_rankin2016 fidelity
     hip_flexion_first inertia mocap_fill mocap_ik osim_export osim_rankin2016 path_repairs
     residuals retarget_rankin2016 rl/ablation stance)
wanted=("$@")
[ ${#wanted[@]} -eq 0 ] && wanted=("${ALL[@]}")

swap() {  # swap NAME: reports/NAME becomes the scratch folder, with the old one's README.md
  rm -f "$WORK/$1/.workbench-outputs"
  if [ -f "reports/$1/README.md" ] && [ ! -f "$WORK/$1/README.md" ]; then
    cp "reports/$1/README.md" "$WORK/$1/"
  fi
  rm -rf "reports/$1.old" && { [ ! -e "reports/$1" ] || mv "reports/$1" "reports/$1.old"; }
  mkdir -p "$(dirname "reports/$1")" && mv "$WORK/$1" "reports/$1" && rm -rf "reports/$1.old"
  echo "rebuilt reports/$1"
}
study() { "$BIN/ostrich-study" "$@"; }

build() {
  local name=$1 out=$WORK/$1
  case "$name" in
    architecture) "$BIN/ostrich-calibrate" --out "$out" --no-figures --threads 1
                  rm -f "$out/moment_arms.csv" ;;  # left out for size
    calibration) "$BIN/ostrich-calibrate" --out "$out" --builtin ;;  # with builtin_comparison.csv
    emg_cyclic|emg_path_repair|emg_variants)
      [ -d "$WORK/emg" ] || bash scripts/emg_reports.sh "$WORK/emg"  # the three at once
      rm -rf "$out" && mv "$WORK/emg/$name" "$out" ;;
    emg_rankin2016) study rankin-static-opt --out "$out"; study rankin-ground-forces --out "$out" ;;
    fidelity) study published-comparison --published "$PUBLISHED" --out "$out" ;;
    hip_flexion_first)
      study hip-flexion-first --out "$out"
      study rankin-retarget --variant flexion-first --out "$out/retarget"
      "$BIN/ostrich-calibrate" --variant flexion-first --out "$WORK/flexion_calibration"
      mkdir -p "$out/calibration"
      cp "$WORK/flexion_calibration/"{length_ranges,path_jumps}.csv "$out/calibration/" ;;
    inertia) "$BIN/ostrich-inertia-report" --out "$out" ;;
    mocap_fill)
      "$BIN/ostrich-mocap" train-filler --steps 24000 --out "$WORK/filler"
      mkdir -p models/mocap_fill && cp "$WORK/filler/"filler.{pt,json} models/mocap_fill/
      for f in errors.csv by_marker.csv by_gap.csv fill_errors.png; do cp "$WORK/filler/$f" "$out/"; done ;;
    mocap_ik) study ik-evaluation --out "$out" ;;
    osim_export) "$BIN/ostrich-export" osim --out-file "$WORK/ostrich.osim" --report "$out" --clip cyclic ;;
    osim_rankin2016) bash scripts/import_rankin2016.sh "$out" ;;
    path_repairs) bash scripts/repair_paths.sh "$out" ;;
    residuals)
      study residuals --passes 3 --out "$out"
      study residuals --passes 3 --shared-com --out "$out"
      study hip-moment-arms --out "$out" ;;
    retarget_rankin2016) study rankin-retarget --out "$out"; study rankin-pose-check --out "$out" ;;
    rl/ablation)  # the committed runs' resume points stay beside the new logs
      mkdir -p "$out/runs" && cp -r reports/rl/ablation/runs/. "$out/runs/"
      study rl-ablation --runs "$RUNS" --out "$out" --force ;;
    stance) study stance --out "$out" ;;
    *) echo "no such report folder: $name (one of: ${ALL[*]})" >&2; exit 2 ;;
  esac
}

for name in "${wanted[@]}"; do
  if [ "$name" = fidelity ] && [ ! -f "$PUBLISHED/ostrich.xml" ]; then
    echo "left reports/fidelity as it is: no published model under $PUBLISHED (set PUBLISHED)"
    continue
  fi
  mkdir -p "$WORK/$name"
  build "$name"
  swap "$name"
done

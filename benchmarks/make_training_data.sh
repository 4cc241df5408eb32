#!/usr/bin/env bash
# The training data of the shipped weights: domain-randomised simulated surveys, both presets,
# several seeds, then one dataset.
#   bash benchmarks/make_training_data.sh OUT_DIR
# The second batch of surveys (a dataset of its own, so the first keeps its line split):
#   GOTH_SEEDS="104 105 106 107 108 109" LAKE_SEEDS="204 205" DATASET=data2 \
#     bash benchmarks/make_training_data.sh OUT_DIR
# Surveys with crossing lines: a seed written SEED@DIRECTION gets 4 lines in that direction
# (degrees clockwise from north) crossed by 4 at right angles, 25 m apart; a plain seed gets
# 6 north-south lines. The held-out surveys of benchmarks/ablation.py run east-west (D1) and at
# 45 / 135 deg (D3), so training directions avoid those:
#   GOTH_SEEDS="110@20 111@65 112@20 113@65" LAKE_SEEDS="206@20" DATASET=data3 bash benchmarks/make_training_data.sh OUT_DIR
# APRON (metres, default 0) simulates that much seabed around each survey's area (apron_m), so the
# outer lines' far range does not run off the terrain; 75 covers the largest randomised range:
#   GOTH_SEEDS="114 115 116@20 117@65 118 119@20" LAKE_SEEDS="207 208@65" APRON=75 DATASET=data4A bash benchmarks/make_training_data.sh OUT_DIR
# WITHOUT_OWN (default 0) is passed to sssbathy dataset --without-own-share: that share of the
# lines is also cut without its own altimeter (only other lines' soundings).
# PRIOR (default nadir-anchored) is passed to sssbathy dataset --prior. Surveys already
# simulated in OUT_DIR are kept, so a dataset can be rebuilt with another prior quickly.
set -euo pipefail
# Use the project's virtual environment (make demo / make test create it) when there is one.
venv="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin"
[ -d "$venv" ] && PATH="$venv:$PATH"
out=${1:-/tmp/sssbathy-train}
goth_seeds=${GOTH_SEEDS:-101 102 103}
lake_seeds=${LAKE_SEEDS:-201 202 203}
dataset=${DATASET:-data}
prior=${PRIOR:-nadir-anchored}
mkdir -p "$out"
common=(--randomize --set width_m=200 --set height_m=200 --set line_spacing_m=25)
[ -n "${APRON:-}" ] && common+=(--set "apron_m=$APRON")
args=()
simulate() {  # preset, name prefix, SEED or SEED@DIRECTION
  local preset=$1 prefix=$2 spec=$3 seed=${3%@*} layout
  if [[ $spec == *@* ]]; then
    layout=(--set lines=4 --set crossing_lines=4 --set crossing_spacing_m=25 --set "line_direction_deg=${spec#*@}")
  else
    layout=(--set lines=6 --set crossing_lines=0 --set line_direction_deg=0)
  fi
  [ -f "$out/${prefix}_$seed/manifest.json" ] || \
    sssbathy -q simulate --out "$out/${prefix}_$seed" --preset "$preset" --seed "$seed" "${common[@]}" "${layout[@]}"
  args+=(--survey "$out/${prefix}_$seed")
}
for spec in $goth_seeds; do simulate gothenburg goth "$spec"; done
for spec in $lake_seeds; do simulate flat-lake lake "$spec"; done
rm -rf "${out:?}/$dataset"
sssbathy -q dataset "${args[@]}" --out "$out/$dataset" --seed 1 --prior "$prior" --without-own-share "${WITHOUT_OWN:-0}"

#!/usr/bin/env bash
# The training data of the shipped weights: domain-randomised simulated surveys, both presets,
# several seeds, lines north-south only (held-out tests use east-west lines), then one dataset.
#   bash benchmarks/make_training_data.sh OUT_DIR
# The second batch of surveys (a dataset of its own, so the first keeps its line split):
#   GOTH_SEEDS="104 105 106 107 108 109" LAKE_SEEDS="204 205" DATASET=data2 \
#     bash benchmarks/make_training_data.sh OUT_DIR
set -euo pipefail
# Use the project's virtual environment (make demo / make test create it) when there is one.
venv="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin"
[ -d "$venv" ] && PATH="$venv:$PATH"
out=${1:-/tmp/sssbathy-train}
goth_seeds=${GOTH_SEEDS:-101 102 103}
lake_seeds=${LAKE_SEEDS:-201 202 203}
dataset=${DATASET:-data}
mkdir -p "$out"
common=(--randomize --set width_m=200 --set height_m=200 --set lines=6 --set line_spacing_m=25 --set crossing_lines=0 --set line_direction_deg=0)
args=()
for seed in $goth_seeds; do
  [ -f "$out/goth_$seed/manifest.json" ] || sssbathy -q simulate --out "$out/goth_$seed" --preset gothenburg --seed $seed "${common[@]}"
  args+=(--survey "$out/goth_$seed")
done
for seed in $lake_seeds; do
  [ -f "$out/lake_$seed/manifest.json" ] || sssbathy -q simulate --out "$out/lake_$seed" --preset flat-lake --seed $seed "${common[@]}"
  args+=(--survey "$out/lake_$seed")
done
rm -rf "${out:?}/$dataset"
sssbathy -q dataset "${args[@]}" --out "$out/$dataset" --seed 1

#!/usr/bin/env bash
# The training data of the shipped weights: domain-randomised simulated surveys, both presets,
# several seeds, lines north-south only (held-out tests use east-west lines), then one dataset.
#   bash benchmarks/make_training_data.sh OUT_DIR
set -euo pipefail
# Use the project's virtual environment (make demo / make test create it) when there is one.
venv="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin"
[ -d "$venv" ] && PATH="$venv:$PATH"
out=${1:-/tmp/sssbathy-train}
mkdir -p "$out"
common=(--randomize --set width_m=200 --set height_m=200 --set lines=6 --set line_spacing_m=25 --set crossing_lines=0 --set line_direction_deg=0)
for seed in 101 102 103; do
  sssbathy -q simulate --out "$out/goth_$seed" --preset gothenburg --seed $seed "${common[@]}"
done
for seed in 201 202 203; do
  sssbathy -q simulate --out "$out/lake_$seed" --preset flat-lake --seed $seed "${common[@]}"
done
args=()
for d in "$out"/goth_* "$out"/lake_*; do args+=(--survey "$d"); done
rm -rf "$out/data"
sssbathy -q dataset "${args[@]}" --out "$out/data" --seed 1

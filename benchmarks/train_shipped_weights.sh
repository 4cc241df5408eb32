#!/usr/bin/env bash
# How the shipped weights were trained (CPU, this 2-core machine); see docs/network.md.
#   bash benchmarks/make_training_data.sh /tmp/sssbathy-train
#   bash benchmarks/train_shipped_weights.sh /tmp/sssbathy-train/data /tmp/sssbathy-weights
set -euo pipefail
data=${1:-/tmp/sssbathy-train/data}
out=${2:-/tmp/sssbathy-weights}
resume=(${RESUME:+--resume})
common=(--epochs 20 --steps 100 --batch 8 --crop 128 --width 8 --blocks 7 --lr 1e-3 --max-minutes 5)
sssbathy -v train "$data" --out "$out/ensemble" --ensemble 3 --seed 0 "${common[@]}" "${resume[@]}"
sssbathy -v train "$data" --out "$out/sidescan-only" --seed 10 --zero-sparse "${common[@]}"
# The shipped ensemble members 1 and 2 were then trained on (resumed) to 11 minutes each:
#   sssbathy -v train "$data" --out "$out/ensemble/member_1" --seed 1 --epochs 20 --steps 100 --batch 8 \
#       --crop 128 --width 8 --blocks 7 --lr 1e-3 --max-minutes 11 --resume      (and member_2 with --seed 2)

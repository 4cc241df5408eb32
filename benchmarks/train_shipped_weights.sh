#!/usr/bin/env bash
# How the shipped weights were trained (CPU, this 2-core machine); see docs/network.md.
#   bash benchmarks/make_training_data.sh /tmp/sssbathy-train
#   bash benchmarks/train_shipped_weights.sh /tmp/sssbathy-train/data /tmp/sssbathy-weights
# DATA may be several dataset folders separated by commas (trained on together).
# The three ensemble members and the sidescan-only model train at the same time, one thread
# each (four processes on two cores), each for a budget of epochs of 100 steps (MEMBER_EPOCHS,
# default 211 as the shipped members; SIDESCAN_EPOCHS, default 105), the learning rate following
# a cosine over those steps. MAX_MINUTES stops each run after the epoch that passes it, and
# RESUME=1 continues the runs in OUT (to a larger budget, the cosine restarts from where it puts
# it). SKIP_SIDESCAN=1 leaves the sidescan-only model as it is.
# INIT=DIR starts each member from DIR/ensemble/member_N/best.pt, widened to WIDTH (default 8)
# when narrower (sssbathy train --init), with LR (default 1e-3) and WARMUP steps (default 0).
# SKIP_MEMBERS=1 trains only the sidescan-only model; SIDESCAN_INIT=CHECKPOINT starts it from
# trained weights (a copy of the shipped sssbathy/weights/fcn-sidescan-only-0.pt taken out of the
# package: registering replaces that file). THREADS (default 1)
# is each process's thread count: 2 when one process has this machine to itself.
set -euo pipefail
# Use the project's virtual environment (make demo / make test create it) when there is one.
venv="$(cd "$(dirname "$0")/.." && pwd)/.venv/bin"
[ -d "$venv" ] && PATH="$venv:$PATH"
IFS=',' read -ra data <<< "${1:-/tmp/sssbathy-train/data}"
out=${2:-/tmp/sssbathy-weights}
member_epochs=${MEMBER_EPOCHS:-211}
sidescan_epochs=${SIDESCAN_EPOCHS:-105}
resume=(${RESUME:+--resume})
stop=(${MAX_MINUTES:+--max-minutes "$MAX_MINUTES"})
common=(--steps 100 --batch 8 --crop 128 --width "${WIDTH:-8}" --blocks 7 --lr "${LR:-1e-3}" --beta 1
        --warmup "${WARMUP:-0}")
export OMP_NUM_THREADS=${THREADS:-1} MKL_NUM_THREADS=${THREADS:-1}
mkdir -p "$out/ensemble"
pids=()
members=(0 1 2)
[ -n "${SKIP_MEMBERS:-}" ] && members=()
for seed in "${members[@]}"; do
  sssbathy -q train "${data[@]}" --out "$out/ensemble/member_$seed" --seed $seed "${common[@]}" \
      --epochs "$member_epochs" "${stop[@]}" "${resume[@]}" ${INIT:+--init "$INIT/ensemble/member_$seed/best.pt"} \
      > "$out/member_$seed.log" 2>&1 &
  pids+=($!)
done
if [ -z "${SKIP_SIDESCAN:-}" ]; then
sssbathy -q train "${data[@]}" --out "$out/sidescan-only" --seed 10 --zero-sparse "${common[@]}" \
    --epochs "$sidescan_epochs" "${stop[@]}" "${resume[@]}" ${SIDESCAN_INIT:+--init "$SIDESCAN_INIT"} > "$out/sidescan-only.log" 2>&1 &
pids+=($!)
fi
for pid in "${pids[@]}"; do wait "$pid"; done

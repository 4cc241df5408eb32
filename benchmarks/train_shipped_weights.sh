#!/usr/bin/env bash
# How the shipped weights were trained (CPU, this 2-core machine); see docs/network.md.
#   bash benchmarks/make_training_data.sh /tmp/sssbathy-train
#   bash benchmarks/train_shipped_weights.sh /tmp/sssbathy-train/data /tmp/sssbathy-weights
# DATA may be several dataset folders separated by commas (trained on together).
# The three ensemble members and the sidescan-only model train at the same time, one thread
# each (four processes on two cores); each stops at its time budget, and the learning rate
# follows a cosine over that budget. MEMBER_MINUTES / SIDESCAN_MINUTES change the budgets.
# RESUME=1 continues the runs in OUT up to the (larger) budgets: the cosine restarts from where
# the new budget puts it. SKIP_SIDESCAN=1 leaves the sidescan-only model as it is.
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
member_minutes=${MEMBER_MINUTES:-85}
sidescan_minutes=${SIDESCAN_MINUTES:-50}
resume=(${RESUME:+--resume})
common=(--epochs 10000 --steps 100 --batch 8 --crop 128 --width "${WIDTH:-8}" --blocks 7 --lr "${LR:-1e-3}" --beta 1
        --warmup "${WARMUP:-0}")
export OMP_NUM_THREADS=${THREADS:-1} MKL_NUM_THREADS=${THREADS:-1}
mkdir -p "$out/ensemble"
pids=()
members=(0 1 2)
[ -n "${SKIP_MEMBERS:-}" ] && members=()
for seed in "${members[@]}"; do
  sssbathy -q train "${data[@]}" --out "$out/ensemble/member_$seed" --seed $seed "${common[@]}" \
      --max-minutes "$member_minutes" "${resume[@]}" ${INIT:+--init "$INIT/ensemble/member_$seed/best.pt"} \
      > "$out/member_$seed.log" 2>&1 &
  pids+=($!)
done
if [ -z "${SKIP_SIDESCAN:-}" ]; then
sssbathy -q train "${data[@]}" --out "$out/sidescan-only" --seed 10 --zero-sparse "${common[@]}" \
    --max-minutes "$sidescan_minutes" "${resume[@]}" ${SIDESCAN_INIT:+--init "$SIDESCAN_INIT"} > "$out/sidescan-only.log" 2>&1 &
pids+=($!)
fi
for pid in "${pids[@]}"; do wait "$pid"; done

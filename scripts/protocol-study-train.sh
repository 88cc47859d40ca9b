#!/usr/bin/env bash
# Trains the arms of the evaluation-protocol study (docs/AGENT.md, "Observation
# normalisation, action noise and the evaluation protocol"): PPO-GRU-512 and PPO-MLP-512
# on the Table 5 reward (Table 4's PPO), observation normalisation on and off, seeds 0-2,
# in chunks of 25 updates (102,500 steps). After each chunk the policy (model.bpk +
# state.json, no optimiser) is copied to <run>/snap-<steps>/ so that the study can score
# the mean and the sampled action along the run. Chunks resume exactly (`train --resume`),
# so a chunked run gives the same numbers as one uninterrupted run, and the script can be
# stopped and started again: finished chunks are skipped.
#
# Usage: scripts/protocol-study-train.sh [ROOT] [CHUNKS]
#   ROOT   output root (default results/protocol-study/runs)
#   CHUNKS chunks per run (default 6, i.e. 615,000 steps)
# XTASK overrides the runner (default: cargo run --release -p xtask --).
# ARMS and SEEDS override the arms ("gru gru-raw-obs mlp mlp-raw-obs") and seeds ("0 1 2").
set -euo pipefail
cd "$(dirname "$0")/.."
root=${1:-results/protocol-study/runs}
chunks=${2:-6}
chunk_steps=102500
xtask=${XTASK:-cargo run --release -q -p xtask --}
arms=${ARMS:-gru gru-raw-obs mlp mlp-raw-obs}
seeds=${SEEDS:-0 1 2}
for seed in $seeds; do
  for arm in $arms; do
    run="$root/ppo-$arm-seed$seed"
    for k in $(seq 1 "$chunks"); do
      steps=$((chunk_steps * k))
      snap="$run/snap-$steps"
      [ -f "$snap/model.bpk" ] && continue
      echo "$(date -u +%H:%M:%S) $run to $steps steps"
      $xtask train --config "configs/train/ppo-$arm.ron" --seed "$seed" --steps "$steps" \
        --out "$run" --resume > "$run.log" 2>&1 || { echo "failed: see $run.log"; exit 1; }
      mkdir -p "$snap.tmp"
      cp "$run/checkpoint/model.bpk" "$run/checkpoint/state.json" "$snap.tmp/"
      mv "$snap.tmp" "$snap"
    done
  done
done
echo "$(date -u +%H:%M:%S) all runs done"

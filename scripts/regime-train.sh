#!/usr/bin/env bash
# Trains the regime study's readings (issue 28, configs/experiments/paper.ron's
# `regime_study`) at the paper's budget into results/policies/paper/<slug>-seed<k>/, two
# runs side by side (one per core), and copies each finished policy (model, state,
# configs, metrics; no optimiser state) to docs/results/paper/policies/<slug>-seed<k>/,
# where `cargo xtask regime-study --profile paper` finds it without training. Resuming is
# exact and finished policies are skipped, so the script can be stopped and started again.
#
# Usage: scripts/regime-train.sh [SLUG...]
#   (default: hold-ppo-gru hold-ppo collision-continues-ppo-gru collision-continues-ppo)
# XTASK overrides the runner (default: target/release/xtask after a release build), SEEDS
# the seeds ("0 1 2"), JOBS the runs side by side (2).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${XTASK:-}" ]; then
  cargo build --release -q -p xtask
  XTASK=target/release/xtask
fi
seeds=${SEEDS:-0 1 2}
slugs=${*:-hold-ppo-gru hold-ppo collision-continues-ppo-gru collision-continues-ppo}
runs=results/policies/paper
shipped=docs/results/paper/policies
mkdir -p "$runs"

config_of() {
  case $1 in
    hold-ppo-gru) echo configs/train/ppo-gru-hold.ron ;;
    hold-ppo) echo configs/train/ppo-mlp-hold.ron ;;
    collision-continues-ppo-gru) echo configs/train/ppo-gru-collision-continues.ron ;;
    collision-continues-ppo) echo configs/train/ppo-mlp-collision-continues.ron ;;
    *) echo "unknown reading policy $1" >&2; return 2 ;;
  esac
}

one() {
  local slug=$1 seed=$2 config run out tmp
  config=$(config_of "$slug")
  run="$runs/$slug-seed$seed"
  out="$shipped/$slug-seed$seed"
  [ -f "$out/model.bpk" ] && return 0
  echo "$(date -u +%H:%M:%S) $run: training $config"
  "$XTASK" train --config "$config" --seed "$seed" --out "$run" --resume > "$run.log" 2>&1 ||
    { echo "failed: see $run.log"; return 1; }
  tmp="$out.partial"
  rm -rf "$tmp" && mkdir -p "$tmp"
  cp "$run/checkpoint/model.bpk" "$run/checkpoint/state.json" "$run/config.ron" \
    "$run/env.ron" "$run/metrics.csv" "$tmp/"
  rm -rf "$out" && mv "$tmp" "$out"
  echo "$(date -u +%H:%M:%S) $out done"
}
export -f one config_of
export XTASK runs shipped

# Reading by reading (the slugs in pairs, PPO-GRU and PPO), seed-major within one, so a
# stopped run leaves whole seeds of both networks of the first readings.
set -- $slugs
while [ $# -gt 0 ]; do
  pair="$1 ${2:-}"
  shift; [ $# -gt 0 ] && shift
  for seed in $seeds; do
    for slug in $pair; do echo "$slug $seed"; done
  done
done | xargs -P "${JOBS:-2}" -L 1 bash -c 'one "$0" "$1"'

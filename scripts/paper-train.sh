#!/usr/bin/env bash
# Trains the `paper` profile's policies (configs/experiments/paper.ron: PPO with
# configs/train/ppo-mlp.ron and PPO-GRU with configs/train/ppo-gru.ron, 5 seeds) into the
# folders the experiments use, results/policies/paper/<slug>-seed<k>/, and copies each
# finished policy (model, state, configs, metrics; no optimiser state) to
# docs/results/paper/policies/<slug>-seed<k>/, where `cargo xtask reproduce --profile
# paper` finds it without training, and exports it there as policy.onnx.
#
# A run starts from a partial policy shipped with its optimiser state
# (docs/results/paper/policies/<slug>-seed<k>/checkpoint/), else from the protocol
# study's run of the same config (results/policies/paper/protocol-study/<arm>-seed<k>/,
# 615,000 steps, from `cargo xtask protocol-study --profile paper`), else from scratch,
# and is resumed to the config's total steps. Resuming is exact, so the result is the
# policy of one uninterrupted run. Finished policies are skipped: the script can be
# stopped and started again.
#
# Usage: scripts/paper-train.sh [SLUG...]   (default: ppo-gru ppo; also ppo-gru-navigator,
# ppo-gru-navigator-residual, ppo-gru-navigator-time-limit, ppo-gru-navigator-movers and
# ppo-gru-navigator-imitation-data2)
# XTASK overrides the runner (default: cargo run --release -q -p xtask --), SEEDS the
# seeds ("0 1 2 3 4"), ARM_PPO_GRU / ARM_PPO the study arm a run starts from.
set -euo pipefail
cd "$(dirname "$0")/.."
xtask=${XTASK:-cargo run --release -q -p xtask --}
seeds=${SEEDS:-0 1 2 3 4}
slugs=${*:-ppo-gru ppo}
runs=results/policies/paper
shipped=docs/results/paper/policies
mkdir -p "$runs"
failed=0
for slug in $slugs; do
  case $slug in
    ppo-gru) config=configs/train/ppo-gru.ron; arm=${ARM_PPO_GRU:-ppo-gru-raw-obs} ;;
    ppo) config=configs/train/ppo-mlp.ron; arm=${ARM_PPO:-ppo-mlp-raw-obs} ;;
    # Issue 31's navigator (not in the paper; SEEDS="0 1 2"), from scratch.
    ppo-gru-navigator) config=configs/train/ppo-gru-navigator.ron; arm=none ;;
    # Its residual variant (issue 31's pilots; SEEDS="0 1 2"), from scratch.
    ppo-gru-navigator-residual) config=configs/train/ppo-gru-navigator-residual.ron; arm=none ;;
    # The residual navigator with running out of time a training failure (SEEDS="0 1 2").
    ppo-gru-navigator-time-limit) config=configs/train/ppo-gru-navigator-time-limit.ron; arm=none ;;
    # The residual navigator that also sees the nearest scan-tracked movers (SEEDS="0 1 2").
    ppo-gru-navigator-movers) config=configs/train/ppo-gru-navigator-movers.ron; arm=none ;;
    # Issue 31's clone of MPPI on twice the demonstrations (SEEDS="1000 1001 1002": the
    # config's seed is 1000). Training-time imitation: demonstrations, DAgger, no PPO.
    ppo-gru-navigator-imitation-data2) config=configs/train/ppo-gru-navigator-imitation-data2.ron; arm=none ;;
    *) echo "unknown policy $slug (ppo-gru, ppo, ppo-gru-navigator, ppo-gru-navigator-residual, ppo-gru-navigator-time-limit, ppo-gru-navigator-movers or ppo-gru-navigator-imitation-data2)"; exit 2 ;;
  esac
  for seed in $seeds; do
    run="$runs/$slug-seed$seed"
    out="$shipped/$slug-seed$seed"
    # Shipped without an optimiser state: finished.
    [ -f "$out/model.bpk" ] && [ ! -d "$out/checkpoint" ] && continue
    if [ ! -d "$run/checkpoint" ]; then
      src=""
      if [ -d "$out/checkpoint" ]; then
        src="$out"
      elif [ -d "$runs/protocol-study/$arm-seed$seed/checkpoint" ]; then
        src="$runs/protocol-study/$arm-seed$seed"
      fi
      if [ -n "$src" ]; then
        mkdir -p "$run"
        cp -r "$src/checkpoint" "$src/config.ron" "$src/env.ron" "$src/metrics.csv" "$run/"
      fi
    fi
    echo "$(date -u +%H:%M:%S) $run: training to the end of $config"
    $xtask train --config "$config" --seed "$seed" --out "$run" --resume > "$run.log" 2>&1 ||
      { echo "failed: see $run.log"; exit 1; }
    tmp="$out.partial"
    rm -rf "$tmp" && mkdir -p "$tmp"
    cp "$run/checkpoint/model.bpk" "$run/checkpoint/state.json" "$run/config.ron" \
      "$run/env.ron" "$run/metrics.csv" "$tmp/"
    # A clone's fit by epoch and its DAgger rounds' episodes (not their labelled steps).
    for f in "$run"/imitation.csv "$run"/dagger-*.csv; do
      if [ -f "$f" ]; then cp "$f" "$tmp/"; fi
    done
    rm -rf "$out" && mv "$tmp" "$out"
    # The ONNX graph beside it (docs/DEPLOYING.md), checked against the engine first.
    # A failed export is reported and the next run goes on: the policy is shipped already.
    $xtask export --checkpoint "$out" > "$run.export.log" 2>&1 ||
      { echo "export failed: see $run.export.log"; failed=1; }
    echo "$(date -u +%H:%M:%S) $out done"
  done
done
echo "$(date -u +%H:%M:%S) all policies done"
exit $failed

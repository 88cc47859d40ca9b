#!/usr/bin/env bash
# Does training depend on the CPU's cache description? Trains each config for a few
# updates as the machine is, then again with the kernel's cache description of every CPU
# replaced by a fake one (a bind mount over /sys/devices/system/cpu/cpu*/cache inside a
# private mount namespace; needs root and `unshare`), and compares the metrics
# (timing columns left out). gemm reads that description once per process to size its
# blocks, so this runs the code paths another CPU model would take, on this machine's
# instruction set.
#
# Usage: scripts/cache-geometry-check.sh [L1D_SIZE L1D_WAYS [STEPS [CONFIG...]]]
#   default: 48K 12 (an Intel Ice Lake / Sapphire Rapids L1d), 41000 steps (10 updates),
#   configs/train/quick-ppo.ron configs/train/quick-ppo-gru.ron
# XTASK overrides the runner (default: cargo run --release -q -p xtask --).
# Prints one line per config: "same" or "DIFFERS". docs/RELIABILITY.md has the results.
set -euo pipefail
cd "$(dirname "$0")/.."
l1_size=${1:-48K}
l1_ways=${2:-12}
steps=${3:-41000}
shift $(($# < 3 ? $# : 3))
configs=${*:-configs/train/quick-ppo.ron configs/train/quick-ppo-gru.ron}
xtask=${XTASK:-cargo run --release -q -p xtask --}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The fake description: this machine's, with L1d replaced.
cpus=()
for cpu in /sys/devices/system/cpu/cpu[0-9]*; do
  [ -d "$cpu/cache" ] || continue
  name=$(basename "$cpu")
  cpus+=("$name")
  mkdir -p "$work/cache/$name"
  for index in "$cpu"/cache/index*; do
    dst="$work/cache/$name/$(basename "$index")"
    mkdir -p "$dst"
    for f in level type size ways_of_associativity coherency_line_size shared_cpu_list; do
      cat "$index/$f" > "$dst/$f" 2>/dev/null || true
    done
    if [ "$(cat "$dst/level")" = 1 ] && [ "$(cat "$dst/type")" = Data ]; then
      echo "$l1_size" > "$dst/size"
      echo "$l1_ways" > "$dst/ways_of_associativity"
    fi
  done
done
mounts=""
for name in "${cpus[@]}"; do
  mounts+="mount --bind '$work/cache/$name' /sys/devices/system/cpu/$name/cache && "
done

for config in $configs; do
  stem=$(basename "$config" .ron)
  $xtask train --config "$config" --steps "$steps" --out "$work/$stem-native" > /dev/null
  unshare -m bash -c "$mounts exec \"\$@\"" _ $xtask train --config "$config" \
    --steps "$steps" --out "$work/$stem-fake" > /dev/null
  # Column 6 is steps_per_second.
  if cmp -s <(cut -d, -f1-5,7- "$work/$stem-native/metrics.csv") \
            <(cut -d, -f1-5,7- "$work/$stem-fake/metrics.csv"); then
    echo "$config: same metrics with an L1d of $l1_size, $l1_ways-way"
  else
    echo "$config: DIFFERS with an L1d of $l1_size, $l1_ways-way"
  fi
done

#!/usr/bin/env bash
# The generalisation study's E4a grid for one shipped policy that the study does not grid
# (its `navigator.also` rows): configs/env/sweep.ron with the realism filters on at each
# lag tau (both axes) and friction mu of the paper profile's grid, as
# OmniWheelConfig::with_realism sets them, 100 episodes from seed 0 per cell, the study's
# episodes. Writes OUT/env/<cell>.ron and OUT/<cell>/{summary.json,episodes.csv}, then
# prints the grid of success rates. Checked: PPO-GRU navigator seed 0 at tau 0.05,
# mu 0.2 gives the published cell's 89%.
#
# Usage: scripts/e4a-cells.sh <policy folder> <out>   (XTASK overrides the runner)
set -euo pipefail
cd "$(dirname "$0")/.."
policy=$1
out=$2
xtask=${XTASK:-cargo run --release -q -p xtask --}
configs=$(pwd)/configs
mkdir -p "$out/env"
taus="0.05 0.1 0.15 0.2 0.25 0.3 0.35 0.4 0.45"
mus="0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9"
for tau in $taus; do
  for mu in $mus; do
    cell="tau$tau-mu$mu"
    cat > "$out/env/realism-$cell.ron" <<EOF
(enabled: true, tau_linear: $tau, tau_angular: $tau, mu: $mu, gravity: 9.81, slip_sigma: (0.3, 0.3, 0.3), lag: Exact)
EOF
    realism=$(cd "$out/env" && pwd)/realism-$cell.ron
    cat > "$out/env/$cell.ron" <<EOF
(robot: "$configs/robot.ron", sensor: "$configs/sensor.ron", reward: "$configs/reward.ron", realism: "$realism", scenario: "$configs/scenarios/sweep.ron", episode: (dt: 0.1, max_steps: 1500, target_radius: 1.0, mode: Evaluation))
EOF
    [ -f "$out/$cell/summary.json" ] ||
      $xtask evaluate --planner policy --checkpoint "$policy" --env "$out/env/$cell.ron" \
        --episodes 100 --out "$out/$cell" > "$out/$cell.log" 2>&1
  done
done
python3 - "$out" "$taus" "$mus" <<'PY'
import json, sys
out, taus, mus = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
rate = {(t, m): json.load(open(f"{out}/tau{t}-mu{m}/summary.json"))["success_rate"]["mean"]
        for t in taus for m in mus}
print("mu \\ tau " + " ".join(f"{t:>5}" for t in taus))
for m in mus:
    print(f"{m:>8} " + " ".join(f"{100 * rate[(t, m)]:5.1f}" for t in taus))
worst = min(rate, key=rate.get)
print(f"worst cell tau {worst[0]}, mu {worst[1]}: {100 * rate[worst]:.1f}%; "
      f"mean {100 * sum(rate.values()) / len(rate):.1f}%")
PY
echo "cells: $out"

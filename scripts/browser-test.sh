#!/usr/bin/env bash
# The replay player in a real browser: writes a replay of a shipped paper policy and DWA
# on one Table 6 episode with `cargo xtask replay`, then loads it from file:// in headless
# Chromium through selenium (tests/browser/test_replay.py): no console errors, the robots
# and movers drawn where the harness recorded them, the keys and the URL's #step work.
# Usage: [XTASK=<xtask binary>] scripts/browser-test.sh [python venv to use]. The page goes to $REPLAY_OUT
# (default: a temporary folder), the screenshot to $REPLAY_SCREENSHOT (default: beside
# the page; REPLAY_SCREENSHOT=docs/images/replay.png makes the docs' one anew).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-browser.sh
venv="${1:-$(mktemp -d)/venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check selenium pytest
out="${REPLAY_OUT:-$(mktemp -d)}"
mkdir -p "$out"
shot="$(realpath -m "${REPLAY_SCREENSHOT:-$out/replay.png}")"
# $XTASK: an xtask binary already built (CI passes the one its tests built).
if [ -n "${XTASK:-}" ]; then
    xtask=("$XTASK")
else
    xtask=(cargo run --release --locked -p xtask --)
fi
"${xtask[@]}" replay --planner dwa \
    --vs policy:docs/results/paper/policies/ppo-gru-seed0 --seed 0 \
    --out "$out/replay.html" --trajectories "$out/trajectories.json"
REPLAY_HTML="$out/replay.html" REPLAY_TRAJECTORIES="$out/trajectories.json" \
    REPLAY_SCREENSHOT="$shot" "$venv/bin/python" -m pytest tests/browser -q
echo "screenshot: $shot"

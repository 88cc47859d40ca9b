#!/usr/bin/env bash
# Issue 32's check, run by .ci/run: the smoke profile through Ray on a local instance
# (ray.init(num_cpus=2, include_dashboard=False)), one task per work unit, then assembled,
# must give the outputs of a plain local run (scripts/compare-results.py: 0 differences).
#     scripts/ray-check.sh VENV XTASK
# VENV: a Python virtual environment (Ray is installed into it from PyPI); XTASK: the
# built xtask binary.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$1"
xtask="$2"
"$venv/bin/pip" install --quiet --disable-pip-version-check ray
work="$(mktemp -d)"
"$xtask" reproduce --profile smoke --jobs 2 --out "$work/local" >"$work/local.log" 2>&1 ||
    { cat "$work/local.log"; exit 1; }
"$venv/bin/python" scripts/ray-units.py --xtask "$xtask" --num-cpus 2 \
    -- reproduce --profile smoke --out "$work/ray" >"$work/ray.log" 2>&1 ||
    { cat "$work/ray.log"; exit 1; }
grep -E "^units:|^reproduce" "$work/ray.log"
python3 scripts/compare-results.py "$work/local" "$work/ray"

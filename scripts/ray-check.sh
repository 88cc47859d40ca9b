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

# A failed unit is reported with its id and log, the cells that need it are skipped, the
# rest run, and nothing is assembled: a plain file where PPO's policy folder goes makes its
# training fail.
mkdir -p "$work/fail/policies/smoke"
touch "$work/fail/policies/smoke/ppo-seed0"
if "$venv/bin/python" scripts/ray-units.py --xtask "$xtask" --num-cpus 2 \
    -- reproduce --profile smoke --out "$work/fail" >"$work/fail.log" 2>&1; then
    echo "ray-units.py succeeded with a failing unit"; cat "$work/fail.log"; exit 1
fi
grep -q "^FAILED unit train-[0-9a-f]* (PPO seed 0" "$work/fail.log" &&
    grep -q "^skipped unit cell-" "$work/fail.log" &&
    grep -Eq "^units: [1-9][0-9]* done, 1 failed, [1-9][0-9]* skipped" "$work/fail.log" &&
    ! grep -q "^assembling" "$work/fail.log" ||
    { echo "the failed unit was not reported as it should be"; cat "$work/fail.log"; exit 1; }
grep -E "^FAILED|^units:" "$work/fail.log"

#!/usr/bin/env python3
"""Where and how close: the first contact of each controller's episodes, from replays.

Reads the files `cargo xtask replay ... --trajectories FILE` writes (one entry per
controller, with its record and every step) and prints, per controller: how its failed
episodes first touched something (a wall or a mover, or never), the step of that first
contact and the target it was heading for, and how near it drove before it: the smallest
clearance (footprint to the nearest wall or mover) up to the first contact, or over the
whole episode where there was none, and the share of those steps within `--near` metres.

Usage:
  for s in $(seq 0 99); do
    cargo xtask replay --planner policy --checkpoint <policy> --vs mppi \
      --env configs/env/rooms.ron --seed $s --out /tmp/r/s$s.html --trajectories /tmp/r/s$s.json
  done
  python3 scripts/first-contacts.py /tmp/r/s*.json
"""
import argparse
import json
from collections import Counter, defaultdict


def quantiles(values, qs=(0.1, 0.25, 0.5, 0.75, 0.9)):
    v = sorted(values)
    if not v:
        return "—"
    return " / ".join(f"{v[round(q * (len(v) - 1))]:.3g}" for q in qs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="replay --trajectories JSON files")
    ap.add_argument("--near", type=float, default=0.3, help="metres (default 0.3)")
    args = ap.parse_args()
    per = defaultdict(lambda: {"episodes": 0, "failed": 0, "first": Counter(),
                               "target": Counter(), "steps": [], "min": [], "near": []})
    for path in args.files:
        for e in json.load(open(path)):
            p = per[e["planner"]]
            steps = e["steps"]
            first = next((s for s in steps if s["in_contact"]), None)
            before = steps[: first["step"]] if first else steps
            p["episodes"] += 1
            if before:
                clear = [s["clearance"] for s in before]
                p["min"].append(min(clear))
                p["near"].append(sum(c < args.near for c in clear) / len(clear))
            if e["record"]["success"]:
                continue
            p["failed"] += 1
            if first is None:
                p["first"]["no contact"] += 1
                continue
            kind = "mover" if first["mover_contact"] else "wall"
            p["first"][kind] += 1
            p["target"][f"{kind}, target {first['target_index'] + 1}"] += 1
            p["steps"].append(first["step"])
    print(f"{len(args.files)} replay files; quantiles are 10 / 25 / 50 / 75 / 90%\n")
    for name, p in per.items():
        print(f"{name}: {p['episodes']} episodes, {p['failed']} failed")
        print(f"  failed episodes' first contact: {dict(p['first'])}")
        print(f"  by the target it was heading for: {dict(sorted(p['target'].items()))}")
        print(f"  step of the first contact: {quantiles(p['steps'])}")
        print(f"  smallest clearance before it (m): {quantiles(p['min'])}")
        share = sum(p["near"]) / max(len(p["near"]), 1)
        print(f"  steps within {args.near} m before it: {100 * share:.1f}%\n")


if __name__ == "__main__":
    main()

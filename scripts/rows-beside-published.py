#!/usr/bin/env python3
"""Puts a policy's per-seed evaluations beside the rival's published rows of the
generalisation study, as table rows `cargo xtask compare-rows` reads, so a policy shipped
after the study was published is judged against MPPI (or another row) by the project's own
seed-aware rule without rerunning the study.

Inputs, one per training seed, in seed order:
  --evaluations DIR...   each DIR/<family>/episodes.csv from
                         `cargo xtask evaluate --planner policy --checkpoint <policy>
                          --env configs/env/<family>.ron --episodes 100 --out DIR/<family>`
                         (100 episodes from seed 0: the study's episodes)
  --e2d-work DIR --slug SLUG --seeds K...
                         optional: the study's E2d cells of the policy, run as units
                         (`cargo xtask plan generalise --profile paper --out OUT`, then
                         `cargo xtask run-unit <id> --out OUT` for the policy's e2d cells;
                         DIR is OUT/generalise/paper/work)
The rival's rows are the published summary's (--published, --rival-row: the index of the
rival in each family's rows; the E2d row by its planner name, --rival).

Writes --out (a JSON of /families/<family>/{policy,rival} and /e2d/<speed>/{policy,rival})
and prints the compare-rows command for each. Only the counts (`runs`), the per-seed
rates and the pooled Wilson interval of the policy's row are set; its other fields are
the rival's and are not read by compare-rows' verdict.
"""
import argparse
import copy
import csv
import json
import math
import os
import statistics

def wilson(hits, n, z=1.959963984540054):
    """The Wilson score interval, as omninav_env::harness::Summary gives it."""
    p = hits / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    w = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return [c - w, c + w]


def row_beside(rival, name, counts):
    r = copy.deepcopy(rival)
    r["planner"] = name
    r["seeds"] = len(counts)
    r["deterministic"] = False
    r["runs"] = [{"hits": h, "episodes": n} for h, n in counts]
    rates = [h / n for h, n in counts]
    r["success_rate"]["mean"] = sum(rates) / len(rates)
    r["success_rate"]["values"] = rates
    r["success_rate"]["std"] = statistics.stdev(rates) if len(rates) > 1 else 0.0
    hits, n = sum(h for h, _ in counts), sum(n for _, n in counts)
    r["pooled"]["success_rate"]["mean"] = hits / n
    r["pooled"]["success_rate"]["ci95"] = wilson(hits, n)
    r["pooled"]["episodes"] = n
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--published", default="docs/results/paper/generalise/summary.json")
    ap.add_argument("--name", required=True, help="the policy's row name")
    ap.add_argument("--evaluations", nargs="+", required=True)
    ap.add_argument("--rival-row", type=int, default=7, help="MPPI's index in a family's rows")
    ap.add_argument("--rival", default="MPPI", help="the rival's planner name in the E2d rows")
    ap.add_argument("--e2d-work")
    ap.add_argument("--slug")
    ap.add_argument("--seeds", nargs="*", default=[])
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    pub = json.load(open(a.published))
    out = {"families": {}, "e2d": {}}
    for family in pub["results"]["families"]:
        # The family's environment file names its evaluation folder; E2a's fixed U-trap
        # has no movers and is not in the navigator's comparison.
        fam = os.path.splitext(os.path.basename(family["env"]))[0]
        if fam == "u-trap":
            continue
        rival = family["rows"][a.rival_row]
        counts = []
        for d in a.evaluations:
            rows = list(csv.DictReader(open(os.path.join(d, fam, "episodes.csv"))))
            counts.append((sum(r["success"] == "true" for r in rows), len(rows)))
        out["families"][fam] = {"policy": row_beside(rival, a.name, counts), "rival": rival}
    if a.e2d_work:
        e2d = pub["results"]["navigator"]["e2d"]
        rival_rows = next(r for r in e2d["rows"] if r["planner"] == a.rival)["rows"]
        for j, speed in enumerate(e2d["speeds"]):
            counts = []
            for k in a.seeds:
                cell = os.path.join(a.e2d_work, f"e2d-{speed:.2f}-{a.slug}-seed{k}.json")
                records = json.load(open(cell))["output"]
                counts.append((sum(1 for r in records if r["success"]), len(records)))
            out["e2d"][f"{speed:.2f}"] = {
                "policy": row_beside(rival_rows[j], a.name, counts),
                "rival": rival_rows[j],
            }
    with open(a.out, "w") as f:
        json.dump(out, f)
    for part, cells in out.items():
        for key in cells:
            print(f"cargo xtask compare-rows {a.out} --a /{part}/{key}/policy --b /{part}/{key}/rival")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Expected wall time of a plan on N nodes, from unit times measured on this machine
(docs/SCALING.md).

    scripts/scaling-estimate.py PLAN.json [PLAN.json ...] --measured RESULTS [--policies DIR]
        [--nodes 1 4 16 64] [--fastest]

PLAN.json is what `cargo xtask plan COMMAND ... --json` prints (or the
<out>/units/plan-COMMAND-PROFILE.json it writes). A unit's time is measured when RESULTS
holds its output: a cell's cached record stores the seconds it took, a policy folder's
metrics.csv its training rate (also looked up by folder name under --policies, e.g. the
shipped docs/results/paper/policies). A unit without a measurement (another training
seed, say) takes the mean of the measured units of its family (its output path with the
seed number left out), else its kind's measured rate per episode or training step; the
measurements of every plan given are pooled. With --fastest every unit of a family takes
its family's fastest measured time: the estimate for machines that run nothing else
(measured times include whatever else ran beside them).

Each plan is estimated alone, and, with several, all of them together (a unit that two
commands share, such as a policy, counted once).

Each node runs one unit at a time, as fast as the machine it was measured on (a unit
uses that machine's cores); training units and the cells that need none start first,
longest first, and a cell waits for the policies it scores. Prints a JSON summary.
"""
import argparse
import csv
import heapq
import json
import re
from pathlib import Path

SEED = re.compile(r"seed\d+")


def training_seconds(folder):
    f = folder / "metrics.csv"
    if not f.exists():
        return None
    total, prev = 0.0, 0
    for row in csv.DictReader(f.open()):
        steps, sps = int(row["steps"]), float(row["steps_per_second"])
        if sps > 0:
            total += (steps - prev) / sps
        prev = steps
    return total


def measured(u, results, policies):
    out = Path(u["output"])
    if u["kind"] == "cell":
        f = results / out
        if f.exists():
            return json.loads(f.read_text()).get("seconds")
        return None
    for folder in [results / out] + ([policies / out.name] if policies else []):
        s = training_seconds(folder)
        if s is not None:
            return s
    return None


def makespan(units, secs, nodes):
    """List scheduling on `nodes` identical nodes with the plan's dependencies."""
    by_id = {u["id"]: u for u in units}
    waiting = {u["id"]: {n for n in u["needs"] if n in by_id} for u in units}
    needed_by = {}
    for uid, deps in waiting.items():
        for d in deps:
            needed_by.setdefault(d, []).append(uid)
    # Priority: training first, then longest first.
    key = lambda uid: (by_id[uid]["kind"] != "train", -secs[uid])
    ready = sorted((uid for uid, d in waiting.items() if not d), key=key)
    running, free, now = [], nodes, 0.0
    while ready or running:
        while free and ready:
            uid = ready.pop(0)
            heapq.heappush(running, (now + secs[uid], uid))
            free -= 1
        now, done = heapq.heappop(running)
        free += 1
        for nxt in needed_by.get(done, []):
            waiting[nxt].discard(done)
            if not waiting[nxt]:
                ready.append(nxt)
        ready.sort(key=key)
    return now


def estimate(units, secs, source, nodes):
    kinds = {}
    for u in units:
        k = kinds.setdefault(u["kind"], {"units": 0, "measured": 0, "hours": 0.0, "size": 0, "max_s": 0.0})
        k["units"] += 1
        k["measured"] += source[u["id"]] == "measured"
        k["hours"] += secs[u["id"]] / 3600
        k["size"] += u["size"]
        k["max_s"] = max(k["max_s"], secs[u["id"]])
    for k in kinds.values():
        k["mean_s"] = k["hours"] * 3600 / k["units"]
    return {
        "units": len(units),
        "kinds": kinds,
        "work_hours": sum(secs[u["id"]] for u in units) / 3600,
        "wall_hours": {str(n): makespan(units, secs, n) / 3600 for n in nodes},
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("plans", nargs="+")
    p.add_argument("--measured", required=True, help="a results folder holding measured units")
    p.add_argument("--policies", help="a folder of trained policies (<slug>-seed<k>/metrics.csv)")
    p.add_argument("--nodes", type=int, nargs="+", default=[1, 4, 16, 64])
    p.add_argument("--fastest", action="store_true", help="each family at its fastest measured time")
    a = p.parse_args()
    plans = [json.loads(Path(f).read_text()) for f in a.plans]
    every = {}
    for plan in plans:
        for u in plan["units"]:
            every.setdefault(u["id"], u)
    units = list(every.values())
    results, policies = Path(a.measured), Path(a.policies) if a.policies else None

    secs, source = {}, {}
    for u in units:
        s = measured(u, results, policies)
        if s is not None:
            secs[u["id"]], source[u["id"]] = s, "measured"
    family = {}
    for u in units:
        if u["id"] in secs:
            family.setdefault(SEED.sub("seed*", u["output"]), []).append(secs[u["id"]])
    rate = {}
    for kind in ("train", "cell"):
        m = [(secs[u["id"]], u["size"]) for u in units if u["kind"] == kind and u["id"] in secs]
        if m:
            rate[kind] = sum(s for s, _ in m) / max(1, sum(n for _, n in m))
    for u in units:
        fam = family.get(SEED.sub("seed*", u["output"]))
        if a.fastest and fam:
            secs[u["id"]] = min(fam)
            source.setdefault(u["id"], "family")
        if u["id"] in secs:
            continue
        if fam:
            secs[u["id"]], source[u["id"]] = sum(fam) / len(fam), "family"
        elif u["kind"] in rate:
            secs[u["id"]], source[u["id"]] = rate[u["kind"]] * u["size"], "rate"
        else:
            raise SystemExit(f"no measurement of any {u['kind']} unit: cannot estimate {u['id']}")

    out = {"fastest": a.fastest, "plans": []}
    for plan in plans:
        out["plans"].append({"command": plan["command"], "profile": plan["profile"],
                             **estimate(plan["units"], secs, source, a.nodes)})
    if len(plans) > 1:
        out["together"] = estimate(units, secs, source, a.nodes)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Run an omninav experiment command on a Ray cluster, one Ray task per work unit
(docs/SCALING.md), then assemble its outputs with the command itself.

    python3 scripts/ray-units.py [--address ADDR] [--xtask PATH] -- COMMAND [FLAGS...]

e.g. `python3 scripts/ray-units.py --address auto -- reproduce --profile paper`.

1. `xtask plan COMMAND FLAGS --json` lists the units (training runs, evaluation cells)
   with their ids and dependencies, and writes each unit's file under <out>/units/.
2. Each pending unit becomes one Ray task running `xtask run-unit ID`, its output to
   <out>/units/logs/<ID>.log; a cell's task takes the tasks of the policies it scores as
   arguments, so Ray starts it only after they finish. Ray schedules; this script only
   submits. The results folder must be on a filesystem every node shares, and the xtask
   binary at the same path on each.
3. A failed unit is reported with its id and log; the units that need it are skipped,
   the rest go on. Without failures, `xtask COMMAND FLAGS --assemble` builds the outputs
   from the trained policies and cached cells, computing nothing (it fails if anything
   is missing), so they are the outputs a local run gives.

Without --address a local Ray instance is started (ray.init(num_cpus=N,
include_dashboard=False)). Per-unit wall times go to <out>/units/ray-COMMAND-PROFILE.json.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def run_unit(xtask, uid, out, log, jobs, *needed):
    """One unit in a subprocess; a unit whose policies failed is skipped, not run."""
    missing = [n["id"] for n in needed if n["status"] != "done"]
    if missing:
        return {"id": uid, "status": "skipped", "because": missing, "seconds": 0.0}
    start = time.time()
    with open(log, "w") as f:
        rc = subprocess.run(
            [xtask, "run-unit", uid, "--out", out, "--jobs", str(jobs)],
            stdout=f, stderr=subprocess.STDOUT, cwd=REPO,
        ).returncode
    return {
        "id": uid,
        "status": "done" if rc == 0 else "failed",
        "rc": rc,
        "log": log,
        "seconds": time.time() - start,
        "node": os.uname().nodename,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--address", help="a running Ray cluster (ray.init(address=...)); default: a local instance")
    p.add_argument("--num-cpus", type=int, default=os.cpu_count(), help="CPUs of the local instance")
    p.add_argument("--xtask", default=str(REPO / "target/release/xtask"), help="the xtask binary")
    p.add_argument("--train-cpus", type=int, default=1, help="CPUs a training unit reserves")
    p.add_argument("--cell-cpus", type=int, default=1, help="CPUs (and threads) an evaluation cell uses")
    p.add_argument("--no-assemble", action="store_true", help="run the units only")
    p.add_argument("command", nargs=argparse.REMAINDER, help="-- COMMAND [FLAGS...] as for cargo xtask")
    args = p.parse_args()
    cmd = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not cmd:
        p.error("name the command after --, e.g. -- reproduce --profile smoke")
    xtask = str(Path(args.xtask).resolve())

    planned = subprocess.run([xtask, "plan", *cmd, "--json"], capture_output=True, text=True, cwd=REPO)
    if planned.returncode != 0:
        sys.exit(f"xtask plan failed:\n{planned.stdout}{planned.stderr}")
    plan = json.loads(planned.stdout)
    out = plan["out"]
    logs = Path(out) / "units" / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    pending = [u for u in plan["units"] if not u["done"]]
    print(f"{plan['command']} ({plan['profile']}): {len(plan['units'])} units, {len(pending)} to run")

    import ray  # imported late: `--help` and a failed plan need no Ray

    if args.address:
        ray.init(address=args.address)
    else:
        ray.init(num_cpus=args.num_cpus, include_dashboard=False)
    task = ray.remote(run_unit)
    refs = {}
    # The plan lists training units first, so every dependency is submitted before
    # the cells that need it.
    for u in pending:
        cpus = args.train_cpus if u["kind"] == "train" else args.cell_cpus
        deps = [refs[n] for n in u["needs"] if n in refs]
        refs[u["id"]] = task.options(num_cpus=cpus, max_retries=2).remote(
            xtask, u["id"], out, str(logs / f"{u['id']}.log"), cpus, *deps
        )
    results, waiting, start = [], list(refs.values()), time.time()
    while waiting:
        ready, waiting = ray.wait(waiting, num_returns=1)
        r = ray.get(ready[0])
        results.append(r)
        failed = sum(x["status"] == "failed" for x in results)
        print(f"[{time.time() - start:7.1f} s] {len(results)}/{len(refs)} units, {failed} failed: "
              f"{r['id']} {r['status']}", flush=True)
    ray.shutdown()

    by_id = {u["id"]: u for u in plan["units"]}
    timing = Path(out) / "units" / f"ray-{plan['command']}-{plan['profile']}.json"
    timing.write_text(json.dumps([{**r, "kind": by_id[r["id"]]["kind"], "size": by_id[r["id"]]["size"],
                                   "label": by_id[r["id"]]["label"]} for r in results], indent=1))
    failed = [r for r in results if r["status"] == "failed"]
    skipped = [r for r in results if r["status"] == "skipped"]
    for r in failed:
        print(f"FAILED unit {r['id']} ({by_id[r['id']]['label']}): exit {r['rc']}, log {r['log']}", file=sys.stderr)
    for r in skipped:
        print(f"skipped unit {r['id']}: it needs {', '.join(r['because'])}", file=sys.stderr)
    print(f"units: {len(results) - len(failed) - len(skipped)} done, {len(failed)} failed, "
          f"{len(skipped)} skipped in {time.time() - start:.1f} s; wall times in {timing}")
    if failed or skipped:
        sys.exit(1)
    if args.no_assemble:
        return
    assemble = plan["assemble"]
    print(f"assembling: xtask {' '.join(assemble)}", flush=True)
    sys.exit(subprocess.run([xtask, *assemble], cwd=REPO).returncode)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Compare two results trees number for number, ignoring what may change without a
behaviour change: timings, the CPU name, output paths, cache keys and figure bytes.

    scripts/compare-results.py BEFORE AFTER [--profile P]

Compares every summary.json (all values except timing keys), every CSV (all columns except
timing ones) and every report.md (with timing phrases and training-time table columns
masked). Exits 1 on a difference."""
import csv, json, re, sys
from pathlib import Path

# model_hash hashes the checkpoint file, which differs between identical runs; the
# training metrics and every evaluation of the policy are compared instead.
TIMING_KEYS = {"model_hash", "elapsed_s", "evaluation_s", "finished_unix_s", "cpu", "command", "cache_key",
               "key", "training_min", "train_minutes", "minutes", "wall_s", "seconds"}
TIMING_COLS = {"mean_plan_us", "max_plan_us", "steps_per_second", "plan_us", "time_s"}
PATH_RE = re.compile(r"(/tmp|/work)[^\s`)\"']*")
TIME_RE = re.compile(r"\b\d+(\.\d+)?\s*(s|ms|min|µs|us)\b")


def mask(text, a, b):
    for root in sorted((str(a), str(b)), key=len, reverse=True):
        text = text.replace(root, "<ROOT>")
    text = PATH_RE.sub("<PATH>", text)
    return TIME_RE.sub("<T>", text)


# Report table columns that hold wall-clock time (their summary keys are in TIMING_KEYS);
# a bare number there has no unit for TIME_RE to find. Simulated episode time
# ("time (s)") is a result and is compared.
TIMING_HEADERS = re.compile(r"training time")


def mask_tables(lines):
    """Each cell under a TIMING_HEADERS header, masked."""
    out, masked = [], set()
    for i, line in enumerate(lines):
        if line.startswith("|") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            masked = {k for k, c in enumerate(line.split("|")) if TIMING_HEADERS.search(c)}
        elif not line.startswith("|"):
            masked = set()
        elif masked and not line.startswith("|---"):
            cells = line.split("|")
            line = "|".join("<T>" if k in masked else c for k, c in enumerate(cells))
        out.append(line)
    return out


def walk(v, path, out):
    if isinstance(v, dict):
        for k, x in v.items():
            if k in TIMING_KEYS or k.endswith("_s") or "plan_us" in k or "time" in k.lower() or "minutes" in k:
                continue
            walk(x, f"{path}/{k}", out)
    elif isinstance(v, list):
        for i, x in enumerate(v):
            walk(x, f"{path}[{i}]", out)
    else:
        out[path] = v


def main():
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    diffs, checked = [], 0
    for fa in sorted(a.rglob("*")):
        rel = fa.relative_to(a)
        if not fa.is_file() or "work" in rel.parts or fa.suffix not in (".json", ".csv", ".md"):
            continue
        fb = b / rel
        if not fb.exists():
            diffs.append(f"{rel}: missing in {b}")
            continue
        checked += 1
        if fa.suffix == ".json":
            va, vb = {}, {}
            walk(json.loads(fa.read_text()), "", va)
            walk(json.loads(fb.read_text()), "", vb)
            for k in sorted(set(va) | set(vb)):
                x, y = va.get(k), vb.get(k)
                if isinstance(x, str) and isinstance(y, str):
                    x, y = mask(x, a, b), mask(y, a, b)
                if x != y:
                    diffs.append(f"{rel}{k}: {x!r} != {y!r}")
        elif fa.suffix == ".csv":
            ra = list(csv.DictReader(fa.open()))
            rb = list(csv.DictReader(fb.open()))
            if len(ra) != len(rb):
                diffs.append(f"{rel}: {len(ra)} rows != {len(rb)} rows")
                continue
            for i, (x, y) in enumerate(zip(ra, rb)):
                for k in set(x) | set(y):
                    if k in TIMING_COLS:
                        continue
                    if x.get(k) != y.get(k):
                        diffs.append(f"{rel} row {i} {k}: {x.get(k)!r} != {y.get(k)!r}")
        else:
            la = mask_tables(mask(fa.read_text(), a, b).splitlines())
            lb = mask_tables(mask(fb.read_text(), a, b).splitlines())
            for i, (x, y) in enumerate(zip(la, lb)):
                if x != y:
                    diffs.append(f"{rel}:{i + 1}:\n  - {x[:300]}\n  + {y[:300]}")
            if len(la) != len(lb):
                diffs.append(f"{rel}: {len(la)} lines != {len(lb)} lines")
    for d in diffs[:60]:
        print(d)
    print(f"{checked} files compared, {len(diffs)} differences")
    sys.exit(1 if diffs or checked == 0 else 0)


main()

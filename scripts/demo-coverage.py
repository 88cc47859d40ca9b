#!/usr/bin/env python3
"""How well a teacher's demonstrations cover the states a clone must learn, by how near the
nearest tracked mover is (docs/REPRODUCING.md, "imitation pilots").

    scripts/demo-coverage.py RUN/demonstrations.bin [--sectors 36] [--reach 8]
        [--queries 6000] [--k 10] [--seed 0]

Reads the file `cargo xtask train` writes for an `imitation` config (the observations and
the teacher's normalised commands, crates/agent/src/imitation.rs, `Demonstrations::save`)
of an environment with `observation.movers` (S sectors, 5 goal and velocity terms, then
6 numbers a mover slot; docs/ENVIRONMENT.md). For `--queries` steps drawn at random it
finds the `--k` nearest demonstrated steps of other episodes in the standardised
observation space and reports, per band of the nearest tracked mover's edge distance:

- the mean distance to those neighbours (how densely the band is demonstrated);
- the squared error of the step's command to the neighbours' mean command, per action
  dimension: what a smooth fit of these demonstrations could not explain (a k-NN estimate
  of the irreducible error plus the error of sparse data);
- how often the neighbours' lateral commands disagree in sign (one above +0.3, one below
  -0.3): a sign of two ways round an obstacle, which a mean-squared clone averages.

The last table compares the bands at matched neighbour distance (quartiles over all
queries): if near-mover steps err more there too, the labels themselves are ambiguous;
if not, they are only sparser. Needs numpy.
"""
import argparse
import struct

import numpy as np


def load(path):
    b = open(path, "rb").read()
    if b[:8] != b"OMNDEMO1":
        raise SystemExit(f"{path}: not omninav demonstrations")
    at = 8

    def u64():
        nonlocal at
        v = struct.unpack_from("<Q", b, at)[0]
        at += 8
        return v

    recipe_len = u64()
    at += recipe_len  # the recipe text
    obs_dim, act_dim, n = u64(), u64(), u64()
    obs, act, episode = [], [], []
    for i in range(n):
        _seed, _success, steps = u64(), u64(), u64()
        obs.append(np.frombuffer(b, "<f4", steps * obs_dim, at).reshape(steps, obs_dim))
        at += 4 * steps * obs_dim
        act.append(np.frombuffer(b, "<f4", steps * act_dim, at).reshape(steps, act_dim))
        at += 4 * steps * act_dim
        episode.append(np.full(steps, i))
    if at != len(b):
        raise SystemExit(f"{path}: trailing bytes")
    return np.concatenate(obs), np.concatenate(act), np.concatenate(episode), n


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("demonstrations")
    p.add_argument("--sectors", type=int, default=36)
    p.add_argument("--reach", type=float, default=8.0)
    p.add_argument("--queries", type=int, default=6000)
    p.add_argument("--k", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    obs, act, episode, n = load(a.demonstrations)
    slots = obs.shape[1] - a.sectors - 5
    if slots <= 0 or slots % 6:
        raise SystemExit(
            f"{obs.shape[1]} observation numbers are not {a.sectors} sectors, 5 terms and "
            "mover slots of 6: an environment without observation.movers?"
        )
    first = a.sectors + 5
    edge = np.where(obs[:, first] > 0.5, obs[:, first + 5] * a.reach, np.inf)
    print(f"{len(obs)} steps of {n} episodes, {obs.shape[1]} observation numbers, "
          f"{act.shape[1]} action dimensions")

    z = ((obs - obs.mean(0)) / (obs.std(0) + 1e-6)).astype(np.float32)
    zz = (z * z).sum(1)
    rng = np.random.default_rng(a.seed)
    q = rng.choice(len(obs), min(a.queries, len(obs)), replace=False)
    err, dist, split = [], [], []
    for chunk in np.array_split(q, max(1, len(q) // 200)):
        d = zz[chunk, None] - 2.0 * z[chunk] @ z.T + zz[None, :]
        # A step's own episode holds its neighbours in time, which say nothing of coverage.
        d[episode[chunk, None] == episode[None, :]] = np.inf
        nn = np.argpartition(d, a.k, axis=1)[:, : a.k]
        err.append(((act[chunk] - act[nn].mean(1)) ** 2).mean(1))
        dist.append(np.sqrt(np.maximum(np.take_along_axis(d, nn, 1), 0.0)).mean(1))
        lateral = act[nn][:, :, 1]
        split.append((lateral > 0.3).any(1) & (lateral < -0.3).any(1))
    err, dist, split = map(np.concatenate, (err, dist, split))
    e = edge[q]

    bands = [
        ("within 2 m", e < 2.0),
        ("2-3 m", (e >= 2.0) & (e < 3.0)),
        ("3-5 m", (e >= 3.0) & (e < 5.0)),
        ("beyond 5 m or none", e >= 5.0),
        ("all", np.ones(len(q), bool)),
    ]
    print(f"\nshare of all steps with a tracked mover's edge within 2 m: "
          f"{100 * (edge < 2).mean():.1f}%, within 3 m: {100 * (edge < 3).mean():.1f}%")
    print(f"\n{len(q)} queries, {a.k} neighbours from other episodes each\n")
    print("| nearest mover's edge | queries | neighbour distance | k-NN command error | lateral split |")
    print("|---|---|---|---|---|")
    for name, m in bands:
        if m.any():
            print(f"| {name} | {m.sum()} | {dist[m].mean():.2f} | {err[m].mean():.4f} | "
                  f"{100 * split[m].mean():.0f}% |")

    print("\nAt matched neighbour distance (quartiles over all queries), mover within 3 m "
          "against the rest:\n")
    print("| neighbour distance | near: queries | near: error | rest: queries | rest: error |")
    print("|---|---|---|---|---|")
    edges = np.quantile(dist, [0.0, 0.25, 0.5, 0.75, 1.0])
    # Half-open quartiles, the last one closed: each query falls in exactly one.
    quartile = np.clip(np.searchsorted(edges, dist, side="right") - 1, 0, 3)
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        sel = quartile == i
        near, rest = sel & (e < 3.0), sel & (e >= 3.0)
        ne = f"{err[near].mean():.4f}" if near.any() else "—"
        re_ = f"{err[rest].mean():.4f}" if rest.any() else "—"
        print(f"| {lo:.2f}–{hi:.2f} | {near.sum()} | {ne} | {rest.sum()} | {re_} |")


if __name__ == "__main__":
    main()

"""Stable-Baselines3 PPO on omninav's env beside the numpy anchor env, back to back in one process.

Run from the repository root, in the anchors' venv with omninav installed
(`cd crates/python && maturin develop --release`):

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /tmp/anchors-venv/bin/python \
        crates/python/bench/sb3_rollout.py [--steps 12240] [--threads 2] [--only all|omninav|numpy]

The training set-up is the anchor's own: this script imports `sb3_ppo_mlp.run` from `--anchors`
(PPO MlpPolicy, separate actor/critic 3 x 512, 20 envs in DummyVecEnv, n_steps 204, batch 2048,
10 epochs, SPEC section 7 hyper-parameters, bench_common.PhaseTimer around each rollout) and
runs it twice: once as is (numpy OmniWheelEnv), once with its env factory `make_env(seed)`
swapped for one that builds `omninav.OmniWheelEnv(config=--config)` and resets it with that seed
(env i of 20 gets seed + i, as in the anchor). omninav runs first by default, so any one-off
warm-up cost in torch falls on it (`--order numpy,omninav` to swap).
Reported per env: total steps/s over model.learn (rollout + update), rollout-phase seconds and
steps/s (policy forward + DummyVecEnv + env.step), update seconds (wall - rollout), SB3's time/fps;
and the omninav / numpy ratios of steps/s. Final lines: `RESULT sb3_ppo_mlp512x3_<env> ...`,
`RESULT sb3_rollout_ratio ...`.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
import warnings

# The anchors sit beside the checkout: <repo>/../shared/anchors.
ANCHORS = Path(__file__).resolve().parents[3].parent / "shared" / "anchors"


def omninav_factory(config: str):
    import omninav

    def make_env(seed=None, **kw):  # same contract as omniwheel_gym.make_env
        def _f():
            env = omninav.OmniWheelEnv(config=config, **kw)
            env.reset(seed=seed)
            return env
        return _f
    return make_env


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="configs/env/train.ron")
    ap.add_argument("--anchors", default=str(ANCHORS))
    ap.add_argument("--steps", type=int, default=12_240, help="timesteps per model.learn (3 rollouts of 4080)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", choices=["all", "omninav", "numpy"], default="all")
    ap.add_argument("--order", default="omninav,numpy")
    a = ap.parse_args()
    sys.path.insert(0, a.anchors)
    import torch
    import sb3_ppo_mlp  # the anchor: PPO set-up, N_ENVS, run(); imports bench_common, omniwheel_gym
    from bench_common import versions

    torch.set_num_threads(a.threads)
    warnings.filterwarnings("ignore", message=".*mini-batch.*")
    print(versions())
    print(f"anchor set-up: {sb3_ppo_mlp.N_ENVS} envs x n_steps {sb3_ppo_mlp.N_STEPS}, batch {sb3_ppo_mlp.BATCH}, "
          f"{sb3_ppo_mlp.EPOCHS} epochs; config {a.config}")

    factories = {"numpy": sb3_ppo_mlp.make_env}
    if a.only in ("all", "omninav"):
        factories["omninav"] = omninav_factory(a.config)
    order = [k for k in a.order.split(",") if k in factories and a.only in ("all", k)]

    res = {}
    for name in order:
        sb3_ppo_mlp.make_env = factories[name]  # run() looks make_env up in its module at call time
        sps, fps, n, wall, roll = sb3_ppo_mlp.run(a.steps, seed=a.seed)
        res[name] = dict(sps=sps, fps=fps, n=n, wall=wall, roll=roll, upd=wall - roll, roll_sps=n / roll)
        print(f"{name}: {n} steps in {wall:.1f}s -> {sps:.0f} steps/s (SB3 time/fps={fps}); "
              f"rollout {roll:.1f}s ({n / roll:.0f} steps/s), update {wall - roll:.1f}s", flush=True)
    sb3_ppo_mlp.make_env = factories["numpy"]

    print("\n| env | steps | wall s | steps/s (total) | rollout s | rollout steps/s | "
          "rollout µs/step | update s | SB3 time/fps |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in res.items():
        print(f"| {name} | {r['n']} | {r['wall']:.2f} | {r['sps']:.0f} | {r['roll']:.2f} | {r['roll_sps']:.0f} | "
              f"{r['roll'] / r['n'] * 1e6:.0f} | {r['upd']:.2f} | {r['fps']} |")
    for name, r in res.items():
        print(f"RESULT sb3_ppo_mlp512x3_{name} steps_per_s={r['sps']:.0f} rollout_steps_per_s={r['roll_sps']:.0f} "
              f"rollout_s={r['roll']:.2f} update_s={r['upd']:.2f} steps={r['n']} threads={a.threads}")
    if "omninav" in res and "numpy" in res:
        o, p = res["omninav"], res["numpy"]
        saved = (p["roll"] - o["roll"]) / p["n"] * 1e6
        print(f"\nomninav / numpy: rollout steps/s {o['roll_sps'] / p['roll_sps']:.2f}x, "
              f"total steps/s {o['sps'] / p['sps']:.2f}x; rollout time saved {saved:.0f} µs per env-step")
        print(f"RESULT sb3_rollout_ratio rollout_speedup={o['roll_sps'] / p['roll_sps']:.3f} "
              f"total_speedup={o['sps'] / p['sps']:.3f} rollout_us_saved_per_step={saved:.1f}")


if __name__ == "__main__":
    main()

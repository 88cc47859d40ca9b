"""Raw step rate from Python: omninav's bindings beside the numpy anchor env.

Run from the repository root, in the anchors' venv with omninav installed
(`cd crates/python && maturin develop --release`):

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /tmp/anchors-venv/bin/python \
        crates/python/bench/step_rate.py [--steps 30000] [--runs 3] [--only all|omninav|numpy]

Each run steps `--steps` env-steps with pre-generated uniform [-1, 1] float32 actions:
  (a) omninav.OmniWheelEnv, one env, env.reset() when an episode ends;
  (b) omninav.VecOmniWheel, `--num-envs` envs (autoreset NEXT_STEP), --steps // num_envs vector
      steps, stepped on both cores (parallel=True, the default) and on one (parallel=False);
  (c) the anchor's omniwheel_gym.OmniWheelEnv, one env, built by its make_env(seed) as the SB3 anchor does;
  (d) the anchor env in gymnasium.vector.SyncVectorEnv (NEXT_STEP autoreset), the way a numpy
      user vectorises an env whose step is not batched (SB3 users get DummyVecEnv, see sb3_rollout.py);
  (e) extra: gymnasium.make("omninav/OmniWheel-v0") (the registry's wrappers around (a)).
Reported: the median over `--runs` of µs per step (per vector step and per env-step for (b), (d)),
steps/s, and speedup = numpy µs / omninav µs. Final line: `RESULT step_rate ...`.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

# The anchors sit beside the checkout: <repo>/../shared/anchors.
ANCHORS = Path(__file__).resolve().parents[3].parent / "shared" / "anchors"


def single(make, steps: int, seed: int) -> float:
    """Seconds for `steps` env.step calls on one env, resets included."""
    env = make()
    env.reset(seed=seed)
    acts = np.random.default_rng(seed).uniform(-1, 1, size=(steps, 3)).astype(np.float32)
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(acts[i])
        if term or trunc:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return dt


def vector(make_vec, n: int, steps: int, seed: int) -> float:
    """Seconds for steps // n vector steps (autoreset inside the vector env)."""
    venv = make_vec()
    venv.reset(seed=seed)
    acts = np.random.default_rng(seed).uniform(-1, 1, size=(steps // n, n, 3)).astype(np.float32)
    t0 = time.perf_counter()
    for a in acts:
        venv.step(a)
    dt = time.perf_counter() - t0
    venv.close()
    return dt


def median_us(fn, runs: int, per: int) -> float:
    return statistics.median(fn(r) for r in range(runs)) / per * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="configs/env/train.ron")
    ap.add_argument("--anchors", default=str(ANCHORS))
    ap.add_argument("--steps", type=int, default=30_000, help="env-steps per run (all variants)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--num-envs", type=int, default=20)
    ap.add_argument("--only", choices=["all", "omninav", "numpy"], default="all")
    a = ap.parse_args()
    sys.path.insert(0, a.anchors)
    n, steps = a.num_envs, a.steps - a.steps % a.num_envs
    rows = {}  # name -> (us per call, calls per env-step divisor)

    if a.only in ("all", "numpy"):
        from omniwheel_gym import make_env
        rows["numpy OmniWheelEnv (anchor), 1 env"] = (
            median_us(lambda r: single(make_env(r), steps, r), a.runs, steps), 1)
        rows[f"numpy anchor in gymnasium SyncVectorEnv, {n} envs"] = (median_us(
            lambda r: vector(lambda: gym.vector.SyncVectorEnv([make_env(r * n + i) for i in range(n)]),
                             n, steps, r), a.runs, steps // n), n)

    if a.only in ("all", "omninav"):
        import omninav
        cfg = a.config
        e = omninav.OmniWheelEnv(config=cfg)
        obs, _ = e.reset(seed=0)
        print(f"omninav {getattr(omninav, '__version__', '?')}: obs {obs.dtype}{obs.shape}, "
              f"spaces {e.observation_space} {e.action_space}")
        rows["omninav.OmniWheelEnv, 1 env"] = (
            median_us(lambda r: single(lambda: omninav.OmniWheelEnv(config=cfg), steps, r), a.runs, steps), 1)
        for par in (True, False):
            rows[f"omninav.VecOmniWheel, {n} envs, parallel={par}"] = (median_us(
                lambda r: vector(lambda: omninav.VecOmniWheel(config=cfg, num_envs=n, parallel=par),
                                 n, steps, r),
                a.runs, steps // n), n)
        try:
            rows["gymnasium.make('omninav/OmniWheel-v0'), 1 env"] = (median_us(
                lambda r: single(lambda: gym.make("omninav/OmniWheel-v0", config=cfg), steps, r),
                a.runs, steps), 1)
        except Exception as ex:  # registration not there yet: report, do not fail the bench
            print(f"gymnasium.make('omninav/OmniWheel-v0') skipped: {type(ex).__name__}: {ex}")

    print(f"\nnumpy {np.__version__}, gymnasium {gym.__version__}, python {sys.version.split()[0]}; "
          f"{a.runs} runs x {steps} env-steps, median\n")
    print("| env | µs / call | µs / env-step | env-steps/s |")
    print("|---|---:|---:|---:|")
    for name, (us, k) in rows.items():
        print(f"| {name} | {us:.2f} | {us / k:.3f} | {k / us * 1e6:,.0f} |")

    def get(prefix):
        hit = [us / k for name, (us, k) in rows.items() if name.startswith(prefix)]
        return hit[0] if hit else None

    res = {"omninav_single_us": get("omninav.OmniWheelEnv"), "omninav_vec_us_per_env_step": get("omninav.Vec"),
           "omninav_gym_make_us": get("gymnasium.make"), "numpy_single_us": get("numpy OmniWheelEnv"),
           "numpy_syncvec_us_per_env_step": get("numpy anchor in")}
    if res["omninav_single_us"] and res["numpy_single_us"]:
        res["speedup_single"] = res["numpy_single_us"] / res["omninav_single_us"]
    if res["omninav_vec_us_per_env_step"] and res["numpy_syncvec_us_per_env_step"]:
        res["speedup_vec"] = res["numpy_syncvec_us_per_env_step"] / res["omninav_vec_us_per_env_step"]
    if res.get("speedup_single"):
        print(f"\nspeedup (numpy µs / omninav µs): single {res['speedup_single']:.1f}x"
              + (f", vector {res['speedup_vec']:.1f}x" if res.get("speedup_vec") else ""))
    kv = " ".join(f"{k}={v:.3f}" for k, v in res.items() if v is not None)
    print(f"RESULT step_rate {kv} num_envs={n} runs={a.runs} steps={steps}")


if __name__ == "__main__":
    main()

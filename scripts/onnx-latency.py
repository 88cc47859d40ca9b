#!/usr/bin/env python3
"""onnxruntime's time per policy step at batch 1, on a trace's observations.

    cargo xtask export --checkpoint docs/results/paper/policies/ppo-gru-seed0 \
        --out /tmp/policy.onnx --trace /tmp/trace.json
    python3 scripts/onnx-latency.py /tmp/policy.onnx /tmp/trace.json

Prints the median and the 5th/95th percentiles over repeated passes (one thread, as
the Rust figures in docs/DEPLOYING.md are taken), after a warm-up pass.
"""

import json
import sys
import time

import numpy as np
import onnxruntime as ort


def main(model: str, trace_path: str, passes: int = 5) -> None:
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    session = ort.InferenceSession(model, options, providers=["CPUExecutionProvider"])
    contract = json.loads(session.get_modelmeta().custom_metadata_map["omninav.contract"])
    trace = json.load(open(trace_path))
    obs = [np.asarray(o, np.float32).reshape(1, -1) for e in trace["episodes"] for o in e["obs"]]
    names = [o.name for o in session.get_outputs()]
    times = []
    for p in range(passes + 1):
        state = {s["input"]: np.zeros((1, s["size"]), np.float32) for s in contract["state"]}
        for x in obs:
            t0 = time.perf_counter()
            out = dict(zip(names, session.run(None, {"obs": x, **state})))
            dt = time.perf_counter() - t0
            for s in contract["state"]:
                state[s["input"]] = out[s["output"]]
            if p > 0:
                times.append(dt)
    us = np.array(times) * 1e6
    print(
        f"{contract['label']} ({contract['kind']}): onnxruntime {ort.__version__}, "
        f"{len(us)} steps at batch 1, median {np.median(us):.1f} µs "
        f"(5%: {np.percentile(us, 5):.1f}, 95%: {np.percentile(us, 95):.1f})"
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

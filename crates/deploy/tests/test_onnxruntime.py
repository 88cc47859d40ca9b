"""An exported policy in onnxruntime against omninav's own evaluation (issue 30).

The model and the engine's trace come from `cargo xtask export`:

    cargo xtask export --checkpoint docs/results/paper/policies/ppo-gru-seed0 \\
        --out /tmp/policy.onnx --trace /tmp/trace.json
    OMNINAV_ONNX=/tmp/policy.onnx OMNINAV_TRACE=/tmp/trace.json \\
        python -m pytest crates/deploy/tests/test_onnxruntime.py

The trace holds every observation the engine's policy saw on Table 6's harness episodes
and the action mean it answered. The closed-loop test also needs omninav's Python
package (`maturin develop` in crates/python); it is skipped without it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest

REPO = Path(__file__).resolve().parents[3]
TOLERANCE = 1e-5


def paths():
    model, trace = os.environ.get("OMNINAV_ONNX"), os.environ.get("OMNINAV_TRACE")
    if not model or not trace:
        pytest.skip("set OMNINAV_ONNX and OMNINAV_TRACE (cargo xtask export ... --trace)")
    return model, trace


class Policy:
    """The exported policy in onnxruntime, its recurrent state carried between steps."""

    def __init__(self, path: str):
        self.session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        meta = self.session.get_modelmeta().custom_metadata_map
        self.contract = json.loads(meta["omninav.contract"])
        self.outputs = [o.name for o in self.session.get_outputs()]
        self.reset()

    def reset(self):
        self.state = {
            s["input"]: np.zeros((1, s["size"]), np.float32) for s in self.contract["state"]
        }

    def step(self, obs) -> dict:
        feeds = {"obs": np.asarray(obs, np.float32).reshape(1, -1), **self.state}
        out = dict(zip(self.outputs, self.session.run(None, feeds)))
        for s in self.contract["state"]:
            self.state[s["input"]] = out[s["output"]]
        return out


def test_the_contract_describes_the_graph():
    model, _ = paths()
    policy = Policy(model)
    c = policy.contract
    inputs = {i.name: i.shape for i in policy.session.get_inputs()}
    assert inputs["obs"][1] == c["obs_dim"]
    for s in c["state"]:
        assert inputs[s["input"]][1] == s["size"]
    assert policy.outputs[:4] == ["actions", "twist", "log_std", "value"]
    fields = c["observation"]
    assert sum(f["len"] for f in fields) == c["obs_dim"]
    assert c["dt_s"] > 0 and c["action"]["linear_limit_mps"] > 0


def test_actions_match_the_engine_over_the_trace():
    model, trace_path = paths()
    policy = Policy(model)
    trace = json.loads(Path(trace_path).read_text())
    worst, steps = 0.0, 0
    for episode in trace["episodes"]:
        policy.reset()
        for obs, want in zip(episode["obs"], episode["actions"]):
            got = policy.step(obs)["actions"][0]
            worst = max(worst, float(np.abs(got - np.asarray(want, np.float32)).max()))
            steps += 1
    assert steps >= 1000
    assert worst <= TOLERANCE, f"largest action difference {worst:.2e}"


def test_twist_is_the_clipped_action_scaled_to_the_limits():
    model, trace_path = paths()
    policy = Policy(model)
    obs = json.loads(Path(trace_path).read_text())["episodes"][0]["obs"][0]
    out = policy.step(obs)
    a = policy.contract["action"]
    limits = np.array([a["linear_limit_mps"], a["linear_limit_mps"], a["angular_limit_radps"]])
    np.testing.assert_allclose(
        out["twist"][0], np.clip(out["actions"][0], -1, 1) * limits, rtol=1e-6
    )


def test_the_policy_drives_omninavs_python_env_to_the_same_outcomes():
    omninav = pytest.importorskip("omninav")
    model, trace_path = paths()
    policy = Policy(model)
    trace = json.loads(Path(trace_path).read_text())
    env = omninav.OmniWheelEnv(str(REPO / trace["env"]))
    a = policy.contract["action"]
    lin, ang = np.float32(a["linear_limit_mps"]), np.float32(a["angular_limit_radps"])
    scale = np.array([lin, lin, ang], np.float32)
    for episode in trace["episodes"]:
        obs, _ = env.reset(seed=episode["seed"])
        policy.reset()
        steps, drift = 0, 0.0
        done = False
        while not done:
            if steps < len(episode["obs"]):
                drift = max(drift, float(np.abs(obs - np.asarray(episode["obs"][steps])).max()))
            mean = policy.step(obs)["actions"][0]
            # The harness's round trip: a twist in SI units, divided by the limits again.
            twist = np.clip(mean, -1, 1).astype(np.float32) * scale
            obs, _, terminated, truncated, _ = env.step(twist / scale)
            steps += 1
            done = terminated or truncated
        record = episode["record"]
        assert steps == record["steps"], f"seed {episode['seed']}"
        # Rounding apart, the trajectories are the engine's: observations within 1e-3.
        assert drift < 1e-3, f"seed {episode['seed']}: observations drift by {drift}"

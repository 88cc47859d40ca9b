"""The omninav Python package: Gymnasium's checks, seeding, equality with the Rust
environment, vector autoreset, rendering and bad inputs.

Run from the repository root after `maturin develop` (or `pip install ./crates/python`):
    python -m pytest crates/python/tests
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import omninav

REPO = Path(__file__).resolve().parents[3]
REFERENCE = Path(__file__).parent / "data" / "reference_trajectories.json"
TRAIN = "configs/env/train.ron"


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info["attraction"]))
        if terminated or truncated:
            break
    return out


def random_actions(n, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, (n, 3)).astype(np.float32)


# --- Gymnasium's own checks -------------------------------------------------------------


# The velocity terms are unbounded (slip noise); Gymnasium warns about any infinite bound.
pytestmark = pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum)")


def test_gymnasium_check_env_passes():
    check_env(omninav.OmniWheelEnv(TRAIN), skip_render_check=True)
    # Made through the registry, so that the checker can also try the other render modes.
    check_env(gym.make("omninav/OmniWheel-v0", config=TRAIN, render_mode="rgb_array").unwrapped)


def test_registered_and_made_by_gymnasium():
    env = gym.make("omninav/OmniWheel-v0", config=TRAIN)
    obs, info = env.reset(seed=1)
    assert obs.shape == env.observation_space.shape == (41,)
    assert obs.dtype == np.float32
    assert set(omninav.REWARD_TERMS) <= set(info)
    check_env(env.unwrapped, skip_render_check=True)
    venv = gym.make_vec("omninav/OmniWheel-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(venv.unwrapped, omninav.VecOmniWheel)
    assert venv.reset(seed=0)[0].shape == (3, 41)


# --- equality with the Rust environment ---------------------------------------------------


@pytest.mark.parametrize("index", [0, 1])
def test_the_same_trajectory_as_the_rust_environment(index):
    # Written by tests/python_reference.rs, which fails whenever the file is not what the
    # Rust environment gives now: equality here is equality with the Rust side.
    ref = json.loads(REFERENCE.read_text())[index]
    env = omninav.OmniWheelEnv(str(REPO / ref["config"]), **ref["overrides"])
    obs, _ = env.reset(seed=ref["seed"])
    np.testing.assert_array_equal(obs, np.array(ref["reset_obs"], np.float32))
    for k, step in enumerate(ref["steps"]):
        obs, reward, terminated, truncated, info = env.step(np.array(step["action"], np.float32))
        np.testing.assert_array_equal(obs, np.array(step["obs"], np.float32), err_msg=f"step {k}")
        assert reward == step["reward"], k
        assert (terminated, truncated) == (step["terminated"], step["truncated"]), k
        terms = [info[name] for name in omninav.REWARD_TERMS]
        assert terms == step["terms"], k
    assert len(ref["steps"]) > 50


def test_bundled_configs_equal_the_files():
    # A path that does not exist is looked up among the configs bundled into the module.
    from_file = omninav.OmniWheelEnv(str(REPO / TRAIN))
    bundled = omninav.OmniWheelEnv("table6")
    assert "env/train.ron" in omninav.bundled_configs()
    assert bundled.config != from_file.config
    assert omninav.OmniWheelEnv("env/train.ron").config == from_file.config


# --- seeding ------------------------------------------------------------------------------


def test_same_seed_same_trajectory_and_other_seeds_differ():
    actions = random_actions(200)
    a = rollout(omninav.OmniWheelEnv(TRAIN), 5, actions)
    b = rollout(omninav.OmniWheelEnv(TRAIN), 5, actions)
    c = rollout(omninav.OmniWheelEnv(TRAIN), 6, actions)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:]):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:] == y[1:]
    assert not np.array_equal(a[0], c[0])


def test_unseeded_resets_continue_a_reproducible_stream():
    def names(env):
        env.reset(seed=11)
        out = []
        for _ in range(3):
            env.reset()
            out.append(env.scenario_name)
        return out

    first = names(omninav.OmniWheelEnv(TRAIN))
    assert first == names(omninav.OmniWheelEnv(TRAIN))
    assert len(set(first)) == 3


def test_overrides_change_the_config():
    env = omninav.OmniWheelEnv(TRAIN, episode={"max_steps": 7}, reward={"w_dist": 2.5})
    assert env.config["episode"]["max_steps"] == 7
    assert env.config["reward"]["w_dist"] == 2.5
    env.reset(seed=0)
    for _ in range(7):
        *_, terminated, truncated, _ = env.step(np.zeros(3, np.float32))
    assert truncated and not terminated


# --- the vector environment ---------------------------------------------------------------


def test_vector_matches_single_envs_with_next_step_autoreset():
    n, steps, seed = 3, 25, 40
    venv = omninav.VecOmniWheel(TRAIN, num_envs=n, episode={"max_steps": 10})
    singles = [omninav.OmniWheelEnv(TRAIN, episode={"max_steps": 10}) for _ in range(n)]
    obs, infos = venv.reset(seed=seed)
    assert obs.shape == (n, 41) and obs.dtype == np.float32
    assert infos["_terms"].all() and infos["terms"].shape == (n, 8)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=seed + i)[0])
    actions = random_actions(steps * n, seed=1).reshape(steps, n, 3)
    ended = [False] * n
    saw_autoreset = False
    for t in range(steps):
        obs, rewards, terminated, truncated, infos = venv.step(actions[t])
        for i, env in enumerate(singles):
            if ended[i]:
                # Next-step autoreset: this call reset the env; its action was ignored.
                o, _ = env.reset()
                assert rewards[i] == 0.0 and not terminated[i] and not truncated[i]
                assert infos["step"][i] == 0
                saw_autoreset = True
                ended[i] = False
            else:
                o, r, te, tr, _ = env.step(actions[t][i])
                assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr)
                ended[i] = te or tr
            np.testing.assert_array_equal(obs[i], o)
    assert saw_autoreset


def test_vector_parallel_equals_serial():
    actions = random_actions(60 * 4, seed=2).reshape(60, 4, 3)
    runs = []
    for parallel in (False, True):
        venv = omninav.VecOmniWheel(TRAIN, num_envs=4, parallel=parallel)
        obs, _ = venv.reset(seed=3)
        trace = [obs]
        for a in actions:
            trace.extend(venv.step(a)[:4])
        runs.append(trace)
    for x, y in zip(*runs):
        np.testing.assert_array_equal(x, y)


# --- rendering ----------------------------------------------------------------------------


def test_render_is_an_rgb_array_of_the_map():
    env = omninav.OmniWheelEnv(TRAIN, render_mode="rgb_array", render_size=(320, 200))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (200, 320, 3) and frame.dtype == np.uint8
    assert frame.min() < 100 and frame.max() == 255
    env.step(np.array([1.0, 0.0, 0.0], np.float32))
    assert not np.array_equal(frame, env.render())
    assert omninav.OmniWheelEnv(TRAIN).render() is None


# --- bad input raises, with the Rust side's message --------------------------------------


def test_bad_actions_raise_value_errors():
    env = omninav.OmniWheelEnv(TRAIN)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action has 2 components, expected 3"):
        env.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([0.0, np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="1-D sequence of 3 numbers"):
        env.step("forward")
    with pytest.raises(ValueError, match="1-D sequence of 3 numbers"):
        env.step(np.zeros((1, 3), np.float32))
    # A refused action leaves the episode as it was.
    env.step([1.0, 0.0, 0.0])
    venv = omninav.VecOmniWheel(TRAIN, num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected \[2, 3\]"):
        venv.step(np.zeros((3, 3), np.float32))
    with pytest.raises(ValueError, match="not finite"):
        venv.step(np.full((2, 3), np.inf))


def test_stepping_a_finished_episode_raises():
    env = omninav.OmniWheelEnv(TRAIN, episode={"max_steps": 1})
    env.reset(seed=0)
    env.step([0.0, 0.0, 0.0])
    with pytest.raises(RuntimeError, match="call reset first"):
        env.step([0.0, 0.0, 0.0])


def test_bad_configs_raise_config_errors_naming_file_line_and_field(tmp_path):
    with pytest.raises(omninav.ConfigError, match="no such file, and not a bundled config"):
        omninav.OmniWheelEnv("configs/env/no-such.ron")
    with pytest.raises(omninav.ConfigError, match="field `reward.w_sooft`"):
        omninav.OmniWheelEnv(TRAIN, reward={"w_sooft": 1.0})
    with pytest.raises(omninav.ConfigError, match="field `episode.max_steps`"):
        omninav.OmniWheelEnv(TRAIN, episode={"max_steps": "many"})
    with pytest.raises(omninav.ConfigError, match="d_ref"):
        omninav.OmniWheelEnv(TRAIN, reward={"d_ref": -1.0})
    assert issubclass(omninav.ConfigError, ValueError)
    # A malformed file: the loader's own message, with file, line and field.
    env_dir = tmp_path / "env"
    env_dir.mkdir()
    text = (REPO / TRAIN).read_text()
    bad = env_dir / "bad.ron"
    bad.write_text(text.replace('"../', f'"{REPO}/configs/').replace("max_steps", "max_stepz"))
    with pytest.raises(omninav.ConfigError, match=r"bad\.ron:\d+:\d+: .*max_stepz"):
        omninav.OmniWheelEnv(str(bad))
    with pytest.raises(ValueError, match="render_mode"):
        omninav.OmniWheelEnv(TRAIN, render_mode="human")
    with pytest.raises(ValueError, match="reset options"):
        omninav.OmniWheelEnv(TRAIN).reset(options={"level": 3})

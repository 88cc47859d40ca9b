"""The OmniWheel environment (the paper's ``OmniWheel-v0``) for Gymnasium, stepped in Rust.

``OmniWheelEnv`` is a ``gymnasium.Env``; ``VecOmniWheel`` a ``gymnasium.vector.VectorEnv``
that steps all its environments in one Rust call with the GIL released. Both give the
same scenarios and numbers as the Rust environment for the same config and seed.

    import gymnasium, omninav
    env = gymnasium.make("omninav/OmniWheel-v0")            # configs/env/train.ron
    env = omninav.OmniWheelEnv("configs/env/table6.ron", episode={"max_steps": 600})

A config is a path to an environment file (``configs/env/*.ron``), or the name of one of
the copies bundled into the module (``"configs/env/train.ron"``, ``"env/table6.ron"``,
``"table6"``), found when the path does not exist. Keyword arguments override sections of
it: ``reward={"w_dist": 2.0}``, ``realism={"enabled": True, "mu": 0.3}``,
``episode={"mode": "Evaluation"}``; an unknown field or a wrong type raises
``ConfigError`` naming it.
"""

from __future__ import annotations

import importlib.metadata
import json
from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from ._core import REWARD_TERMS, ConfigError, bundled_configs

try:  # Gymnasium >= 1.1 names the autoreset modes; 1.0 has only next-step autoreset.
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - depends on the installed Gymnasium
    _NEXT_STEP = "NextStep"

__all__ = [
    "OmniWheelEnv",
    "VecOmniWheel",
    "ConfigError",
    "REWARD_TERMS",
    "bundled_configs",
    "DEFAULT_CONFIG",
    "__version__",
]

DEFAULT_CONFIG = "configs/env/train.ron"

try:
    __version__ = importlib.metadata.version("omninav")
except importlib.metadata.PackageNotFoundError:  # pragma: no cover - run from a source tree
    __version__ = "unknown"


def _overrides(kwargs: dict) -> Optional[str]:
    return json.dumps(kwargs) if kwargs else None


def _spaces(obs_dim: int) -> tuple[spaces.Box, spaces.Box]:
    # Eq. 3, normalised: goal distance by the map diagonal (0..1), bearing by pi (-1..1),
    # LiDAR sectors by the range (0..1); the body velocity by the limits, but slip noise
    # can push the actual velocity past them, so its three terms are unbounded.
    low = np.zeros(obs_dim, np.float32)
    high = np.ones(obs_dim, np.float32)
    low[1] = -1.0
    low[-3:], high[-3:] = -np.inf, np.inf
    obs = spaces.Box(low, high, (obs_dim,), np.float32)
    act = spaces.Box(-1.0, 1.0, (3,), np.float32)
    return obs, act


def _check_options(options: Optional[dict]) -> None:
    if options:
        raise ValueError(f"reset options are not used by OmniWheel, got {sorted(options)}")


class OmniWheelEnv(gym.Env):
    """One OmniWheel environment.

    ``step`` returns ``(obs, reward, terminated, truncated, info)``; ``info`` holds every
    reward term (``omninav.REWARD_TERMS``), this step's events (``target_reached``,
    ``collision``), the counters (``step``, ``targets_reached``, ``target_index``,
    ``collisions``, ``contact_steps``), ``success`` (every target reached with no
    collision or contact; also as ``is_success``, which SB3 logs), ``clearance``, the
    true ``pose`` ``(x, y, theta)`` and ``episode_return``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: str = DEFAULT_CONFIG,
        render_mode: Optional[str] = None,
        render_size: tuple[int, int] = (480, 480),
        **overrides: Any,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._core = _core.Env(str(config), _overrides(overrides))
        self.observation_space, self.action_space = _spaces(self._core.observation_dim)
        self.render_mode = render_mode
        self.render_size = render_size
        self.config = json.loads(self._core.config_json())
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config["episode"]["dt"])}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """A seed re-seeds the environment's own stream (the Rust env's seeding: the same
        seed gives the same scenario); ``None`` continues it."""
        super().reset(seed=seed)
        _check_options(options)
        return self._core.reset(seed)

    def step(self, action):
        return self._core.step(action)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        width, height = self.render_size
        return self._core.render(width, height)

    @property
    def scenario_name(self) -> str:
        return self._core.scenario_name


class VecOmniWheel(VectorEnv):
    """``num_envs`` OmniWheel environments stepped together in Rust.

    Autoreset is Gymnasium's next-step mode: an environment whose episode ended in one
    ``step`` is reset in the next one, whose action for it is ignored and whose reward
    is 0. ``reset(seed=s)`` seeds environment ``i`` with ``s + i``. ``parallel`` steps
    the environments on Rust threads (the same numbers either way). Infos are arrays over
    the environments (``terms`` is ``[num_envs, 8]`` in ``REWARD_TERMS`` order), each
    with its ``_key`` mask.
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": _NEXT_STEP}

    def __init__(
        self,
        config: str = DEFAULT_CONFIG,
        num_envs: int = 1,
        render_mode: Optional[str] = None,
        render_size: tuple[int, int] = (480, 480),
        parallel: bool = True,
        **overrides: Any,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._core = _core.VecEnv(str(config), int(num_envs), _overrides(overrides), parallel)
        self.num_envs = int(num_envs)
        self.single_observation_space, self.single_action_space = _spaces(
            self._core.observation_dim
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.render_size = render_size

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[int]]] = None,
        options: Optional[dict] = None,
    ):
        _check_options(options)
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        return self._core.reset(seeds)

    def step(self, actions):
        return self._core.step(actions)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        width, height = self.render_size
        return tuple(self._core.render(i, width, height) for i in range(self.num_envs))


gym.register(
    id="omninav/OmniWheel-v0",
    entry_point="omninav:OmniWheelEnv",
    vector_entry_point="omninav:VecOmniWheel",
)

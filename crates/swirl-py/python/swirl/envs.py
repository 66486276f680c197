"""The built-in domains as Gymnasium environments, stepped in Rust.

>>> import swirl.envs
>>> env = swirl.envs.make("pp-po")
>>> obs, info = env.reset(seed=0)

Observations are float64 vectors in a Box whose bounds are the domain's
observation bounds; actions are Discrete. ``info["success"]`` tells whether
the task was completed (the domains' rewards are the paper's delayed 0/1
rewards). Domain parameters are keyword arguments (the keys of
``swirl env show``), e.g. ``make("pp-fo", noise=0)``.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without gymnasium
    raise ImportError("swirl.envs needs gymnasium: pip install gymnasium") from e

from . import _swirl

__all__ = ["SwirlEnv", "make", "names"]


def names() -> List[str]:
    """Every built-in domain name."""
    return list(_swirl.NativeEnv.names())


class SwirlEnv(gym.Env):
    """A built-in SWIRL domain as a Gymnasium environment (stepped in Rust)."""

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(self, name: str, render_mode: Optional[str] = None, **params: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (none is)")
        pairs = [(str(k), ("true" if v is True else "false" if v is False else str(v))) for k, v in params.items()]
        self._native = _swirl.NativeEnv(name, set=pairs or None)
        self.name = name
        lo, hi = self._native.obs_bounds
        self.observation_space = spaces.Box(low=lo, high=hi, dtype=np.float64)
        self.action_space = spaces.Discrete(self._native.n_actions)
        self.obs_names = self._native.obs_names
        self.max_steps = self._native.max_steps
        self.render_mode = None
        self._seeded = False

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> Tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            obs = self._native.reset(int(seed) % (1 << 64))
            self._seeded = True
        elif not self._seeded:
            # Unseeded first reset: a seed from Gymnasium's own entropy-seeded RNG.
            obs = self._native.reset(int(self.np_random.integers(0, 2**63)))
            self._seeded = True
        else:
            obs = self._native.reset(None)
        return obs, {"success": False}

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        a = int(action)
        if a < 0:
            raise ValueError(f"action {a} out of range: the domain has {self.action_space.n} actions")
        obs, reward, terminated, truncated, success = self._native.step(a)
        return obs, float(reward), bool(terminated), bool(truncated), {"success": bool(success)}

    def state(self) -> np.ndarray:
        """The full simulator state (PP-PO's observation hides the speed)."""
        return self._native.state()


def make(name: str, **params: Any) -> SwirlEnv:
    """The built-in domain ``name`` (see :func:`names`) as a Gymnasium environment."""
    return SwirlEnv(name, **params)

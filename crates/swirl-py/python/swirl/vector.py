"""``gym.make_vec("swirl/NAME-v0", num_envs=N)``: N copies of a built-in
domain stepped together in Rust, one call per vector step.

Observations come as one ``(N, d)`` float64 array; actions go in as one
integer array of length N. Autoreset is Gymnasium's default next-step mode:
the step after a copy's episode ended resets that copy (reward 0, neither
terminated nor truncated, its action ignored). ``reset(seed=s)`` seeds copy
``i`` with ``s + i``, as Gymnasium's ``SyncVectorEnv`` does; a list gives
each copy its own seed. ``info["is_success"]`` (and ``info["success"]``) is
a boolean array, with ``info["_is_success"]`` marking every copy.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

import gymnasium as gym
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _swirl
from .envs import RENDER_MODES, SwirlEnv, _param_pairs

__all__ = ["SwirlVectorEnv"]


def _count(x: Any, what: str) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
        raise TypeError(f"{what} must be an integer, got {type(x).__name__}")
    if x <= 0:
        raise ValueError(f"{what} must be positive, got {x}")
    return int(x)


class SwirlVectorEnv(VectorEnv):
    """``num_envs`` copies of a built-in domain, stepped in Rust."""

    metadata: Dict[str, Any] = {
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        name: str,
        num_envs: int = 1,
        max_episode_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
        **params: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode: the vector environment renders nothing, got {render_mode!r}")
        self.num_envs = _count(num_envs, "num_envs")
        limit = None if max_episode_steps is None else _count(max_episode_steps, "max_episode_steps")
        self._native = _swirl.NativeVecEnv(name, self.num_envs, set=_param_pairs(params) or None, limit=limit)
        one = _swirl.NativeEnv(name, set=_param_pairs(params) or None)
        lo, hi = one.obs_bounds
        self.name = name
        self.single_observation_space = spaces.Box(low=lo, high=hi, dtype=np.float64)
        self.single_action_space = spaces.Discrete(one.n_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._seeded = False
        # Every copy reports `is_success`: one read-only mask for every step.
        self._ones = np.ones(self.num_envs, dtype=bool)
        self._ones.flags.writeable = False

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[Optional[int]]]] = None,
        options: Optional[dict] = None,
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        n = self.num_envs
        if seed is None:
            if self._seeded:
                seeds: List[Optional[int]] = [None] * n
            else:
                # First unseeded reset: one entropy seed, spread as s + i.
                s = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> 1)
                seeds = [(s + i) % (1 << 64) for i in range(n)]
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            if seed < 0:
                raise ValueError(f"seed must be non-negative, got {seed}")
            seeds = [(int(seed) + i) % (1 << 64) for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: {len(seeds)} seeds for {n} environments")
            for i, s in enumerate(seeds):
                if s is not None and (isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0):
                    raise ValueError(f"seed[{i}] must be a non-negative integer or None, got {s!r}")
            seeds = [None if s is None else int(s) for s in seeds]
        self._seeded = True
        obs = self._native.reset(seeds)
        false = np.zeros(n, dtype=bool)
        ones = np.ones(n, dtype=bool)
        return obs, {"is_success": false, "_is_success": ones, "success": false.copy(), "_success": ones.copy()}

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        a = np.asarray(actions)
        if a.dtype.kind not in "iu" and a.dtype != bool:
            raise TypeError(f"actions must be integers, got an array of {a.dtype}")
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        obs, rew, term, trunc, succ = self._native.step(np.ascontiguousarray(a, dtype=np.int64))
        ones = self._ones
        # `success` is an alias: the same array as `is_success`.
        info = {"is_success": succ, "_is_success": ones, "success": succ, "_success": ones}
        return obs, rew, term, trunc, info

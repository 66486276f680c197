"""``Swirl``: learned rewards as a Gymnasium wrapper.

The wrapper appends the stage vector ``v`` (the sub-goals reached, in
order) to the observation and gives the learned reward, so that any RL
library can serve as SWIRL's Phase III:

* ``mode="replace"``: the reward is the current segment's local reward
  ``R_j(s', a)`` (the paper's Phase III; the true reward is not used);
* ``mode="shaping"``: the true reward plus the potential-based shaping
  term ``γΦ(s', v') − Φ(s, v)`` built from the local rewards, which leaves
  the task's optimal policies unchanged.

Both are computed in Rust by the same code as the Q-learner's. The true
reward stays available as ``info["true_reward"]``.

An episode recorder (Gymnasium's ``RecordEpisodeStatistics``,
Stable-Baselines3's ``Monitor``) records the rewards of the environment it
wraps: put it inside, ``Swirl(Monitor(env), rewards)``, to log the task's
return (its ``info["episode"]`` passes through); outside, it logs the
learning reward.

The wrapper pickles and deep-copies with its state (the stage reached and
the potential of the last observation).
"""
from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np

import gymnasium as gym
from gymnasium import spaces

from . import _swirl

__all__ = ["Swirl"]


class Swirl(gym.Wrapper):
    """Append the stage vector to the observation and give the learned reward."""

    def __init__(
        self,
        env: gym.Env,
        rewards: "_swirl.Rewards",
        mode: str = "shaping",
        *,
        discount: float = 0.9,
        shaping_scale: float = 0.5,
        shaping_temperature: float = 1.0,
        shaping_normalize: bool = True,
    ) -> None:
        if not isinstance(rewards, _swirl.Rewards):
            raise TypeError(
                f"rewards must be a swirl.Rewards (the output of learn_rewards or Rewards.load), got {type(rewards).__name__}"
            )
        super().__init__(env)
        obs_space = env.observation_space
        if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
            raise ValueError("Swirl needs a 1-D Box observation space")
        if not isinstance(env.action_space, spaces.Discrete):
            raise ValueError("Swirl needs a Discrete action space")
        if obs_space.shape[0] != rewards.dim:
            raise ValueError(
                f"the rewards are over {rewards.dim} features but the environment observes {obs_space.shape[0]}"
            )
        self._start = int(env.action_space.start)
        self._tracker = _swirl.StageTracker(
            rewards,
            mode,
            int(env.action_space.n),
            discount,
            shaping_scale,
            shaping_temperature,
            shaping_normalize,
        )
        self.rewards = rewards
        self.mode = mode
        k = len(rewards)
        dtype = obs_space.dtype
        self.observation_space = spaces.Box(
            low=np.concatenate([obs_space.low.astype(dtype), np.zeros(k, dtype=dtype)]),
            high=np.concatenate([obs_space.high.astype(dtype), np.ones(k, dtype=dtype)]),
            dtype=dtype,
        )

    def _augment(self, obs: np.ndarray, v: list) -> np.ndarray:
        dtype = self.observation_space.dtype
        return np.concatenate([np.asarray(obs, dtype=dtype), np.asarray(v, dtype=dtype)])

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> Tuple[np.ndarray, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        v = self._tracker.reset(np.asarray(obs, dtype=np.float64))
        info = dict(info)
        info["stage"] = 0
        return self._augment(obs, v), info

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        if not self.action_space.contains(action):
            raise (TypeError if isinstance(action, (float, np.floating)) else ValueError)(
                f"action must be an integer in [{self._start}, {self._start + self.action_space.n}), got {action!r}"
            )
        obs, reward, terminated, truncated, info = self.env.step(action)
        r, v = self._tracker.step(
            np.asarray(obs, dtype=np.float64), int(action) - self._start, float(reward), bool(terminated)
        )
        info = dict(info)
        info["true_reward"] = float(reward)
        info["stage"] = self._tracker.reached
        return self._augment(obs, v), float(r), terminated, truncated, info

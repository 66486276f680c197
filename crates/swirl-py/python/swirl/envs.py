"""The built-in domains as Gymnasium environments, stepped in Rust.

>>> import gymnasium as gym
>>> env = gym.make("swirl/pp-po-v0")
>>> obs, info = env.reset(seed=0)

Every domain is registered with Gymnasium as ``swirl/NAME-v0`` (with its
step limit as ``max_episode_steps`` and the ``"ansi"`` render mode);
``swirl.envs.make(name)`` gives the bare environment. Observations are
float64 vectors in a Box whose bounds are the domain's observation bounds;
actions are Discrete. ``info["is_success"]`` tells whether the task was
completed (``info["success"]`` is the same flag under its former name); the
domains' rewards are the paper's delayed 0/1 rewards. Domain parameters are
keyword arguments (the keys of ``swirl env show``), e.g.
``make("pp-fo", noise=0)``.

The environments pickle and deep-copy with their state: a copy made
mid-episode continues exactly as the original would.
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

__all__ = ["SwirlEnv", "make", "names", "register"]

#: The render modes of every built-in domain.
RENDER_MODES = ["ansi"]


def names() -> List[str]:
    """Every built-in domain name."""
    return list(_swirl.NativeEnv.names())


def _param_pairs(params: Dict[str, Any]) -> List[Tuple[str, str]]:
    return [(str(k), ("true" if v is True else "false" if v is False else str(v))) for k, v in params.items()]


def check_action(action: Any, space: "spaces.Discrete", what: str = "action") -> int:
    """``action`` as an index, accepted exactly when ``space.contains`` accepts it."""
    if not space.contains(action):
        if isinstance(action, (float, np.floating)) or (
            isinstance(action, np.ndarray) and not np.issubdtype(action.dtype, np.integer)
        ):
            raise TypeError(f"{what} must be an integer in [0, {space.n}), got {action!r}")
        raise ValueError(f"{what} must be an integer in [0, {space.n}), got {action!r}")
    return int(action) - int(space.start)


class SwirlEnv(gym.Env):
    """A built-in SWIRL domain as a Gymnasium environment (stepped in Rust)."""

    # render_fps is nominal: the domains have no wall-clock time step.
    metadata: Dict[str, Any] = {"render_modes": RENDER_MODES, "render_fps": 30}

    def __init__(self, name: str, render_mode: Optional[str] = None, **params: Any) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, got {render_mode!r}")
        self._native = _swirl.NativeEnv(name, set=_param_pairs(params) or None)
        self.name = name
        self.params = dict(params)
        lo, hi = self._native.obs_bounds
        self.observation_space = spaces.Box(low=lo, high=hi, dtype=np.float64)
        self.action_space = spaces.Discrete(self._native.n_actions)
        self.obs_names = self._native.obs_names
        self.max_steps = self._native.max_steps
        self.render_mode = render_mode
        self._seeded = False
        self._t = 0
        self._last = None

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
        self._t = 0
        self._last = (0.0, False, False, False)
        return obs, {"is_success": False, "success": False}

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        a = check_action(action, self.action_space)
        obs, reward, terminated, truncated, success = self._native.step(a)
        self._t += 1
        self._last = (float(reward), bool(terminated), bool(truncated), bool(success))
        return obs, float(reward), bool(terminated), bool(truncated), {"is_success": bool(success), "success": bool(success)}

    def render(self) -> Optional[str]:
        """``"ansi"``: one line with the step, the full state by component
        name, and the last step's reward and flags."""
        if self.render_mode is None:
            return None
        state = self._native.state()
        comps = ", ".join(f"{n}={v:.4g}" for n, v in zip(self._native.state_names, state))
        line = f"{self.name} t={self._t}: {comps}"
        if self._last is not None:
            r, term, trunc, succ = self._last
            line += f" | reward={r:g} terminated={term} truncated={trunc} success={succ}"
        return line + "\n"

    def state(self) -> np.ndarray:
        """The full simulator state (PP-PO's observation hides the speed)."""
        return self._native.state()


def make(name: str, **params: Any) -> SwirlEnv:
    """The built-in domain ``name`` (see :func:`names`) as a Gymnasium environment."""
    return SwirlEnv(name, **params)


def register() -> None:
    """Register every domain with Gymnasium as ``swirl/NAME-v0`` (idempotent).

    Runs on ``import swirl``; ``gym.make("swirl:swirl/NAME-v0")`` imports the
    package itself, and the installed ``swirl_gym.pth`` hook runs it when
    Gymnasium is imported, so that ``gym.make("swirl/NAME-v0")`` needs no
    import of ``swirl`` first.
    """
    from gymnasium.envs.registration import registry

    for name in names():
        env_id = f"swirl/{name}-v0"
        if env_id in registry:
            continue
        gym.register(
            id=env_id,
            entry_point="swirl.envs:SwirlEnv",
            vector_entry_point="swirl.vector:SwirlVectorEnv",
            kwargs={"name": name},
            max_episode_steps=_swirl.NativeEnv(name).max_steps,
        )


register()

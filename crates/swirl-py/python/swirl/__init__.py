"""SWIRL: Sequential Windowed Inverse Reinforcement Learning, at native speed.

The three phases of SWIRL over numpy arrays, with the parameter names of
the Rust crates (see ``docs/PYTHON.md``):

* :func:`segment` -- Phase I, demonstrations -> ordered sub-goal regions;
* :func:`learn_rewards` -- Phase II, one local reward per segment;
* :func:`train` -- Phase III, a policy on a built-in domain (stepped in
  Rust) or on any Gymnasium environment with a Box observation space and a
  Discrete action space (stepped through Python).

``swirl.envs.make(name)`` gives every built-in domain as a Gymnasium
environment and ``swirl.wrappers.Swirl`` turns learned rewards into a
Gymnasium wrapper, so that any RL library can serve as Phase III.

Bad input raises a one-line :class:`ValueError` carrying the Rust message.
"""
from __future__ import annotations

import json as _json
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as _np

from . import _swirl
from ._swirl import Curve, Policy, Region, Rewards, Segmentation, __version__

__all__ = [
    "segment",
    "learn_rewards",
    "train",
    "demonstrate",
    "read_demos",
    "domains",
    "segment_params",
    "Segmentation",
    "Region",
    "Rewards",
    "Policy",
    "Curve",
    "__version__",
]


def _json_default(x: Any) -> Any:
    if isinstance(x, _np.generic):
        return x.item()
    if isinstance(x, _np.ndarray):
        return x.tolist()
    raise TypeError(f"parameter value {x!r} is not a number, string, bool, list or dict")


def _params_json(params: Optional[Mapping[str, Any]]) -> Optional[str]:
    if not params:
        return None
    try:
        return _json.dumps(dict(params), default=_json_default)
    except TypeError as e:
        raise ValueError(str(e)) from None


_U64 = (1 << 64) - 1


def _uint(name: str, value: Any, lo: int = 0, hi: int = _U64) -> int:
    """An integer argument range-checked before any conversion: TypeError for
    a non-integer, ValueError naming the argument outside ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, (int, _np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    v = int(value)
    if v < lo:
        raise ValueError(f"{name} must be {'positive' if lo == 1 else f'at least {lo}'}, got {v}")
    if v > hi:
        raise ValueError(f"{name} must be at most {hi}, got {v}")
    return v


def _opt_uint(name: str, value: Any, lo: int = 0, hi: int = _U64) -> Optional[int]:
    return None if value is None else _uint(name, value, lo, hi)


def _as_demos(demos: Any, what: str = "demos") -> List[_np.ndarray]:
    """Demonstrations as a list of float64 arrays (rank is checked in Rust)."""
    if isinstance(demos, _np.ndarray):
        raise ValueError(
            f"{what} must be a list of arrays (one steps x features array per demonstration), "
            f"got a single {demos.ndim}-D array"
        )
    try:
        items = list(demos)
    except TypeError:
        raise ValueError(f"{what} must be a list of arrays, got {type(demos).__name__}") from None
    out = []
    for i, d in enumerate(items):
        if isinstance(d, (_np.ndarray, _np.generic)) and _np.iscomplexobj(d):
            raise TypeError(f"{what}[{i}]: complex values are not accepted (the states are real)")
        try:
            a = _np.asarray(d, dtype=_np.float64)
        except (ValueError, TypeError) as e:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise ValueError(
                f"{what}[{i}]: not a numeric steps x features array (ragged rows or "
                f"non-numbers): {msg}"
            ) from None
        out.append(_np.ascontiguousarray(a))
    return out


def _as_actions(actions: Any, n: int) -> Optional[List[Optional[List[int]]]]:
    if actions is None:
        return None
    items = list(actions)
    if len(items) != n:
        raise ValueError(f"{len(items)} action arrays for {n} demonstrations")
    out: List[Optional[List[int]]] = []
    for i, a in enumerate(items):
        if a is None:
            out.append(None)
            continue
        arr = _np.asarray(a)
        if arr.ndim != 1:
            raise ValueError(f"actions[{i}]: expected a 1-D array of action indices")
        if arr.size and (not _np.issubdtype(arr.dtype, _np.integer) or arr.min() < 0):
            if not _np.issubdtype(arr.dtype, _np.integer) and _np.all(arr == _np.round(arr)) and arr.min() >= 0:
                arr = arr.astype(_np.int64)
            else:
                raise ValueError(f"actions[{i}]: actions must be non-negative integers")
        out.append([int(x) for x in arr])
    return out


def _set_pairs(set: Optional[Mapping[str, Any]]) -> Optional[List[Tuple[str, str]]]:
    if not set:
        return None
    out = []
    for k, v in set.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        out.append((str(k), str(v)))
    return out


def segment(
    demos: Sequence[Any],
    *,
    columns: Optional[Sequence[str]] = None,
    sources: Optional[Sequence[str]] = None,
    plain: bool = False,
    preset: Optional[str] = None,
    **params: Any,
) -> Segmentation:
    """Phase I: the ordered sub-goal regions of demonstrations.

    ``demos`` is a list of ``(steps, features)`` arrays. Keyword parameters
    are the fields of the Rust ``SegmentParams`` (``window``, ``anchor``,
    ``representation``, ``kernel``, ``gamma``, ``prune``, ``truncation``,
    ``concentration``, ``merge``, ``region_probability``, ``seed``, ...),
    starting from the default pipeline, the paper's plain one
    (``plain=True``) or an experiment's settings (``preset="gridworld"``).
    ``columns`` names the features (default ``x0, x1, ..``) and ``sources``
    the demonstrations (default ``demos[i]``); both are recorded in the
    segmentation, as ``swirl segment`` records the CSV header and file names.
    """
    if plain and preset is not None:
        raise ValueError("plain and preset exclude each other")
    base = "plain" if plain else preset
    return _swirl.segment(
        _as_demos(demos),
        columns=list(columns) if columns is not None else None,
        sources=list(sources) if sources is not None else None,
        params_json=_params_json(params),
        base=base,
    )


def segment_params(*, plain: bool = False, preset: Optional[str] = None, **params: Any) -> Dict[str, Any]:
    """The Phase I parameters ``segment`` would use, as a dict (validated)."""
    base = "plain" if plain else preset
    return _json.loads(_swirl.segment_params_json(_params_json(params), base))


def learn_rewards(
    demos: Sequence[Any],
    segmentation: Segmentation,
    model: Optional[str] = None,
    *,
    set: Optional[Mapping[str, Any]] = None,
    preset: Optional[str] = None,
    seed: Optional[int] = None,
    columns: Optional[Sequence[str]] = None,
    sources: Optional[Sequence[str]] = None,
    **params: Any,
) -> Rewards:
    """Phase II: one local reward per segment.

    Without ``model`` the model-free quadratic reward is learned (keyword
    parameters: the fields of ``QuadraticParams``); with ``model=`` a
    built-in domain name (``"gridworld"``, ``"pp-fo"``, ...) MaxEnt-IRL runs
    per segment on that domain's dynamics (keyword parameters: the fields
    of ``MaxEntParams``; ``set`` overrides domain parameters, ``seed`` seeds
    the discretization's sample points). The demonstrations must be the ones
    the segmentation was computed on, in the same order.
    """
    return _swirl.learn_rewards(
        _as_demos(demos),
        segmentation,
        model=model,
        set=_set_pairs(set),
        params_json=_params_json(params),
        preset=preset,
        seed=seed,
        columns=list(columns) if columns is not None else None,
        sources=list(sources) if sources is not None else None,
    )


def train(
    env: Any,
    rewards: Optional[Rewards] = None,
    method: str = "swirl",
    *,
    steps: int,
    seed: int = 0,
    eval_every: Optional[int] = None,
    eval_episodes: int = 10,
    demos: Optional[Sequence[Any]] = None,
    actions: Optional[Sequence[Any]] = None,
    columns: Optional[Sequence[str]] = None,
    sources: Optional[Sequence[str]] = None,
    set: Optional[Mapping[str, Any]] = None,
    preset: Optional[str] = None,
    reward_learner: Optional[str] = None,
    obs_bounds: Optional[Sequence[Tuple[float, float]]] = None,
    max_steps: Optional[int] = None,
    success: Any = None,
    **params: Any,
) -> Tuple[Policy, Curve]:
    """Phase III: learn a policy and its learning curve on the true reward.

    ``env`` is a built-in domain name (``"gridworld"``, ``"pp-po"``,
    ``"acrobot"``, ...; stepped in Rust, ``set`` overrides its parameters)
    or a Gymnasium environment with a 1-D Box observation space and a
    Discrete action space (stepped through Python; its bounds shape the RBF
    features, override them with ``obs_bounds``; its step limit is
    ``env.spec.max_episode_steps`` unless ``max_steps`` is given; an
    evaluation copy is made with ``copy.deepcopy``). Success on such an
    environment is ``info["is_success"]``; an environment that does not
    report it needs ``success=``: another info key, or a callable
    ``success(obs, reward, terminated, truncated, info) -> bool``. A
    built-in domain made with ``swirl.envs.make`` or ``gym.make("swirl/..")``
    (bare, or under Gymnasium's own TimeLimit at its step limit) is stepped
    in Rust, as its name would be.

    ``method``: ``"swirl"`` (Q-learning on the augmented state with the
    learned ``rewards``, or, without them, Phases I and II first on
    ``demos``), ``"q"`` (plain Q-learning on the true reward) or ``"svm"``
    (the supervised baseline fitted to ``demos`` and their ``actions``).
    Keyword parameters are the fields of ``QParams`` (or ``SvmParams``),
    starting from ``preset`` (default: the experiment named like the
    domain, else the paper's settings). Same seed, same bytes as
    ``swirl train``.
    """
    if isinstance(env, str):
        env_arg: Any = env
        if success is not None:
            raise ValueError("success applies to Gymnasium environments only (a built-in domain reports its own)")
    else:
        native = _native_domain(env)
        if native is not None:
            if set:
                raise ValueError("set applies to domain names only (the environment's parameters are its own)")
            env_arg, set = native
            if success is not None:
                raise ValueError("success applies to Gymnasium environments only (a built-in domain reports its own)")
        else:
            env_arg = env
            _check_gym_env(env)
            if success is not None and not (isinstance(success, str) or callable(success)):
                raise TypeError(f"success must be an info key (str) or a callable, got {type(success).__name__}")
    d = None
    acts = None
    if demos is not None:
        d = _as_demos(demos)
        acts = _as_actions(actions, len(d))
    elif actions is not None:
        raise ValueError("actions given without demos")
    steps = _uint("steps", steps, 1)
    seed = _uint("seed", seed)
    eval_every = _opt_uint("eval_every", eval_every, 1)
    eval_episodes = _uint("eval_episodes", eval_episodes, 1, (1 << 32) - 1)
    max_steps = _opt_uint("max_steps", max_steps, 1, (1 << 32) - 1)
    return _swirl.train(
        env_arg,
        method,
        steps,
        seed,
        eval_every=eval_every,
        eval_episodes=eval_episodes,
        set=_set_pairs(set),
        params_json=_params_json(params),
        preset=preset,
        reward_learner=reward_learner,
        rewards=rewards,
        demos=d,
        actions=acts,
        columns=list(columns) if columns is not None else None,
        sources=list(sources) if sources is not None else None,
        obs_bounds=[(float(a), float(b)) for a, b in obs_bounds] if obs_bounds is not None else None,
        max_steps=max_steps,
        success=success,
    )


def _native_domain(env: Any) -> Optional[Tuple[str, Dict[str, Any]]]:
    """``(name, params)`` of a built-in domain under no wrapper that changes
    what it does (Gymnasium's TimeLimit at the domain's own step limit,
    OrderEnforcing and the passive checker), else None."""
    try:
        import gymnasium as gym
        from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
    except ImportError:  # pragma: no cover
        return None
    e = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, TimeLimit):
            inner = e.unwrapped
            if not isinstance(inner, envs.SwirlEnv) or e._max_episode_steps < inner.max_steps:
                return None
        elif not isinstance(e, (OrderEnforcing, PassiveEnvChecker)):
            return None
        e = e.env
    if type(e) is envs.SwirlEnv:
        return e.name, dict(e.params)
    return None


def _check_gym_env(env: Any) -> None:
    import copy

    if not (hasattr(env, "reset") and hasattr(env, "step") and hasattr(env, "observation_space")):
        raise ValueError(
            f"env must be a built-in domain name or a Gymnasium environment, got {type(env).__name__}"
        )
    try:
        copy.deepcopy(env)
    except Exception as e:  # noqa: BLE001 - any failure means no evaluation copy
        raise ValueError(
            f"the environment cannot be copied for evaluation (copy.deepcopy failed: {e})"
        ) from None


def demonstrate(domain: str, n: int, seed: int = 0, *, set: Optional[Mapping[str, Any]] = None):
    """``n`` demonstrations of a built-in domain by its own demonstrator.

    Returns ``(states, actions, columns)``: lists of ``(steps, features)``
    arrays and of action arrays (``None`` where the domain records none),
    and the column names (the file form is ``swirl env demos``).
    """
    n = _uint("n", n, 1, (1 << 32) - 1)
    seed = _uint("seed", seed)
    if domain == "acrobot":
        # The one domain without a scripted demonstrator.
        raise ValueError(
            "domain: acrobot has no scripted demonstrator (its demonstrations are rollouts of a "
            "trained policy): train one with swirl.train(\"acrobot\", method=\"q\", ...) and record "
            "its greedy episodes with Policy.act on swirl.envs.make(\"acrobot\")"
        )
    pairs, cols = _swirl.demonstrate(domain, n, seed, set=_set_pairs(set))
    return [p[0] for p in pairs], [p[1] for p in pairs], cols


def read_demos(paths: Union[str, Sequence[str]], *, column: Optional[str] = None):
    """Demonstrations from files, read by the CLI's own readers.

    ``paths`` is a file or directory, or a list of them: CSV, JSON, RON,
    ``.npy`` (one demonstration), ``.npz`` (one per array, in stored order)
    and LeRobot-layout Parquet (one per ``episode_index``; ``column`` names
    the state column, default ``observation.state``). Returns ``(states,
    actions, columns, sources)``, the form :func:`segment` takes; a bad file
    raises a one-line ``ValueError`` naming the file, column and row.
    """
    if isinstance(paths, (str, bytes)) or hasattr(paths, "__fspath__"):
        paths = [paths]
    pairs, cols, sources = _swirl.read_demos([str(p) for p in paths], column=column)
    return [p[0] for p in pairs], [p[1] for p in pairs], cols, sources


def domains() -> List[str]:
    """Every built-in domain name."""
    return list(_swirl.NativeEnv.names())


from . import envs, wrappers  # noqa: E402  (they import the names above)

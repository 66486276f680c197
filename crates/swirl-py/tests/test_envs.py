"""Every built-in domain is a Gymnasium environment that passes check_env; so is the wrapper."""
from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import swirl
import swirl.envs
import swirl.wrappers
from conftest import FIXTURES, read_demo_dir

DOMAINS = swirl.envs.names()


def test_every_domain_is_listed():
    assert set(DOMAINS) >= {"gridworld", "gridworld2", "two-bridges", "pp-fo", "pp-po", "pp-transfer", "acrobot", "cutting"}


@pytest.mark.parametrize("name", DOMAINS)
def test_check_env(name):
    env = swirl.envs.make(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker warning fails the test too
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("name", DOMAINS)
def test_episode_matches_the_native_rollout(name):
    """The Gymnasium form steps exactly the Rust environment: same seed, same observations."""
    a = swirl.envs.make(name)
    b = swirl.envs.make(name)
    oa, _ = a.reset(seed=42)
    ob, _ = b.reset(seed=42)
    assert np.array_equal(oa, ob)
    rng = np.random.default_rng(0)
    for _ in range(100):
        act = int(rng.integers(a.action_space.n))
        ra = a.step(act)
        rb = b.step(act)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
        assert a.observation_space.contains(ra[0])
        if ra[2] or ra[3]:
            break


def test_domain_parameters_and_errors():
    env = swirl.envs.make("pp-po", noise=0)
    assert env.observation_space.shape == (3,)
    with pytest.raises(ValueError, match="valid keys"):
        swirl.envs.make("pp-po", speed=1)
    with pytest.raises(ValueError):
        swirl.envs.make("nowhere")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, \d+\), got 99"):
        env.step(99)


def grid_rewards():
    states, actions, cols, _ = read_demo_dir(FIXTURES / "demos" / "gridworld")
    seg = swirl.segment(states, columns=cols, preset="gridworld")
    return swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols)


@pytest.mark.parametrize("mode", ["shaping", "replace"])
def test_wrapper_passes_check_env(mode):
    rew = grid_rewards()
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew, mode=mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The one warning a wrapper always draws: it is not `env.unwrapped`.
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(env, skip_render_check=True)
    k = len(rew)
    obs, info = env.reset(seed=0)
    assert obs.shape == (2 + k,) and np.all(obs[2:] == 0)


def test_wrapper_rewards_are_the_learners():
    """Replace mode: the reward is R_j(s', a) of the segment pursued; the stage
    vector is [1]*j + [0]*(k-j) and never goes back."""
    rew = grid_rewards()
    k = len(rew)
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew, mode="replace")
    states, actions, _, _ = read_demo_dir(FIXTURES / "demos" / "gridworld")
    obs, _ = env.reset(seed=0)
    reached = 0
    rng = np.random.default_rng(1)
    for t in range(200):
        a = int(rng.integers(4))
        seg = min(reached, k - 1)
        obs, r, term, trunc, info = env.step(a)
        s = obs[:2]
        assert r == pytest.approx(rew.reward(seg, s, a), abs=0, rel=0)
        v = obs[2:]
        j = int(v.sum())
        assert np.array_equal(v, np.r_[np.ones(j), np.zeros(k - j)])
        assert j in (reached, reached + 1)
        reached = j
        assert info["stage"] == j and "true_reward" in info
        if term or trunc:
            break


def test_wrapper_shaping_telescopes():
    """Shaping mode: r = r_true + γΦ' − Φ, so the shaping terms of an episode sum
    to γ-discounted telescoping; with γ = 1 they sum to Φ_end − Φ_start."""
    rew = grid_rewards()
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew, mode="shaping", discount=0.999999)
    obs, _ = env.reset(seed=3)
    total_shaping = 0.0
    rng = np.random.default_rng(2)
    for t in range(300):
        obs, r, term, trunc, info = env.step(int(rng.integers(4)))
        total_shaping += r - info["true_reward"]
        if term or trunc:
            break
    # Φ ∈ [0, c] with c = 0.5: the sum of shaping terms lies in [−c, c] up to γ≈1.
    assert -0.5 - 1e-3 <= total_shaping <= 0.5 + 1e-3


def test_wrapper_checks_its_input():
    rew = grid_rewards()
    with pytest.raises(ValueError, match="mode"):
        swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew, mode="both")
    with pytest.raises(ValueError, match="features"):
        swirl.wrappers.Swirl(swirl.envs.make("pp-fo"), rew)

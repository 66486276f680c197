"""gym.make_vec("swirl/NAME-v0", num_envs=N): N copies stepped in Rust in one call."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import swirl
import swirl.envs
import swirl.vector

DOMAINS = swirl.envs.names()


@pytest.mark.parametrize("name", DOMAINS)
def test_matches_gymnasiums_sync_vector_env(name):
    """Same seeds, same actions: the same arrays as SyncVectorEnv over the
    single environments (next-step autoreset, seeds s + i), past the first
    episode ends."""
    n = 3
    vec = gym.make_vec(f"swirl/{name}-v0", num_envs=n)
    assert isinstance(vec.unwrapped, swirl.vector.SwirlVectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    ref = gym.vector.SyncVectorEnv([lambda: gym.make(f"swirl/{name}-v0")] * n)
    oa, ia = vec.reset(seed=5)
    ob, ib = ref.reset(seed=5)
    assert np.array_equal(oa, ob) and list(ia["is_success"]) == list(ib["is_success"])
    rng = np.random.default_rng(0)
    ends = 0
    # Long enough for every copy's first episode to end at the step limit.
    for _ in range(vec.spec.max_episode_steps + 100):
        acts = rng.integers(vec.single_action_space.n, size=n)
        a = vec.step(acts)
        b = ref.step(acts)
        for x, y in zip(a[:4], b[:4]):
            assert np.array_equal(x, y)
        assert np.array_equal(a[4]["is_success"], b[4]["is_success"])
        ends += int(np.sum(a[2] | a[3]))
    assert ends > 0  # autoreset was exercised


def test_per_copy_seeds_and_time_limit():
    vec = gym.make_vec("swirl/pp-fo-v0", num_envs=2, max_episode_steps=5)
    o1, _ = vec.reset(seed=[11, 12])
    single = [swirl.envs.make("pp-fo") for _ in range(2)]
    assert np.array_equal(o1, np.stack([e.reset(seed=s)[0] for e, s in zip(single, [11, 12])]))
    for t in range(5):
        _, _, term, trunc, _ = vec.step(np.zeros(2, dtype=np.int64))
    assert np.all(term | trunc)
    obs, r, term, trunc, _ = vec.step(np.zeros(2, dtype=np.int64))  # the autoreset step
    assert not term.any() and not trunc.any() and np.all(r == 0)


def test_bad_input():
    vec = swirl.vector.SwirlVectorEnv("gridworld", num_envs=2)
    with pytest.raises(ValueError, match="before reset"):
        vec.step(np.zeros(2, dtype=np.int64))
    vec.reset(seed=0)
    with pytest.raises(TypeError, match=r"^actions must be integers"):
        vec.step(np.array([1.7, 0.0]))
    with pytest.raises(ValueError, match=r"^actions must have shape \(2,\)"):
        vec.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match=r"^invalid parameter `actions\[1\]`: 9 out of range"):
        vec.step(np.array([0, 9]))
    with pytest.raises(ValueError, match=r"^actions\[0\] = -1 out of range"):
        vec.step(np.array([-1, 0]))
    with pytest.raises(ValueError, match=r"^num_envs must be positive"):
        swirl.vector.SwirlVectorEnv("gridworld", num_envs=0)
    with pytest.raises(ValueError, match=r"^seed\[0\] must be a non-negative"):
        vec.reset(seed=[-1, 0])

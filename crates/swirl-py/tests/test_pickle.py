"""Every public object pickles and deep-copies, state included."""
from __future__ import annotations

import copy
import multiprocessing
import pickle

import gymnasium as gym
import numpy as np
import pytest

import swirl
import swirl.envs
import swirl.wrappers
from conftest import FIXTURES, read_demo_dir

DOMAINS = swirl.envs.names()


def roundtrips(x):
    """pickle and deepcopy copies of x."""
    return [pickle.loads(pickle.dumps(x)), copy.deepcopy(x)]


@pytest.fixture(scope="module")
def grid():
    states, actions, cols, _ = read_demo_dir(FIXTURES / "demos" / "gridworld")
    seg = swirl.segment(states, columns=cols, preset="gridworld")
    rew = swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols)
    return states, seg, rew


def continue_both(a, b, steps, seed):
    """Step a and b with the same actions; every result must be identical."""
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        act = int(rng.integers(a.action_space.n))
        ra, rb = a.step(act), b.step(act)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4] and ra[4] == rb[4]
        if ra[2] or ra[3]:
            oa, _ = a.reset()
            ob, _ = b.reset()
            assert np.array_equal(oa, ob)


@pytest.mark.parametrize("name", DOMAINS)
def test_env_mid_episode_copies_continue_identically(name):
    env = swirl.envs.make(name)
    env.reset(seed=7)
    rng = np.random.default_rng(0)
    for _ in range(15):
        _, _, term, trunc, _ = env.step(int(rng.integers(env.action_space.n)))
        if term or trunc:
            env.reset()  # an unseeded reset: the copy must continue the same stream
    for c in roundtrips(env):
        assert np.array_equal(c.state(), env.state())
    a, b = roundtrips(env)
    ref = copy.deepcopy(env)
    continue_both(ref, a, 300, 1)
    continue_both(env, b, 300, 1)


def test_env_before_reset_pickles_and_still_needs_reset():
    env = swirl.envs.make("pp-po", noise=0)
    for c in roundtrips(env):
        assert c.params == {"noise": 0}
        with pytest.raises(ValueError, match="before reset"):
            c.step(0)
        c.reset(seed=0)


def test_registered_env_pickles():
    env = gym.make("swirl/acrobot-v0")
    env.reset(seed=3)
    env.step(1)
    for c in roundtrips(env):
        assert c.spec.id == "swirl/acrobot-v0"
        continue_both(copy.deepcopy(env), c, 50, 2)


@pytest.mark.parametrize("mode", ["shaping", "replace"])
def test_wrapper_mid_episode(grid, mode):
    _, _, rew = grid
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld", noise=0), rew, mode=mode)
    env.reset(seed=0)
    # Walk the demonstrator's first actions so the stage moves off 0.
    states, actions, _ = swirl.demonstrate("gridworld", 1, 0)
    stage = 0
    for a in actions[0][:-1]:
        _, _, term, trunc, info = env.step(int(a))
        stage = info["stage"]
        if term or trunc:
            break
    assert stage >= 1
    for c in roundtrips(env):
        assert c._tracker.reached == env._tracker.reached
    a, b = roundtrips(env)
    continue_both(copy.deepcopy(env), a, 100, 3)
    continue_both(env, b, 100, 3)


def test_rewards_segmentation_region(grid):
    states, seg, rew = grid
    for c in roundtrips(rew):
        assert c == rew and c.to_json() == rew.to_json()
        x = states[0][3]
        assert c.reward(0, x, 1) == rew.reward(0, x, 1)
    for c in roundtrips(seg):
        assert c == seg and c.to_json() == seg.to_json()
    r = seg.regions[0]
    for c in roundtrips(r):
        assert c == r and np.array_equal(c.covariance, r.covariance) and c.time == r.time


def test_policy_and_curve(grid):
    states, _, rew = grid
    pol, curve = swirl.train("gridworld", rew, steps=3000, seed=0, eval_every=1000)
    for c in roundtrips(curve):
        assert c == curve and c.to_csv() == curve.to_csv()
    for c in roundtrips(pol):
        assert c.to_json() == pol.to_json() and c.rewards == rew
    # Mid-episode: the copy keeps the sub-goals reached.
    demo = states[0]
    pol.reset()
    for x in demo[: len(demo) // 2 + 1]:
        pol.act(x)
    copies = roundtrips(pol)
    for x in demo[len(demo) // 2 + 1:]:
        want = pol.act(x)
        assert [c.act(x) for c in copies] == [want, want]


def test_plain_and_svm_policies():
    pol, _ = swirl.train("gridworld", method="q", steps=500, seed=0)
    s, a, cols = swirl.demonstrate("gridworld", 3, 0)
    svm, _ = swirl.train("gridworld", method="svm", steps=100, demos=s, actions=a, columns=cols)
    for p in (pol, svm):
        for c in roundtrips(p):
            assert c.kind == p.kind and c.to_json() == p.to_json()
            assert c.act(s[0][2]) == p.act(s[0][2])


def test_spawn_async_vector_env():
    """Spawned workers receive the environments pickled."""
    ctx = "spawn"
    assert ctx in multiprocessing.get_all_start_methods()
    venv = gym.vector.AsyncVectorEnv(
        [lambda: swirl.envs.make("gridworld")] * 2,
        context=ctx,
    )
    try:
        obs, info = venv.reset(seed=[0, 1])
        assert obs.shape == (2, 2)
        ref = [swirl.envs.make("gridworld"), swirl.envs.make("gridworld")]
        want = np.stack([e.reset(seed=s)[0] for e, s in zip(ref, [0, 1])])
        assert np.array_equal(obs, want)
        for t in range(20):
            acts = np.array([t % 4, (t + 1) % 4])
            obs, r, term, trunc, info = venv.step(acts)
            outs = [e.step(int(a)) for e, a in zip(ref, acts)]
            assert np.array_equal(obs, np.stack([o[0] for o in outs]))
            assert list(info["is_success"]) == [o[4]["is_success"] for o in outs]
            if any(term) or any(trunc):
                break
    finally:
        venv.close()


def test_spawn_async_vector_env_of_wrapped_envs(grid):
    _, _, rew = grid
    venv = gym.vector.AsyncVectorEnv(
        [lambda: swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew)] * 2, context="spawn"
    )
    try:
        obs, _ = venv.reset(seed=0)
        assert obs.shape == (2, 2 + len(rew))
        obs, r, term, trunc, info = venv.step(np.array([0, 1]))
        assert obs.shape == (2, 2 + len(rew)) and "true_reward" in info
    finally:
        venv.close()


def test_train_accepts_env_objects():
    """A built-in domain object (bare or from gym.make) trains in Rust, exactly
    as its name does."""
    _, want = swirl.train("pp-fo", method="q", steps=2000, seed=1, set={"noise": 0})
    for env in (swirl.envs.make("pp-fo", noise=0), gym.make("swirl/pp-fo-v0", noise=0)):
        _, got = swirl.train(env, method="q", steps=2000, seed=1)
        assert got.to_csv() == want.to_csv()


def test_train_accepts_wrapped_envs():
    """Under another wrapper the environment is stepped through Python (deep-copied
    for evaluation); its success is the domain's info["is_success"]."""
    env = gym.wrappers.RecordEpisodeStatistics(swirl.envs.make("gridworld"))
    pol, curve = swirl.train(env, method="q", steps=3000, seed=0, eval_every=1000, max_steps=env.unwrapped.max_steps)
    assert len(curve) == 3 and pol.kind == "q"
    _, native = swirl.train("gridworld", method="q", steps=3000, seed=0, eval_every=1000)
    assert len(native) == 3


@pytest.mark.parametrize("name", DOMAINS)
def test_vector_env_mid_run_copies_continue_identically(name):
    """A vector env pickled past autoresets (mid-episode, with a reset
    pending on some copies) continues exactly as the original."""
    n = 3
    vec = gym.make_vec(f"swirl/{name}-v0", num_envs=n, max_episode_steps=7)
    vec.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(16):  # past two episode ends of every copy
        vec.step(rng.integers(vec.single_action_space.n, size=n))
    copies = roundtrips(vec.unwrapped)
    for c in copies:
        assert c.num_envs == n and c.single_observation_space == vec.single_observation_space
    ref = copy.deepcopy(vec.unwrapped)
    for _ in range(40):
        acts = rng.integers(vec.single_action_space.n, size=n)
        outs = [v.step(acts) for v in [vec.unwrapped, ref, *copies]]
        for o in outs[1:]:
            for x, y in zip(o[:4], outs[0][:4]):
                assert np.array_equal(x, y)
            assert np.array_equal(o[4]["is_success"], outs[0][4]["is_success"])
    o, _ = copies[0].reset(seed=9)
    o2, _ = ref.reset(seed=9)
    assert np.array_equal(o, o2)


def test_vector_env_before_reset_pickles_and_still_needs_reset():
    vec = swirl.vector.SwirlVectorEnv("gridworld", num_envs=2)
    for c in roundtrips(vec):
        with pytest.raises(ValueError, match="before reset"):
            c.step(np.zeros(2, dtype=np.int64))
        c.reset(seed=0)

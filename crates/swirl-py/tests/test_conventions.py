"""Gymnasium's and Stable-Baselines3's conventions, and one test per bad input."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import swirl
import swirl.envs
import swirl.wrappers
from conftest import FIXTURES, read_demo_dir


@pytest.fixture(scope="module")
def grid():
    states, actions, cols, _ = read_demo_dir(FIXTURES / "demos" / "gridworld")
    seg = swirl.segment(states, columns=cols, preset="gridworld")
    rew = swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols)
    return states, rew


@pytest.fixture(scope="module")
def swirl_policy(grid):
    _, rew = grid
    pol, _ = swirl.train("gridworld", rew, steps=3000, seed=0, eval_every=1000)
    return pol


# ---------------------------------------------------------------- conventions


def test_is_success_with_the_success_alias():
    env = swirl.envs.make("gridworld", noise=0)  # the demonstrator's actions replay exactly
    _, info = env.reset(seed=0)
    assert info == {"is_success": False, "success": False}
    s, a, _ = swirl.demonstrate("gridworld", 1, 0)
    for act in a[0]:
        _, _, term, trunc, info = env.step(int(act))
        assert info["is_success"] == info["success"]
        if term or trunc:
            break
    assert term and info["is_success"]


def test_recorder_inside_the_wrapper_logs_the_task_return(grid):
    """RecordEpisodeStatistics inside Swirl records the true return (its info
    passes through); outside, the learning reward."""
    _, rew = grid
    grid = lambda: swirl.envs.make("gridworld", noise=0)  # noqa: E731 (the demonstrator's actions replay exactly)
    inner = swirl.wrappers.Swirl(gym.wrappers.RecordEpisodeStatistics(grid()), rew)
    outer = gym.wrappers.RecordEpisodeStatistics(swirl.wrappers.Swirl(grid(), rew))
    s, a, _ = swirl.demonstrate("gridworld", 1, 0)
    for env in (inner, outer):
        env.reset(seed=0)
        true_ret = shaped_ret = 0.0
        for act in a[0]:
            _, r, term, trunc, info = env.step(int(act))
            true_ret += info["true_reward"]
            shaped_ret += r
            if term or trunc:
                break
        assert term and info["is_success"] and shaped_ret != true_ret
        logged = float(info["episode"]["r"])
        assert logged == pytest.approx(true_ret if env is inner else shaped_ret)


def test_predict_matches_act_and_batches(grid, swirl_policy):
    states, _ = grid
    pol = swirl_policy
    demo = states[0]
    # One episode through act.
    pol.reset()
    want = [pol.act(x) for x in demo]
    # The same episode through predict, one observation at a time.
    state, got = None, []
    for t, x in enumerate(demo):
        a, state = pol.predict(x, state=state, episode_start=np.array([t == 0]))
        assert isinstance(a, np.ndarray) and a.shape == ()
        got.append(int(a))
    assert got == want
    # Two episodes in one batch, the second one step behind.
    n = len(demo)
    batch_state = None
    acts = [[], []]
    for t in range(n + 1):
        obs = np.stack([demo[min(t, n - 1)], demo[max(t - 1, 0)]])
        starts = np.array([t == 0, t <= 1])
        a, batch_state = pol.predict(obs, batch_state, starts)
        assert a.shape == (2,) and batch_state.shape == (2,)
        acts[0].append(int(a[0]))
        acts[1].append(int(a[1]))
    assert acts[0][:n] == want and acts[1][1:] == want


def test_predict_without_rewards_is_stateless():
    pol, _ = swirl.train("gridworld", method="q", steps=500, seed=0)
    obs = np.array([[1.0, 1.0], [3.0, 2.0]])
    a, state = pol.predict(obs)
    assert state is None and list(a) == [pol.act(obs[0]), pol.act(obs[1])]


def test_policy_load_names_the_missing_argument(tmp_path, swirl_policy):
    p = tmp_path / "policy.json"
    swirl_policy.save(p)
    with pytest.raises(ValueError, match=r"^rewards: .*pass rewards="):
        swirl.Policy.load(p)
    assert swirl.Policy.load(p, rewards=swirl_policy.rewards).to_json() == swirl_policy.to_json()


# ---------------------------------------------------------------- bad inputs: one test each


def test_demonstrate_negative_n():
    with pytest.raises(ValueError, match=r"^n must be positive, got -1$"):
        swirl.demonstrate("gridworld", n=-1)


def test_train_negative_eval_episodes():
    with pytest.raises(ValueError, match=r"^eval_episodes must be positive, got -1$"):
        swirl.train("gridworld", method="q", steps=10, eval_episodes=-1)


def test_train_huge_steps():
    with pytest.raises(ValueError, match=r"^steps must be at most 18446744073709551615, got 1180591620717411303424$"):
        swirl.train("gridworld", method="q", steps=2**70)


def test_train_float_steps():
    with pytest.raises(TypeError, match=r"^steps must be an integer"):
        swirl.train("gridworld", method="q", steps=10.5)


def test_rewards_reward_negative_segment(grid):
    states, rew = grid
    with pytest.raises(ValueError, match=r"^segment must be non-negative, got -1$"):
        rew.reward(-1, states[0][0])


def test_rewards_reward_negative_action(grid):
    states, rew = grid
    with pytest.raises(ValueError, match=r"^action must be non-negative, got -2$"):
        rew.reward(0, states[0][0], -2)


def test_rewards_reward_complex_point(grid):
    _, rew = grid
    with pytest.raises(TypeError, match="complex"):
        rew.reward(0, np.array([1 + 1j, 2.0]))


def test_wrapper_without_rewards():
    with pytest.raises(TypeError, match=r"^rewards must be a swirl.Rewards"):
        swirl.wrappers.Swirl(swirl.envs.make("gridworld"), None)


def test_complex_demonstrations():
    demo = np.zeros((5, 2), dtype=complex)
    with pytest.raises(TypeError, match=r"^demos\[0\]: complex"):
        swirl.segment([demo])


def test_complex_observation_to_predict(swirl_policy):
    with pytest.raises(TypeError, match=r"^observation must be real"):
        swirl_policy.predict(np.array([1 + 0j, 1.0]))


def test_fractional_action():
    env = swirl.envs.make("gridworld")
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"^action must be an integer in \[0, 4\), got 1.7$"):
        env.step(1.7)


def test_action_out_of_range():
    env = swirl.envs.make("gridworld")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action must be an integer in \[0, 4\), got -1$"):
        env.step(-1)


def test_step_before_reset():
    env = swirl.envs.make("gridworld")
    with pytest.raises(ValueError, match=r"before reset"):
        env.step(0)


def test_wrapper_fractional_action(grid):
    _, rew = grid
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew)
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"^action must be an integer"):
        env.step(1.7)


def test_predict_stochastic_refused(swirl_policy):
    with pytest.raises(ValueError, match=r"^deterministic=False"):
        swirl_policy.predict(np.array([1.0, 1.0]), deterministic=False)


def test_predict_bad_state(swirl_policy):
    with pytest.raises(ValueError, match=r"^state\[0\] = 99"):
        swirl_policy.predict(np.array([[1.0, 1.0]]), state=np.array([99]), episode_start=np.array([False]))


def test_demonstrate_acrobot_says_what_to_do_in_python():
    with pytest.raises(ValueError, match=r"^domain: acrobot has no scripted demonstrator") as e:
        swirl.demonstrate("acrobot", 3)
    assert "::" not in str(e.value) and "swirl.train(" in str(e.value)


def test_demonstrate_without_n_names_it():
    with pytest.raises(TypeError, match="'n'"):
        swirl.demonstrate("acrobot")


class _NoSuccessEnv(gym.Env):
    """Terminates when the pole-like counter reaches 3 (a failure), no is_success."""

    observation_space = gym.spaces.Box(-10.0, 10.0, (1,), dtype=np.float64)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0.0
        return np.array([self.x]), {}

    def step(self, action):
        self.x += 1.0
        return np.array([self.x]), 0.0, self.x >= 3, False, {"fell": self.x >= 3}


def test_train_on_env_without_is_success_needs_success():
    with pytest.raises(ValueError, match=r"^success: .*pass success="):
        swirl.train(_NoSuccessEnv(), method="q", steps=50, max_steps=10)


def test_train_success_by_key_and_callable():
    _, c = swirl.train(_NoSuccessEnv(), method="q", steps=50, max_steps=10, eval_every=50, success="fell")
    assert list(c.success_rate) == [1.0]
    _, c = swirl.train(
        _NoSuccessEnv(), method="q", steps=50, max_steps=10, eval_every=50,
        success=lambda obs, r, term, trunc, info: trunc,
    )
    assert list(c.success_rate) == [0.0]

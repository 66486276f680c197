"""SWIRL through the Gymnasium bridge on Gymnasium's own Acrobot-v1.

Small and fast: a plain Q-learning policy is trained on Acrobot-v1 with the
package, demonstrations are sampled from it, and SWIRL (Phases I and II on
those demonstrations, then Q-learning on the augmented state) is trained
through the bridge; its learning curve is saved. The fuller run that
docs/PYTHON.md reports is examples/acrobot_swirl.py.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import swirl


def rollout(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    states = [np.asarray(obs, dtype=np.float64)]
    actions = []
    while True:
        a = policy.act(np.asarray(obs, dtype=np.float64))
        obs, r, term, trunc, _ = env.step(a)
        actions.append(a)
        if term or trunc:
            return np.array(states), np.array(actions), term
        states.append(np.asarray(obs, dtype=np.float64))


# Acrobot-v1 terminates exactly when the tip reaches the goal height.
def reached_goal(obs, reward, terminated, truncated, info):
    return terminated


def test_swirl_on_gymnasium_acrobot(tmp_path):
    env = gym.make("Acrobot-v1")
    expert, expert_curve = swirl.train(env, method="q", steps=20_000, seed=0, eval_every=10_000, eval_episodes=2, success=reached_goal)
    assert len(expert_curve) == 2 and expert_curve.learning_episodes > 0

    demos = []
    for seed in range(40):
        states, actions, reached = rollout(env, expert, 1000 + seed)
        if reached:
            demos.append(states)
        if len(demos) == 5:
            break
    assert len(demos) >= 3, f"the Q-policy reached the goal in only {len(demos)} of 40 episodes"

    policy, curve = swirl.train(
        env, method="swirl", demos=demos, preset="acrobot", steps=6_000, seed=0, eval_every=3_000, eval_episodes=2,
        success=reached_goal,
    )
    assert policy.segmentation is not None and len(policy.segmentation) >= 1
    assert policy.rewards.method == "quadratic" and policy.rewards.dim == 6
    assert len(curve) == 2 and list(curve.steps) == [3000, 6000]
    assert np.all(curve.mean_return >= -500) and np.all(curve.mean_return <= 0)
    out = tmp_path / "curve.csv"
    out.write_text(curve.to_csv())
    assert out.read_text().startswith("step,mean_return,success_rate\n3000,")

    # The same seed gives the same policy through the bridge.
    again, curve2 = swirl.train(
        gym.make("Acrobot-v1"), method="swirl", demos=demos, preset="acrobot", steps=6_000, seed=0, eval_every=3_000, eval_episodes=2,
        success=reached_goal,
    )
    assert again.to_json() == policy.to_json() and curve2.to_csv() == curve.to_csv()

    # The learned policy acts on the wrapped environment's own observations.
    wrapped = swirl.wrappers.Swirl(gym.make("Acrobot-v1"), policy.rewards, mode="shaping")
    obs, _ = wrapped.reset(seed=0)
    assert obs.shape == (6 + len(policy.rewards),)


class Exploding(gym.Wrapper):
    def __init__(self, env, after):
        super().__init__(env)
        self.after, self.n = after, 0

    def step(self, action):
        self.n += 1
        if self.n > self.after:
            raise RuntimeError("the simulator broke")
        return self.env.step(action)


def test_a_python_error_in_the_environment_comes_back_as_itself():
    with pytest.raises(RuntimeError, match="the simulator broke"):
        swirl.train(Exploding(gym.make("Acrobot-v1"), 50), method="q", steps=1000, seed=0, success=reached_goal)


def test_unsupported_spaces_are_refused():
    with pytest.raises(ValueError, match="Discrete"):
        swirl.train(gym.make("MountainCarContinuous-v0"), method="q", steps=10)
    with pytest.raises(ValueError, match="built-in domain name or a Gymnasium"):
        swirl.train(42, method="q", steps=10)

"""The Stable-Baselines3 example at a tiny budget (skipped without SB3)."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sb3_dqn.py"


def test_sb3_example_smoke(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--steps", "1200", "--eval-every", "600", "--eval-episodes", "2",
         "--seeds", "2", "--jobs", "2", "--out", str(tmp_path)],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads((tmp_path / "sb3-dqn-gridworld-summary.json").read_text())
    assert summary["selection"]["chosen"] in summary["selection"]["plain_auc"]
    rows = list(csv.DictReader((tmp_path / "sb3-dqn-gridworld-curves.csv").open()))
    # 3 candidates x 1 dev seed + 2 arms x 2 seeds, 2 evaluation points each.
    assert len(rows) == (3 + 4) * 2
    assert {r["candidate"] for r in rows if r["phase"] == "select"} == {
        "small-grid", "zoo-cartpole", "small-grid-onehot"}
    assert {r["arm"] for r in rows if r["phase"] == "compare"} == {"dqn", "dqn+swirl"}
    for arm in ("dqn", "dqn+swirl"):
        for step, (m, lo, hi) in summary["arms"][arm]["success_mean_ci95"].items():
            assert 0.0 <= lo <= m <= hi <= 1.0
    assert (tmp_path / "sb3-dqn-gridworld-success.svg").read_text().startswith("<svg")


def test_sb3_subproc_vec_env_with_spawn():
    """SB3's SubprocVecEnv with spawn sends the environments pickled."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env import SubprocVecEnv

    import swirl.envs

    venv = SubprocVecEnv([lambda: gym.make("swirl/gridworld-v0")] * 2, start_method="spawn")
    try:
        venv.seed(3)
        obs = venv.reset()
        ref = [swirl.envs.make("gridworld"), swirl.envs.make("gridworld")]
        want = np.stack([e.reset(seed=3 + i)[0] for i, e in enumerate(ref)])
        assert np.array_equal(obs, want)
        obs, r, done, infos = venv.step(np.array([0, 1]))
        outs = [e.step(a) for e, a in zip(ref, [0, 1])]
        assert np.array_equal(obs, np.stack([o[0] for o in outs]))
        assert [i["is_success"] for i in infos] == [o[4]["is_success"] for o in outs]
    finally:
        venv.close()


def test_sb3_evaluate_policy_runs_a_swirl_policy():
    """evaluate_policy drives Policy.predict with the stage as recurrent state:
    its episode returns are those of act() on the same episodes."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    import swirl
    from conftest import FIXTURES, read_demo_dir

    states, _, cols, _ = read_demo_dir(FIXTURES / "demos" / "gridworld")
    seg = swirl.segment(states, columns=cols, preset="gridworld")
    rew = swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols)
    pol, _ = swirl.train("gridworld", rew, steps=20_000, seed=0, eval_every=10_000)

    venv = DummyVecEnv([lambda: Monitor(gym.make("swirl/gridworld-v0"))])
    venv.seed(5)
    got, _ = evaluate_policy(pol, venv, n_eval_episodes=4, deterministic=True, return_episode_rewards=True)

    env = gym.make("swirl/gridworld-v0")
    want = []
    for e in range(4):
        obs, _ = env.reset(seed=5) if e == 0 else env.reset()
        pol.reset()
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(pol.act(obs))
            total += r
            done = term or trunc
        want.append(total)
    assert got == pytest.approx(want) and max(want) > 1.0  # some episode reaches both goals

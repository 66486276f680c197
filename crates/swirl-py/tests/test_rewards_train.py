"""Phases II and III through Python give the same bytes as `swirl reward` and `swirl train`."""
from __future__ import annotations

import threading

import numpy as np
import pytest

import swirl
from conftest import FIXTURES, read_demo_dir, run_cli

SYN = sorted(p for p in (FIXTURES / "synthetic").iterdir() if p.is_dir())[0]
GRID = FIXTURES / "demos" / "gridworld"


def test_quadratic_rewards_match_cli(swirl_bin, tmp_path):
    seg_path, rew_path = tmp_path / "seg.json", tmp_path / "rew.json"
    run_cli(swirl_bin, "segment", str(SYN), "--out", str(seg_path))
    run_cli(swirl_bin, "reward", "--demos", str(SYN), "--segmentation", str(seg_path), "--out", str(rew_path))
    states, _, cols, sources = read_demo_dir(SYN)
    seg = swirl.Segmentation.load(str(seg_path))
    rew = swirl.learn_rewards(states, seg, columns=cols, sources=sources)
    assert rew.to_json() == rew_path.read_text()
    assert rew.method == "quadratic" and len(rew) == len(seg) and rew.dim == len(cols)
    # The local reward of a segment peaks at its sub-goal (quadratic: −distance²).
    for j, region in enumerate(rew.regions):
        at = rew.reward(j, region.mean)
        assert at >= rew.reward(j, region.mean + 0.5)
    back = swirl.Rewards.from_json(rew.to_json())
    assert back.to_json() == rew.to_json()


def test_maxent_rewards_on_gridworld_match_cli(swirl_bin, tmp_path):
    seg_path, rew_path = tmp_path / "seg.json", tmp_path / "rew.json"
    run_cli(swirl_bin, "segment", str(GRID), "--preset", "gridworld", "--out", str(seg_path))
    run_cli(
        swirl_bin, "reward", "--demos", str(GRID), "--segmentation", str(seg_path),
        "--model", "gridworld", "--preset", "gridworld", "--out", str(rew_path),
        # The reach check rolls policies out in the domain: a diagnostic of
        # `swirl reward` that `learn_rewards` does not run.
        "--rollouts", "0",
    )
    states, actions, cols, sources = read_demo_dir(GRID)
    seg = swirl.segment(states, columns=cols, sources=sources, preset="gridworld")
    assert seg.to_json() == seg_path.read_text()
    rew = swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols, sources=sources)
    assert rew.method == "maxent"
    assert rew.to_json() == rew_path.read_text()


@pytest.mark.parametrize("method", ["q", "swirl", "svm"])
def test_train_on_a_builtin_domain_matches_cli(method, swirl_bin, tmp_path):
    out = tmp_path / "cli"
    args = ["train", "gridworld", "--method", method, "--steps", "3000", "--seed", "5", "--out", str(out)]
    if method != "q":
        args += ["--demos", str(GRID)]
    run_cli(swirl_bin, *args)
    states, actions, cols, sources = read_demo_dir(GRID)
    kw = {}
    if method != "q":
        kw = dict(demos=states, actions=actions, columns=cols, sources=sources)
    pol, curve = swirl.train("gridworld", method=method, steps=3000, seed=5, **kw)
    p = tmp_path / "policy.json"
    pol.save(str(p))
    assert p.read_bytes() == (out / "policy.json").read_bytes()
    assert curve.to_csv() == (out / "curve.csv").read_text()
    assert len(curve) == 20 and curve.steps[-1] == 3000
    if method == "swirl":
        assert pol.rewards is not None and pol.segmentation is not None
        assert pol.rewards.to_json() == (out / "rewards.json").read_text()
        assert pol.segmentation.to_json() == (out / "segmentation.json").read_text()


def test_policy_acts_and_reloads(tmp_path):
    states, actions, cols, _ = read_demo_dir(GRID)
    pol, curve = swirl.train("gridworld", method="swirl", steps=4000, seed=1, demos=states, columns=cols)
    assert pol.kind == "q"
    p = tmp_path / "policy.json"
    pol.save(str(p))
    again = swirl.Policy.load(str(p), rewards=pol.rewards)
    env = swirl.envs.make("gridworld")
    for ep in range(3):
        obs, _ = env.reset(seed=ep)
        pol.reset()
        again.reset()
        for _ in range(50):
            a = pol.act(obs)
            assert a == again.act(obs)
            assert 0 <= a < env.action_space.n
            obs, r, term, trunc, info = env.step(a)
            if term or trunc:
                break
    with pytest.raises(ValueError, match="segments"):
        swirl.Policy.load(str(p))


def test_seeds_decide_the_result():
    a = swirl.train("gridworld", method="q", steps=2000, seed=3)[0].to_json()
    b = swirl.train("gridworld", method="q", steps=2000, seed=3)[0].to_json()
    c = swirl.train("gridworld", method="q", steps=2000, seed=4)[0].to_json()
    assert a == b and a != c


def test_training_releases_the_gil():
    """Another Python thread runs while Rust trains (it could not if the GIL were held)."""
    done = threading.Event()
    result = {}

    def work():
        result["out"] = swirl.train("pp-fo", method="q", steps=30000, seed=0)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
    t.join()
    assert "out" in result
    # With the GIL held the loop would only run in the switch intervals
    # before the native call started; released, it spins throughout.
    assert ticks > 10_000, ticks


def test_act_takes_float32_float64_and_lists():
    pol, _ = swirl.train("pp-fo", method="q", steps=2000, seed=0)
    env = swirl.envs.make("pp-fo")
    obs, _ = env.reset(seed=0)
    for x in (obs, obs.astype(np.float32).astype(np.float64), obs.tolist()):
        pol.reset()
        assert pol.act(x) == pol.act(obs)
    pol.reset()
    a32 = pol.act(obs.astype(np.float32))
    assert 0 <= a32 < env.action_space.n
    with pytest.raises(ValueError, match="1-D array"):
        pol.act("north")

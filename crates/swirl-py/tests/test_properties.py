"""Randomized properties across the boundary: whatever the arrays, a call
returns a valid result or raises a one-line ValueError; it never panics,
and a result's invariants hold."""
from __future__ import annotations

import numpy as np
import pytest

import swirl
import swirl.envs
import swirl.wrappers


def random_demos(rng):
    n = int(rng.integers(1, 5))
    p = int(rng.integers(1, 4))
    demos = []
    for _ in range(n):
        t = int(rng.integers(0, 40))
        walk = np.cumsum(rng.normal(size=(t, p)), axis=0)
        demos.append(walk)
    kind = rng.integers(6)
    if kind == 0 and demos and demos[0].size:
        demos[0].flat[int(rng.integers(demos[0].size))] = rng.choice([np.nan, np.inf, -np.inf])
    elif kind == 1:
        demos.append(rng.normal(size=(int(rng.integers(1, 10)), p + 1)))
    elif kind == 2:
        demos.append(rng.normal(size=int(rng.integers(1, 10))))
    return demos


@pytest.mark.parametrize("case", range(60))
def test_segment_never_panics_and_results_are_consistent(case):
    rng = np.random.default_rng(case)
    demos = random_demos(rng)
    try:
        seg = swirl.segment(demos, seed=case)
    except ValueError as e:
        assert "\n" not in str(e) and str(e)
        assert "internal error" not in str(e)
        return
    k = len(seg)
    assert seg.lengths == [len(d) for d in demos]
    for i, row in enumerate(seg.transitions):
        assert len(row) == k
        assert all(0 <= t < len(demos[i]) for t in row)
        assert row == sorted(row)
    for r in seg.regions:
        assert np.all(np.isfinite(r.mean)) and np.all(np.linalg.eigvalsh(r.covariance) > 0)
    assert swirl.Segmentation.from_json(seg.to_json()) == seg
    if k:
        try:
            rew = swirl.learn_rewards(demos, seg)
        except ValueError as e:
            assert "\n" not in str(e) and "internal error" not in str(e)
            return
        assert len(rew) == k
        for j in range(k):
            assert np.isfinite(rew.reward(j, demos[0][0]))


@pytest.mark.parametrize("case", range(20))
def test_wrapper_stage_never_skips_or_goes_back(case):
    rng = np.random.default_rng(100 + case)
    demos, _, cols = swirl.demonstrate("gridworld", 3, seed=case)
    seg = swirl.segment(demos, columns=cols, preset="gridworld")
    if len(seg) == 0:
        pytest.skip("no region on these demonstrations")
    rew = swirl.learn_rewards(demos, seg, columns=cols)
    env = swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rew, mode=["shaping", "replace"][case % 2])
    obs, _ = env.reset(seed=case)
    k = len(rew)
    prev = 0
    for _ in range(100):
        obs, r, term, trunc, info = env.step(int(rng.integers(4)))
        v = obs[-k:]
        j = int(v.sum())
        assert np.array_equal(v, np.r_[np.ones(j), np.zeros(k - j)])
        assert j - prev in (0, 1)
        assert np.isfinite(r)
        prev = j
        if term or trunc:
            break

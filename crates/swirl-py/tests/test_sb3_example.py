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
         "--seeds", "2", "--out", str(tmp_path)],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads((tmp_path / "sb3-dqn-gridworld-summary.json").read_text())
    assert summary["selection"]["chosen"] in summary["selection"]["plain_auc"]
    rows = list(csv.DictReader((tmp_path / "sb3-dqn-gridworld-curves.csv").open()))
    # 2 candidates x 1 dev seed + 2 arms x 2 seeds, 2 evaluation points each.
    assert len(rows) == (2 + 4) * 2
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

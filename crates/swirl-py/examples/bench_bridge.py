"""Steps per second: a Python loop over a Gymnasium env, the same env stepped
from Rust through the bridge `swirl.train` uses, and the native domains.

Usage: python crates/swirl-py/examples/bench_bridge.py [--steps N] [--repeats R]

Prints one line per measurement (best of R) and a Markdown table for
docs/PERFORMANCE.md. Random actions, resets at episode ends, no learning.
"""
from __future__ import annotations

import argparse
import platform
import time

import gymnasium as gym
import numpy as np

import swirl
from swirl import _swirl


def best(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def python_loop(env, n, seed):
    rng = np.random.default_rng(seed)
    actions = rng.integers(env.action_space.n, size=n)
    env.reset(seed=seed)
    for a in actions:
        _, _, term, trunc, _ = env.step(int(a))
        if term or trunc:
            env.reset()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--native-steps", type=int, default=2_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--learn-steps", type=int, default=20_000)
    a = ap.parse_args()
    n, r = a.steps, a.repeats
    rows = []

    acro = gym.make("Acrobot-v1")
    t = best(lambda: python_loop(acro, n, 0), r)
    rows.append(("Gymnasium Acrobot-v1, Python loop", n / t))
    t = best(lambda: _swirl.bridge_random_steps(acro, n, 0), r)
    rows.append(("Gymnasium Acrobot-v1, stepped from Rust (bridge)", n / t))

    # The bridge's own cost, on an environment whose step costs almost nothing.
    grid_py = swirl.envs.make("gridworld")
    t = best(lambda: python_loop(grid_py, n, 0), r)
    rows.append(("swirl.envs gridworld, Python loop", n / t))
    t = best(lambda: _swirl.bridge_random_steps(grid_py, n, 0, max_steps=grid_py.max_steps), r)
    rows.append(("swirl.envs gridworld, stepped from Rust (bridge)", n / t))

    for name in ("acrobot", "gridworld"):
        native = _swirl.NativeEnv(name)
        m = a.native_steps
        t = best(lambda: native.random_steps(m, 0), r)
        rows.append((f"native `{name}`, stepped in Rust", m / t))

    # Q-learning (1000 RBFs, the paper's car settings) end to end: learning
    # steps per second with a single one-episode evaluation at the end.
    ls = a.learn_steps
    t = best(lambda: swirl.train(acro, method="q", steps=ls, seed=0, eval_every=ls, eval_episodes=1,
                                        success=lambda obs, r, term, trunc, info: term), r)
    rows.append((f"Q-learning on Gymnasium Acrobot-v1 through the bridge ({ls} steps)", ls / t))
    t = best(lambda: swirl.train("acrobot", method="q", preset="paper", steps=ls, seed=0, eval_every=ls, eval_episodes=1), r)
    rows.append((f"Q-learning on native `acrobot` ({ls} steps)", ls / t))

    print(f"python {platform.python_version()}, gymnasium {gym.__version__}, numpy {np.__version__}")
    print("| environment, stepping | steps/s | µs/step |")
    print("|---|---:|---:|")
    for name, sps in rows:
        print(f"| {name} | {sps:,.0f} | {1e6 / sps:.2f} |")


if __name__ == "__main__":
    main()

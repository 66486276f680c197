"""Steps per second of the batched vector environment from Python.

    python crates/swirl-py/examples/bench_vector.py [--domain acrobot] [--steps 2000]

For N in --nums: ``gym.make_vec("swirl/DOMAIN-v0", num_envs=N)`` (N copies
stepped in Rust in one call per vector step), Gymnasium's ``SyncVectorEnv``
over N single swirl environments, and, on acrobot, ``SyncVectorEnv`` over
Gymnasium's own ``Acrobot-v1``; then the native single-environment Rust step
(``NativeEnv.random_steps``) for reference. Actions are uniformly random,
drawn before timing; each figure is the best of --repeats runs (env steps,
i.e. vector steps × N, per second of wall time).
"""
from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import swirl
from swirl import _swirl


def rate(vec, n: int, steps: int, repeats: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    acts = rng.integers(vec.single_action_space.n, size=(steps, n))
    best = 0.0
    for _ in range(repeats):
        vec.reset(seed=seed)
        t0 = time.perf_counter()
        for a in acts:
            vec.step(a)
        dt = time.perf_counter() - t0
        best = max(best, steps * n / dt)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--domain", default="acrobot")
    ap.add_argument("--nums", default="1,8,64,256")
    ap.add_argument("--steps", type=int, default=2000, help="vector steps per run")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    nums = [int(x) for x in a.nums.split(",")]
    print(f"domain {a.domain}; env steps per second (best of {a.repeats})")
    print(f"{'N':>5} {'make_vec (Rust)':>16} {'SyncVectorEnv swirl':>20} {'SyncVectorEnv Acrobot-v1':>25}")
    for n in nums:
        fast = rate(gym.make_vec(f"swirl/{a.domain}-v0", num_envs=n), n, a.steps, a.repeats)
        sync_steps = max(50, a.steps // max(1, n // 4))
        sync = rate(gym.vector.SyncVectorEnv([lambda: gym.make(f"swirl/{a.domain}-v0")] * n), n, sync_steps, a.repeats)
        gym_ref = ""
        if a.domain == "acrobot":
            ref = gym.vector.SyncVectorEnv([lambda: gym.make("Acrobot-v1")] * n)
            gym_ref = f"{rate(ref, n, max(20, sync_steps // 10), a.repeats):,.0f}"
        print(f"{n:>5} {fast:>16,.0f} {sync:>20,.0f} {gym_ref:>25}")
    native = _swirl.NativeEnv(a.domain)
    k = 2_000_000
    best = 0.0
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        native.random_steps(k, 0)
        best = max(best, k / (time.perf_counter() - t0))
    print(f"native single-env Rust step (NativeEnv.random_steps): {best:,.0f} steps/s")


if __name__ == "__main__":
    main()

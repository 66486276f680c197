#!/usr/bin/env python3
"""Side-by-side measurement for docs/PERFORMANCE.md.

The problem of `benches/benches/reward.rs`: MaxEnt-IRL on an open 11x10 grid
(110 states, actions N, S, E, W, border cells stay, slip 0.1), horizon 50,
200 fixed-step gradient steps theta += 0.002 * (f_emp - f_exp), features
[z_row, z_col, z_row^2, z_col^2] of the standardized (row, col), demonstration
statistics = the expected counts of a bowl reward at (8, 3) from a uniform start.

Each gradient step is one `imitation.algorithms.mce_irl.mce_partition_fh`
(soft backward pass) and one `mce_occupancy_measures` (forward pass), exactly
the work of one step of ours. `--impl numpy` runs our own vectorised numpy
version of the same two passes instead.

Note: `mce_occupancy_measures` returns horizon + 1 rows of visitation (the
state after the last action included); the counts here use the first
`horizon` rows, the states that earn reward, which is the convention of the
Rust code, so the final theta of both can be compared.

Usage: OPENBLAS_NUM_THREADS=1 python tools/bench_reward.py [--impl imitation|numpy] [--repeats 5]
(one BLAS thread: the Rust code is single-threaded)
"""
import argparse
import time
import types

import numpy as np
from scipy.special import logsumexp

ROWS, COLS, H, STEPS, LR, SLIP = 11, 10, 50, 200, 0.002, 0.1


def grid():
    ns = ROWS * COLS
    moves = [(-1, 0), (1, 0), (0, 1), (0, -1)]
    T = np.zeros((ns, 4, ns))
    for s in range(ns):
        for a in range(4):
            for m, (dr, dc) in enumerate(moves):
                p = SLIP / 4 + (1 - SLIP if m == a else 0)
                r, c = s // COLS + dr, s % COLS + dc
                n = s if (r < 0 or c < 0 or r >= ROWS or c >= COLS) else r * COLS + c
                T[s, a, n] += p
    obs = np.array([[s // COLS, s % COLS] for s in range(ns)], dtype=float)
    center, scale = obs.mean(0), obs.std(0)
    z = (obs - center) / scale
    phi = np.hstack([z, z**2])
    return T, phi, center, scale


def numpy_passes(env, reward):
    T, ns, na = env.transition_matrix, env.state_dim, env.action_dim
    V = np.zeros((H, ns))
    Q = np.zeros((H, ns, na))
    Q[H - 1] = reward[:, None]
    V[H - 1] = logsumexp(Q[H - 1], axis=1)
    for t in reversed(range(H - 1)):
        Q[t] = reward[:, None] + T @ V[t + 1]
        V[t] = logsumexp(Q[t], axis=1)
    pi = np.exp(Q - V[:, :, None])
    D = np.zeros((H, ns))
    D[0] = env.initial_state_dist
    for t in range(H - 1):
        D[t + 1] = np.einsum("s,sa,san->n", D[t], pi[t], T)
    return D.sum(0)


def imitation_passes(env, reward):
    from imitation.algorithms.mce_irl import mce_occupancy_measures, mce_partition_fh

    _, _, pi = mce_partition_fh(env, reward=reward)
    D, _ = mce_occupancy_measures(env, reward=reward, pi=pi)
    return D[:H].sum(0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impl", choices=["imitation", "numpy"], default="imitation")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    T, phi, center, scale = grid()
    ns = ROWS * COLS
    env = types.SimpleNamespace(
        horizon=H, state_dim=ns, action_dim=4, transition_matrix=T,
        initial_state_dist=np.full(ns, 1.0 / ns), reward_matrix=np.zeros(ns),
    )
    passes = imitation_passes if args.impl == "imitation" else numpy_passes
    goal, w = np.array([8.0, 3.0]), 0.8
    truth = np.concatenate([2 * w * (goal - center) / scale, [-w, -w]])
    emp = phi.T @ passes(env, phi @ truth)
    times, cpu = [], []
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        theta = np.zeros(4)
        for _ in range(STEPS):
            exp = phi.T @ passes(env, phi @ theta)
            theta = theta + LR * (emp - exp)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    grad = emp - phi.T @ passes(env, phi @ theta)
    print(f"impl={args.impl} 200 gradient steps: best {min(times)*1e3:.1f} ms, "
          f"median {sorted(times)[len(times)//2]*1e3:.1f} ms over {args.repeats} runs; "
          f"CPU time best {min(cpu)*1e3:.1f} ms")
    print("theta =", np.array2string(theta, precision=12, separator=", "))
    print("gap =", np.abs(grad).max() / H)
    print("empirical =", np.array2string(emp, precision=12, separator=", "))


if __name__ == "__main__":
    main()

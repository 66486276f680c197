#!/usr/bin/env python3
"""Side-by-side measurement of the Q-learning update loop in numpy.

The same loop as swirl-policy's (and RLPy's): TD(0) Q-learning, epsilon-greedy
(0.3), Boyan learning rate alpha0*(N0+1)/(N0+(episode+1)^1.1) divided by the L1
norm of the features, discount 0.9, no bootstrap on termination.

  tabular: the paper's GridWorld (10x7 map, 10% action noise, goals in order,
           step -0.001, goal +1, pit -1), table over (cell, action).
  rbf:     1000 Gaussian RBFs (centres uniform in the bounds, widths =
           range/25, normalized), over a 4-D bicycle-kinematics car in a
           3 x 2 m room (x, y, heading, speed), 9 actions, 200-step episodes.
           Features are computed for all centres with numpy, as RLPy does.

Usage: python tools/bench_policy.py [--steps-tabular N] [--steps-rbf N]
Prints learning steps per second of process CPU time.
"""
import argparse
import math
import time

import numpy as np

MAP = [
    "2001111",
    "0001111",
    "4001111",
    "0001111",
    "0001111",
    "0001111",
    "0040000",
    "0000000",
    "0000110",
    "0001110",
]
GOALS = [(7, 5), (1, 2)]
MOVES = [(-1, 0), (1, 0), (0, -1), (0, 1)]


def tabular(steps, seed=1):
    rng = np.random.default_rng(seed)
    rows, cols = len(MAP), len(MAP[0])
    grid = np.array([[int(c) for c in r] for r in MAP])
    q = np.zeros((rows * cols, 4))
    gamma, eps, a0, n0 = 0.9, 0.3, 0.1, 100.0
    max_steps = 2 * rows * cols
    episode, t = 0, 0
    r, c, stage = 0, 0, 0
    alpha = a0
    # Pre-draw random numbers in blocks, as a careful numpy user would.
    block = 65536
    u = rng.random((block, 3))
    k = 0
    for _ in range(steps):
        if k == block:
            u = rng.random((block, 3))
            k = 0
        s = r * cols + c
        if u[k, 0] < eps:
            a = int(u[k, 1] * 4)
        else:
            a = int(np.argmax(q[s]))
        b = int(u[k, 1] * 4) if u[k, 2] < 0.1 else a
        k += 1
        nr, nc = r + MOVES[b][0], c + MOVES[b][1]
        if not (0 <= nr < rows and 0 <= nc < cols) or grid[nr, nc] == 1:
            nr, nc = r, c
        t += 1
        rew, term = -0.001, False
        if grid[nr, nc] == 4:
            rew, term = -1.0, True
        elif (nr, nc) == GOALS[stage]:
            rew = 1.0
            stage += 1
            term = stage == len(GOALS)
        s2 = nr * cols + nc
        target = rew if term else rew + gamma * q[s2].max()
        q[s, a] += alpha * (target - q[s, a])
        if term or t >= max_steps:
            episode += 1
            alpha = a0 * (n0 + 1) / (n0 + (episode + 1) ** 1.1)
            r, c, stage, t = 0, 0, 0, 0
        else:
            r, c = nr, nc
    return q


BOUNDS = np.array([[-1.5, 1.5], [-1.0, 1.0], [-math.pi, math.pi], [-0.3, 0.3]])


def car_step(s, a, rng):
    accel = (a // 3 - 1) * 0.1
    steer = (a % 3 - 1) * math.pi / 6
    if rng.random() < 0.1:
        steer += math.radians(5) * (1 if rng.random() < 0.5 else -1)
    x, y, h, v = s
    dt, length = 0.3, 0.3
    v = min(max(v + accel * dt, -0.3), 0.3)
    x += v * math.cos(h) * dt
    y += v * math.sin(h) * dt
    h += v / length * math.tan(steer) * dt
    h = (h + math.pi) % (2 * math.pi) - math.pi
    crashed = abs(x) > 1.5 or abs(y) > 1.0
    return np.array([x, y, h, v]), crashed


def rbf(steps, seed=1, n_centres=1000):
    rng = np.random.default_rng(seed)
    lo, hi = BOUNDS[:, 0], BOUNDS[:, 1]
    centres = lo + rng.random((n_centres, 4)) * (hi - lo)
    inv_w = 25.0 / (hi - lo)
    na = 9
    w = np.zeros((n_centres, na))
    gamma, eps, a0, n0 = 0.9, 0.3, 0.7, 700.0

    def phi(s):
        z = (s - centres) * inv_w
        f = np.exp(-0.5 * np.einsum("ij,ij->i", z, z))
        tot = f.sum()
        return f / tot if tot > 0 else f

    episode, t = 0, 0
    s = np.array([0.0, 0.5, 0.0, 0.0])
    f = phi(s)
    alpha = a0
    for _ in range(steps):
        qs = f @ w
        a = int(rng.integers(na)) if rng.random() < eps else int(np.argmax(qs))
        s2, crashed = car_step(s, a, rng)
        t += 1
        rew = 1.0 if (abs(s2[0]) < 0.1 and abs(s2[1] + 0.6) < 0.1 and abs(s2[3]) < 0.01) else 0.0
        term = crashed or rew > 0
        f2 = phi(s2)
        target = rew if term else rew + gamma * (f2 @ w).max()
        l1 = np.abs(f).sum()
        if l1 > 0:
            w[:, a] += (alpha / l1) * (target - qs[a]) * f
        if term or t >= 200:
            episode += 1
            alpha = a0 * (n0 + 1) / (n0 + (episode + 1) ** 1.1)
            t = 0
            s = np.array([rng.uniform(-1, 1), rng.uniform(0.2, 0.8), 0.0, 0.0])
            f = phi(s)
        else:
            s, f = s2, f2
    return w


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps-tabular", type=int, default=300_000)
    ap.add_argument("--steps-rbf", type=int, default=30_000)
    args = ap.parse_args()
    print(f"numpy {np.__version__}")
    for name, fn, n in [("tabular-gridworld", tabular, args.steps_tabular), ("rbf1000-car", rbf, args.steps_rbf)]:
        t0 = time.process_time()
        fn(n)
        dt = time.process_time() - t0
        print(f"{name}: {n} steps in {dt:.2f} s cpu -> {n / dt:,.0f} steps/s")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reference transitions of Gymnasium's Acrobot-v1 for the swirl-envs tests.

Writes fixtures/acrobot/transitions.csv (single steps from varied states:
uniform over the state box, exactly at the velocity limits, beyond them so
that the clip acts, near the hanging rest and near upright; actions mixed)
and fixtures/acrobot/trajectories.csv (100-step trajectories from
Gymnasium's own seeded resets under mixed action sequences).

Usage (from the repository root, in a venv with gymnasium and numpy):
    python tools/make_acrobot_fixture.py
Numbers are written with repr(), which round-trips float64 exactly.
"""
import csv
import os
import sys

import gymnasium
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "acrobot")
PI = np.pi
V1, V2 = 4 * PI, 9 * PI


def states(rng):
    out = []
    for _ in range(600):  # uniform over the state box
        out.append([rng.uniform(-PI, PI), rng.uniform(-PI, PI), rng.uniform(-V1, V1), rng.uniform(-V2, V2)])
    for _ in range(200):  # exactly at one or both velocity limits
        s = [rng.uniform(-PI, PI), rng.uniform(-PI, PI), rng.uniform(-V1, V1), rng.uniform(-V2, V2)]
        k = rng.integers(0, 3)
        if k in (0, 2):
            s[2] = V1 * rng.choice([-1.0, 1.0])
        if k in (1, 2):
            s[3] = V2 * rng.choice([-1.0, 1.0])
        out.append(s)
    for _ in range(100):  # fast states whose next step clips
        out.append([rng.uniform(-PI, PI), rng.uniform(-PI, PI), rng.choice([-1, 1]) * rng.uniform(0.9 * V1, V1),
                    rng.choice([-1, 1]) * rng.uniform(0.9 * V2, V2)])
    for _ in range(200):  # near the hanging rest (where episodes start)
        out.append(list(rng.uniform(-0.1, 0.1, size=4)))
    for _ in range(100):  # near upright
        out.append([PI + rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-2, 2)])
    for s in out:
        s[0] = (s[0] + PI) % (2 * PI) - PI
    return out


def main():
    os.makedirs(OUT, exist_ok=True)
    env = gymnasium.make("Acrobot-v1").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(20240613)
    with open(os.path.join(OUT, "transitions.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["theta1", "theta2", "dtheta1", "dtheta2", "action",
                    "next_theta1", "next_theta2", "next_dtheta1", "next_dtheta2", "terminated"])
        for s in states(rng):
            a = int(rng.integers(0, 3))
            env.state = np.array(s, dtype=np.float64)
            _, _, term, _, _ = env.step(a)
            ns = env.state
            w.writerow([repr(float(x)) for x in s] + [a] + [repr(float(x)) for x in ns] + [int(term)])
    with open(os.path.join(OUT, "trajectories.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["traj", "t", "theta1", "theta2", "dtheta1", "dtheta2", "action", "terminated"])
        for k in range(8):
            env.reset(seed=100 + k)
            if k % 4 == 0:
                acts = rng.integers(0, 3, size=100)
            elif k % 4 == 1:  # bang-bang swings
                acts = np.array([2 if (t // 8) % 2 == 0 else 0 for t in range(100)])
            elif k % 4 == 2:
                acts = np.full(100, 2)
            else:  # energy pumping on the sign of dtheta1
                acts = None
            term = 0
            for t in range(101):
                s = [float(x) for x in env.state]
                if t == 100:
                    a = ""
                elif acts is None:
                    a = 2 if s[2] >= 0 else 0
                else:
                    a = int(acts[t])
                w.writerow([k, t] + [repr(x) for x in s] + [a, term])
                if t < 100:
                    _, _, te, _, _ = env.step(a)
                    term = int(te)
    print("wrote", OUT, file=sys.stderr)


if __name__ == "__main__":
    main()

"""Stable-Baselines3's DQN as SWIRL's Phase III, through `swirl.wrappers.Swirl`.

The paper's future work: "the Q-Learning step could be replaced with ...".
On the built-in GridWorld (two goals in order; the observation is the cell
alone, so a stationary policy cannot know which goal is next):

1. Phases I and II on the committed demonstrations
   (`fixtures/demos/gridworld`, GridWorld's Phase I settings, MaxEnt-IRL on
   the grid's model, as `swirl experiment gridworld` runs them).
2. DQN on the plain environment, and DQN on the environment wrapped by
   `swirl.wrappers.Swirl(env, rewards, mode="shaping")` (stage vector
   appended, learned rewards as potential-based shaping of the true
   reward), with the same hyperparameters, budget and seeds.
3. Every `--eval-every` steps, 10 greedy episodes of each: mean true return
   and success (both goals in order).

The settings are fixed here before the run: SB3's DQN defaults except
gamma 0.9 (the grid settings' discount), learning_starts 1000,
exploration_fraction 0.3, target_update_interval 1000; 50,000 steps,
evaluated every 5,000;
seeds 0, 1, 2. Not a CI test (PyTorch is a large install).

    pip install stable-baselines3   # with torch
    python crates/swirl-py/examples/sb3_dqn.py [--steps 50000] [--seeds 3]

Writes curves (arm,seed,step,mean_return,success_rate), a summary and an
SVG of the mean success curves to --out (default docs/python/).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import DQN

import swirl

REPO = Path(__file__).resolve().parents[3]


def evaluate(model, make_env, episodes, seed):
    env = make_env()
    ret, succ = [], []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        total, done, info = 0.0, False, {}
        while not done:
            a, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(int(a))
            total += float(info.get("true_reward", r))
            done = term or trunc
        ret.append(total)
        succ.append(1.0 if info.get("success", False) else 0.0)
    return float(np.mean(ret)), float(np.mean(succ))


def svg(curves, path):
    w, h, pad = 640, 360, 50
    steps = sorted({s for arm in curves.values() for s in arm})
    xmax = max(steps)
    colors = {"dqn": "#d62728", "dqn+swirl": "#1f77b4"}
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<line x1="{pad}" y1="{h-pad}" x2="{w-pad}" y2="{h-pad}" stroke="black"/>',
           f'<line x1="{pad}" y1="{pad}" x2="{pad}" y2="{h-pad}" stroke="black"/>',
           f'<text x="{w/2}" y="{h-12}" text-anchor="middle">learning steps</text>',
           f'<text x="14" y="{h/2}" transform="rotate(-90 14 {h/2})" text-anchor="middle">success rate (mean over seeds)</text>',
           f'<text x="{w/2}" y="24" text-anchor="middle">GridWorld: SB3 DQN, plain and through swirl.wrappers.Swirl</text>']
    for v in (0.0, 0.5, 1.0):
        y = h - pad - v * (h - 2 * pad)
        out.append(f'<text x="{pad-6}" y="{y+4}" text-anchor="end">{v:.1f}</text>')
    for s in (0, xmax // 2, xmax):
        x = pad + s / xmax * (w - 2 * pad)
        out.append(f'<text x="{x}" y="{h-pad+16}" text-anchor="middle">{s}</text>')
    for i, (arm, pts) in enumerate(curves.items()):
        xs = sorted(pts)
        poly = " ".join(f"{pad + s / xmax * (w - 2 * pad):.1f},{h - pad - pts[s] * (h - 2 * pad):.1f}" for s in xs)
        out.append(f'<polyline points="{poly}" fill="none" stroke="{colors[arm]}" stroke-width="2"/>')
        out.append(f'<text x="{w-pad-120}" y="{pad+16*i+10}" fill="{colors[arm]}">{arm}</text>')
    out.append("</svg>")
    path.write_text("\n".join(out) + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--eval-every", type=int, default=5_000)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "python")
    a = ap.parse_args()
    torch.set_num_threads(1)

    states, _, cols, sources = swirl.read_demos(REPO / "fixtures" / "demos" / "gridworld")
    seg = swirl.segment(states, columns=cols, sources=sources, preset="gridworld")
    rewards = swirl.learn_rewards(states, seg, model="gridworld", preset="gridworld", columns=cols)
    arms = {
        "dqn": lambda: swirl.envs.make("gridworld"),
        "dqn+swirl": lambda: swirl.wrappers.Swirl(swirl.envs.make("gridworld"), rewards, mode="shaping"),
    }
    rows, summary = [], {"regions": len(seg), "steps": a.steps, "seeds": a.seeds, "arms": {}}
    t0 = time.time()
    for arm, make_env in arms.items():
        finals, maxes = [], []
        for seed in range(a.seeds):
            env = make_env()
            model = DQN("MlpPolicy", env, gamma=0.9, learning_starts=1000,
                        exploration_fraction=0.3, target_update_interval=1000,
                        seed=seed, device="cpu", verbose=0)
            done_steps = 0
            curve = []
            while done_steps < a.steps:
                model.learn(a.eval_every, reset_num_timesteps=False)
                done_steps += a.eval_every
                r, s = evaluate(model, make_env, 10, 10_000 + 100 * seed)
                curve.append((done_steps, r, s))
                rows.append(f"{arm},{seed},{done_steps},{r:.6f},{s:.3f}")
            finals.append(curve[-1][2])
            maxes.append(max(c[1] for c in curve))
        summary["arms"][arm] = {"final_success": finals, "max_return": maxes,
                                "mean_final_success": float(np.mean(finals)),
                                "mean_max_return": float(np.mean(maxes))}
    summary["seconds"] = round(time.time() - t0, 1)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "sb3-dqn-gridworld-curves.csv").write_text("arm,seed,step,mean_return,success_rate\n" + "\n".join(rows) + "\n")
    (a.out / "sb3-dqn-gridworld-summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    mean = {}
    for line in rows:
        arm, seed, step, r, s = line.split(",")
        mean.setdefault(arm, {}).setdefault(int(step), []).append(float(s))
    svg({arm: {k: float(np.mean(v)) for k, v in d.items()} for arm, d in mean.items()},
        a.out / "sb3-dqn-gridworld-success.svg")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()

"""SWIRL through the Gymnasium bridge on Gymnasium's own Acrobot-v1.

1. A plain Q-learning policy (the "expert") is trained on Acrobot-v1 with
   the package (RBF Q-learning, stepped through Python).
2. Demonstrations are sampled from it: greedy episodes from fixed seeds,
   keeping the first N that reach the goal.
3. SWIRL (Phase I and the model-free quadratic Phase II on those
   demonstrations, then Q-learning on the augmented state with the rewards
   as potential-based shaping) and plain Q-learning are trained with the
   same budget, schedule and seeds, both with the settings of the
   repository's `acrobot` experiment (`preset="acrobot"`), fixed before
   the run (docs/PYTHON.md gives the protocol).

Writes the curves (method,seed,step,mean_return,success_rate) and a
summary to --out (default docs/python/). Usage:

    python crates/swirl-py/examples/acrobot_swirl.py [--steps 50000] [--seeds 3]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import swirl

REPO = Path(__file__).resolve().parents[3]


def REACHED(obs, reward, terminated, truncated, info):
    """Acrobot-v1's success: it terminates exactly when the tip reaches the goal height."""
    return terminated


def rollout(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    states = [np.asarray(obs, dtype=np.float64)]
    while True:
        a = policy.act(np.asarray(obs, dtype=np.float64))
        obs, r, term, trunc, _ = env.step(a)
        if term or trunc:
            return np.array(states), term
        states.append(np.asarray(obs, dtype=np.float64))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--expert-steps", type=int, default=20_000)
    ap.add_argument("--demos", type=int, default=10)
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "python")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    env = gym.make("Acrobot-v1")

    t0 = time.perf_counter()
    expert, ecurve = swirl.train(env, method="q", preset="acrobot", steps=a.expert_steps, seed=0,
                                 eval_every=a.expert_steps // 5, eval_episodes=a.eval_episodes,
                                 success=REACHED)
    t_expert = time.perf_counter() - t0
    print(f"expert: {ecurve} in {t_expert:.1f}s")

    demos, tried = [], 0
    for seed in range(10_000, 10_500):
        tried += 1
        states, reached = rollout(env, expert, seed)
        if reached:
            demos.append(states)
        if len(demos) == a.demos:
            break
    lengths = [len(d) for d in demos]
    print(f"{len(demos)} demonstrations from {tried} greedy episodes, lengths {lengths}")
    if len(demos) < 2:
        raise SystemExit("the expert reached the goal too rarely to give demonstrations")

    rows, summary = [], {"expert": {"steps": a.expert_steps, "final_success": ecurve.final_success(),
                                    "max": ecurve.max(), "seconds": round(t_expert, 1)},
                         "demos": {"n": len(demos), "tried": tried, "lengths": lengths},
                         "budget": {"steps": a.steps, "eval_every": a.steps // 20,
                                    "eval_episodes": a.eval_episodes}, "runs": []}
    for method in ("swirl", "q"):
        for seed in range(a.seeds):
            kw = dict(demos=demos) if method == "swirl" else {}
            t = time.perf_counter()
            pol, curve = swirl.train(env, method=method, preset="acrobot", steps=a.steps, seed=seed,
                                     eval_every=a.steps // 20, eval_episodes=a.eval_episodes,
                                     success=REACHED, **kw)
            dt = time.perf_counter() - t
            regions = len(pol.segmentation) if pol.segmentation is not None else 0
            print(f"{method} seed {seed}: {curve}, {regions} regions, {dt:.1f}s")
            for s, m, sr in zip(curve.steps, curve.mean_return, curve.success_rate):
                rows.append(f"{method},{seed},{s},{m},{sr}")
            summary["runs"].append({"method": method, "seed": seed, "auc": curve.auc(), "max": curve.max(),
                                    "final_success": curve.final_success(),
                                    "final_return": float(curve.mean_return[-1]),
                                    "regions": regions, "seconds": round(dt, 1)})
    (a.out / "acrobot-v1-curves.csv").write_text("method,seed,step,mean_return,success_rate\n" + "\n".join(rows) + "\n")
    (a.out / "acrobot-v1-summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    for method in ("swirl", "q"):
        runs = [r for r in summary["runs"] if r["method"] == method]
        print(f"{method}: AUC {np.mean([r['auc'] for r in runs]):.1f}, "
              f"final return {np.mean([r['final_return'] for r in runs]):.1f}, "
              f"final success {np.mean([r['final_success'] for r in runs]):.2f} over {len(runs)} seeds")


if __name__ == "__main__":
    main()

"""Stable-Baselines3's DQN as SWIRL's Phase III, through `swirl.wrappers.Swirl`.

On a built-in domain (--domain): GridWorld (two goals in order; the
observation is the cell alone, so a stationary policy cannot know which
goal is next) or PP-FO (parallel parking, fully observed, a continuous
state):

1. Phases I and II on the committed demonstrations
   (`fixtures/demos/DOMAIN`, the domain's Phase I settings, MaxEnt-IRL on
   the domain's model, as `swirl train DOMAIN --method swirl` runs them).
2. Settings chosen on the plain arm only: each candidate in CANDIDATES (DQN
   settings and an observation encoding: the cell's two coordinates, or
   the cell one-hot) trains DQN on the plain `gym.make("swirl/DOMAIN-v0")` with the
   development seed (--dev-seed, not an evaluation seed); the candidate
   with the highest plain-arm AUC (mean greedy true return summed over the
   evaluation points) is kept. The wrapped arm never takes part in the
   choice.
3. With those settings, unchanged: DQN on the plain environment, and DQN on
   `Swirl(env, rewards, mode="shaping", discount=gamma)` (stage vector
   appended, learned rewards as potential-based shaping of the true reward
   at the learner's own discount), seeds 0 .. --seeds - 1.
4. Every --eval-every steps, --eval-episodes greedy episodes of each
   (`deterministic=True`) on the true reward: mean return and success
   (`info["is_success"]`: both goals in order).

    pip install stable-baselines3   # with torch
    python crates/swirl-py/examples/sb3_dqn.py [--domain gridworld] [--steps 50000] [--seeds 5] [--jobs 2]

Writes to --out (default docs/python/): the curves
(phase,arm,candidate,seed,step,mean_return,success_rate), a summary with
the per-point mean success and its 95% t-interval over seeds, and an SVG of
the success curves with those intervals.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DQN

import swirl
import swirl.wrappers

REPO = Path(__file__).resolve().parents[3]

#: The settings the plain arm chooses between (SB3's DQN defaults for
#: everything not named). "small-grid": the defaults with the grid's
#: discount and a slower exploration decay; "zoo-cartpole": RL Zoo's
#: published DQN settings for CartPole-v1, a small discrete task.
#: "small-grid-onehot": "small-grid" with the cell given to the network
#: as a one-hot vector instead of its two integer coordinates (`OneHotCell`,
#: the same encoding on both arms; the wrapped arm's stage vector follows
#: it). Each candidate is (DQN settings, observation encoding).
SMALL_GRID = dict(gamma=0.9, learning_starts=1000, exploration_fraction=0.3, target_update_interval=1000)
CANDIDATES = {
    "small-grid": (SMALL_GRID, "raw"),
    "zoo-cartpole": (
        dict(
            gamma=0.99, learning_rate=2.3e-3, batch_size=64, buffer_size=100_000, learning_starts=1000,
            target_update_interval=10, train_freq=256, gradient_steps=128, exploration_fraction=0.16,
            exploration_final_eps=0.04, policy_kwargs=dict(net_arch=[256, 256]),
        ),
        "raw",
    ),
    "small-grid-onehot": (SMALL_GRID, "onehot"),
    # A diagnostic, outside every domain's default list (run it with
    # --candidates): "small-grid-onehot" exploring longer and more.
    "small-grid-onehot-explore": (
        dict(SMALL_GRID, exploration_fraction=0.6, exploration_final_eps=0.1), "onehot"),
    # A diagnostic too: one one-hot vector over (cell, sub-goals reached),
    # as a table per stage would see it. Without a stage vector (the plain
    # arm) it is "small-grid-onehot" exactly.
    "small-grid-onehot-joint": (SMALL_GRID, "onehot-joint"),
}
#: The candidates of each domain: the one-hot encoding is GridWorld's cells.
DOMAIN_CANDIDATES = {
    "gridworld": ["small-grid", "zoo-cartpole", "small-grid-onehot"],
    "pp-fo": ["small-grid", "zoo-cartpole"],
}


class OneHotCell(gym.ObservationWrapper):
    """The first two observation components (GridWorld's integer cell
    coordinates, within the observation bounds) as one one-hot vector over
    the cells; any further components (the wrapper's stage vector) kept.
    With `joint`, one one-hot vector over (cell, number of sub-goals
    reached) instead, the stage vector folded in."""

    def __init__(self, env, joint=False):
        super().__init__(env)
        space = env.observation_space
        self.lo = space.low[:2].astype(int)
        self.shape = (space.high[:2].astype(int) - self.lo + 1)
        self.cells = int(np.prod(self.shape))
        self.joint = joint
        self.stages = space.shape[0] - 2 + 1 if joint else 1
        n = self.cells * self.stages
        low = np.zeros(n) if joint else np.concatenate([np.zeros(n), space.low[2:]])
        high = np.ones(n) if joint else np.concatenate([np.ones(n), space.high[2:]])
        self.observation_space = gym.spaces.Box(low=low, high=high, dtype=np.float64)

    def observation(self, obs):
        x, y = (np.rint(obs[:2]).astype(int) - self.lo)
        cell = x * self.shape[1] + y
        one = np.zeros(self.cells * self.stages)
        if self.joint:
            one[cell * self.stages + int(round(float(np.sum(obs[2:]))))] = 1.0
            return one
        one[cell] = 1.0
        return np.concatenate([one, obs[2:]])


def make_env(domain, arm, encoding, rewards, gamma):
    """One environment of an arm: plain or through `swirl.wrappers.Swirl`,
    then the candidate's observation encoding."""
    env = gym.make(f"swirl/{domain}-v0")
    if arm == "dqn+swirl":
        env = swirl.wrappers.Swirl(env, rewards, mode="shaping", discount=gamma)
    if encoding == "raw":
        return env
    return OneHotCell(env, joint=encoding == "onehot-joint")

# t quantiles (0.975) for 1..10 degrees of freedom.
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228]


def interval(xs):
    """Mean and 95% t-interval over seeds (clipped to [0, 1] for rates)."""
    x = np.asarray(xs, dtype=float)
    m = float(x.mean())
    if len(x) < 2:
        return m, m, m
    h = T975[min(len(x) - 1, len(T975)) - 1] * float(x.std(ddof=1)) / math.sqrt(len(x))
    return m, max(0.0, m - h), min(1.0, m + h)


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
        succ.append(1.0 if info["is_success"] else 0.0)
    return float(np.mean(ret)), float(np.mean(succ))


def run(job):
    """One learning run: `job` is (domain, arm, candidate, seed, steps,
    eval_every, episodes, rewards). Top-level and picklable, for the process
    pool."""
    domain, arm, candidate, seed, steps, eval_every, episodes, rewards = job
    torch.set_num_threads(1)
    settings, encoding = CANDIDATES[candidate]
    env = lambda: make_env(domain, arm, encoding, rewards, settings["gamma"])  # noqa: E731
    model = DQN("MlpPolicy", env(), seed=seed, device="cpu", verbose=0, **settings)
    done, curve = 0, []
    while done < steps:
        model.learn(eval_every, reset_num_timesteps=False)
        done += eval_every
        r, s = evaluate(model, env, episodes, 10_000 + 100 * seed)
        curve.append((done, r, s))
    return curve


def run_all(jobs, workers):
    """Every job's curve, in job order (each run is seeded: the same
    curves for any number of workers)."""
    if workers <= 1:
        return [run(j) for j in jobs]
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        return pool.map(run, jobs, chunksize=1)


def svg(stats, path, title):
    w, h, pad = 640, 360, 50
    steps = sorted({s for arm in stats.values() for s in arm})
    xmax = max(steps)
    colors = {"dqn": "#d62728", "dqn+swirl": "#1f77b4"}
    X = lambda s: pad + s / xmax * (w - 2 * pad)  # noqa: E731
    Y = lambda v: h - pad - v * (h - 2 * pad)  # noqa: E731
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<line x1="{pad}" y1="{h-pad}" x2="{w-pad}" y2="{h-pad}" stroke="black"/>',
           f'<line x1="{pad}" y1="{pad}" x2="{pad}" y2="{h-pad}" stroke="black"/>',
           f'<text x="{w/2}" y="{h-12}" text-anchor="middle">learning steps</text>',
           f'<text x="14" y="{h/2}" transform="rotate(-90 14 {h/2})" text-anchor="middle">greedy success rate</text>',
           f'<text x="{w/2}" y="24" text-anchor="middle">{title}</text>']
    for v in (0.0, 0.5, 1.0):
        out.append(f'<text x="{pad-6}" y="{Y(v)+4}" text-anchor="end">{v:.1f}</text>')
    for s in (0, xmax // 2, xmax):
        out.append(f'<text x="{X(s)}" y="{h-pad+16}" text-anchor="middle">{s}</text>')
    for i, (arm, pts) in enumerate(stats.items()):
        xs = sorted(pts)
        band = [f"{X(s):.1f},{Y(pts[s][2]):.1f}" for s in xs] + [f"{X(s):.1f},{Y(pts[s][1]):.1f}" for s in reversed(xs)]
        out.append(f'<polygon points="{" ".join(band)}" fill="{colors[arm]}" fill-opacity="0.18" stroke="none"/>')
        line = " ".join(f"{X(s):.1f},{Y(pts[s][0]):.1f}" for s in xs)
        out.append(f'<polyline points="{line}" fill="none" stroke="{colors[arm]}" stroke-width="2"/>')
        out.append(f'<text x="{w-pad-170}" y="{pad+16*i+10}" fill="{colors[arm]}">{arm} (mean, 95% t-interval)</text>')
    out.append("</svg>")
    path.write_text("\n".join(out) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--domain", choices=sorted(DOMAIN_CANDIDATES), default="gridworld")
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--eval-every", type=int, default=5_000)
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=0, help="the comparison's seeds are FIRST .. FIRST + SEEDS - 1")
    ap.add_argument("--dev-seed", type=int, default=100)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "python")
    ap.add_argument("--jobs", type=int, default=1, help="learning runs in parallel (processes)")
    ap.add_argument("--candidates", help="comma-separated candidates instead of the domain's list")
    a = ap.parse_args()
    torch.set_num_threads(1)

    d = a.domain
    states, _, cols, sources = swirl.read_demos(REPO / "fixtures" / "demos" / d)
    seg = swirl.segment(states, columns=cols, sources=sources, preset=d)
    rewards = swirl.learn_rewards(states, seg, model=d, preset=d, columns=cols)
    candidates = a.candidates.split(",") if a.candidates else DOMAIN_CANDIDATES[d]
    unknown = [c for c in candidates if c not in CANDIDATES]
    if unknown:
        ap.error(f"unknown candidates {unknown}; known: {sorted(CANDIDATES)}")
    rows = []
    t0 = time.time()
    job = lambda arm, name, seed: (d, arm, name, seed, a.steps, a.eval_every, a.eval_episodes, rewards)  # noqa: E731

    # Step 2: the plain arm chooses the settings.
    auc = {}
    curves = run_all([job("dqn", name, a.dev_seed) for name in candidates], a.jobs)
    for name, curve in zip(candidates, curves):
        auc[name] = sum(r for _, r, _ in curve)
        rows += [f"select,dqn,{name},{a.dev_seed},{s},{r:.6f},{p:.3f}" for s, r, p in curve]
    chosen = max(candidates, key=lambda n: auc[n])

    # Step 3: both arms with the chosen settings.
    arms = ["dqn", "dqn+swirl"]
    jobs = [(arm, seed) for arm in arms for seed in range(a.first_seed, a.first_seed + a.seeds)]
    curves = run_all([job(arm, chosen, seed) for arm, seed in jobs], a.jobs)
    per = {arm: {} for arm in arms}
    finals = {arm: [] for arm in arms}
    for (arm, seed), curve in zip(jobs, curves):
        for s, r, p in curve:
            rows.append(f"compare,{arm},{chosen},{seed},{s},{r:.6f},{p:.3f}")
            per[arm].setdefault(s, []).append(p)
        finals[arm].append(curve[-1][2])
    stats = {arm: {s: interval(v) for s, v in d.items()} for arm, d in per.items()}
    summary = {
        "domain": d,
        "regions": len(seg),
        "steps": a.steps,
        "eval_every": a.eval_every,
        "eval_episodes": a.eval_episodes,
        "seeds": a.seeds,
        "first_seed": a.first_seed,
        "selection": {"dev_seed": a.dev_seed, "plain_auc": auc, "chosen": chosen,
                      "encoding": CANDIDATES[chosen][1]},
        "arms": {
            arm: {
                "final_success": finals[arm],
                "seeds_reaching_both_goals_at_the_end": int(sum(f > 0 for f in finals[arm])),
                "success_mean_ci95": {str(s): list(v) for s, v in stats[arm].items()},
            }
            for arm in arms
        },
        "seconds": round(time.time() - t0, 1),
        "versions": {"swirl": swirl.__version__, "torch": torch.__version__,
                     "stable_baselines3": __import__("stable_baselines3").__version__},
    }
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"sb3-dqn-{d}-curves.csv").write_text(
        "phase,arm,candidate,seed,step,mean_return,success_rate\n" + "\n".join(rows) + "\n")
    (a.out / f"sb3-dqn-{d}-summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    svg(stats, a.out / f"sb3-dqn-{d}-success.svg",
        f"{d}, SB3 DQN ({chosen}), {a.seeds} seeds: plain and through swirl.wrappers.Swirl")
    print(json.dumps({k: summary[k] for k in ("selection", "seconds")}, indent=2))
    for arm in arms:
        print(arm, "final success per seed:", finals[arm])


if __name__ == "__main__":
    main()

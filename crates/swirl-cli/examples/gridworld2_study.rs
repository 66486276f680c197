//! Why SWIRL's final success on GridWorld-2 is what it is: one cause at a
//! time. A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example gridworld2_study [-- gridworld]
//! ```
//!
//! On the committed map and demonstrations of `gridworld2` (or `gridworld`
//! for reference), with `envs/gridworld2.ron`'s settings (tabular, α₀ 0.1,
//! N₀ 100, ε 0.3, γ 0.9, shaping, default Phase I and Phase II, 150,000
//! steps, 20 evaluations of 10 greedy episodes, the experiment's unit seeds
//! for base seed 2017), prints:
//! - the ceiling: the highest success probability within the 2·rows·cols
//!   cap of any policy that knows the hidden stage (finite-horizon dynamic
//!   programming over (cell, goals reached)), and the success probability
//!   of the γ = 0.9 optimal such policy (the one Q-learning converges to);
//! - SWIRL-MB and SWIRL-MF with Phase I's regions (the shipped pipeline;
//!   it repeats `swirl experiment`), then with one change per row: oracle
//!   regions (one at each goal cell), twice the budget, and Phase I's
//!   regions with one of them left out.
use rayon::prelude::*;
use std::sync::Arc;
use swirl_core::{
    Demonstration, EllipsoidRegion, PolicyLearner, PolicyTask, RewardLearner, RewardSeq,
    Segmentation, Segmenter, TrainBudget, Trajectory, as_dyn, seed,
};
use swirl_envs::grid::Cell;
use swirl_envs::{DomainConfig, GridMap};
use swirl_policy::{QLearner, QParams, Representation, RewardMode};
use swirl_reward::{MaxEntLearner, MaxEntParams, QuadraticLearner, QuadraticParams};
use swirl_segment::TscSegmenter;

const SEEDS: usize = 10;
const BASE_SEED: u64 = 2017;

fn unit_seed(base: u64, method: &str, seed_index: usize, point: usize) -> u64 {
    seed::derive(
        seed::derive(seed::derive_str(base, method), seed_index as u64),
        point as u64,
    )
}

/// Transition probabilities of the grid's action noise: (next cell, p).
fn moves(m: &GridMap, noise: f64, r: usize, c: usize, a: usize) -> Vec<((usize, usize), f64)> {
    let mut out: Vec<((usize, usize), f64)> = vec![];
    for b in 0..4 {
        let p = if b == a { 1.0 - noise } else { 0.0 } + noise / 4.0;
        let n = m.next(r, c, b);
        match out.iter_mut().find(|(x, _)| *x == n) {
            Some(e) => e.1 += p,
            None => out.push((n, p)),
        }
    }
    out
}

/// (best success probability within the cap, success probability of the
/// γ-optimal stage-aware policy).
fn ceiling(m: &GridMap, noise: f64, gamma: f64) -> (f64, f64) {
    let (rows, cols, k) = (m.rows, m.cols, m.goals.len());
    let cap = 2 * rows * cols;
    let idx = |r: usize, c: usize, s: usize| (s * rows + r) * cols + c;
    let n = rows * cols * k;
    // Successor of entering (r, c) at stage s: None = terminal (pit or success).
    let enter = |r: usize, c: usize, s: usize| -> (Option<usize>, f64, bool) {
        if m.cell(r, c) == Cell::Pit {
            return (None, -1.0, false);
        }
        if m.goals[s] == (r, c) {
            return if s + 1 == k {
                (None, 1.0, true)
            } else {
                (Some(idx(r, c, s + 1)), 1.0, false)
            };
        }
        (Some(idx(r, c, s)), -0.001, false)
    };
    let cells: Vec<(usize, usize, usize)> = (0..k)
        .flat_map(|s| (0..rows).flat_map(move |r| (0..cols).map(move |c| (r, c, s))))
        .filter(|&(r, c, _)| m.cell(r, c) == Cell::Empty)
        .collect();
    // Finite-horizon success maximization.
    let mut v = vec![0.0; n];
    for _ in 0..cap {
        let mut w = vec![0.0; n];
        for &(r, c, s) in &cells {
            w[idx(r, c, s)] = (0..4)
                .map(|a| {
                    moves(m, noise, r, c, a)
                        .iter()
                        .map(|&((nr, nc), p)| {
                            let (nx, _, win) = enter(nr, nc, s);
                            p * if win { 1.0 } else { nx.map_or(0.0, |j| v[j]) }
                        })
                        .sum::<f64>()
                })
                .fold(0.0, f64::max);
        }
        v = w;
    }
    let best = v[idx(m.start.0, m.start.1, 0)];
    // Discounted value iteration, then the greedy policy's success probability.
    let mut q = vec![0.0; n];
    for _ in 0..2000 {
        let mut w = vec![0.0; n];
        for &(r, c, s) in &cells {
            w[idx(r, c, s)] = (0..4)
                .map(|a| {
                    moves(m, noise, r, c, a)
                        .iter()
                        .map(|&((nr, nc), p)| {
                            let (nx, rew, _) = enter(nr, nc, s);
                            p * (rew + gamma * nx.map_or(0.0, |j| q[j]))
                        })
                        .sum::<f64>()
                })
                .fold(f64::NEG_INFINITY, f64::max);
        }
        q = w;
    }
    let greedy = |r: usize, c: usize, s: usize| -> usize {
        let val = |a: usize| {
            moves(m, noise, r, c, a)
                .iter()
                .map(|&((nr, nc), p)| {
                    let (nx, rew, _) = enter(nr, nc, s);
                    p * (rew + gamma * nx.map_or(0.0, |j| q[j]))
                })
                .sum::<f64>()
        };
        (0..4).fold(0, |b, a| if val(a) > val(b) + 1e-12 { a } else { b })
    };
    let mut u = vec![0.0; n];
    for _ in 0..cap {
        let mut w = vec![0.0; n];
        for &(r, c, s) in &cells {
            let a = greedy(r, c, s);
            w[idx(r, c, s)] = moves(m, noise, r, c, a)
                .iter()
                .map(|&((nr, nc), p)| {
                    let (nx, _, win) = enter(nr, nc, s);
                    p * if win { 1.0 } else { nx.map_or(0.0, |j| u[j]) }
                })
                .sum::<f64>();
        }
        u = w;
    }
    (best, u[idx(m.start.0, m.start.1, 0)])
}

/// One region per goal cell, reached when each demonstration first enters it.
fn oracle(m: &GridMap, demos: &[Trajectory]) -> Segmentation {
    let mut transitions = vec![vec![]; demos.len()];
    for (i, d) in demos.iter().enumerate() {
        let mut t0 = 0;
        for &g in &m.goals {
            let t = (t0..d.len())
                .find(|&t| d.state(t) == [g.0 as f64, g.1 as f64])
                .expect("a demonstration visits its goals in order");
            transitions[i].push(t);
            t0 = t;
        }
    }
    let regions = m
        .goals
        .iter()
        .enumerate()
        .map(|(j, g)| {
            let times: Vec<f64> = transitions.iter().map(|t| t[j] as f64).collect();
            let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            EllipsoidRegion::new(
                vec![g.0 as f64, g.1 as f64],
                vec![0.1, 0.0, 0.0, 0.1],
                [lo, hi],
                None,
            )
            .expect("a valid region")
        })
        .collect();
    Segmentation {
        regions,
        transitions,
        columns: demos[0].column_names().to_vec(),
        lengths: demos.iter().map(|d| d.len()).collect(),
        sources: (0..demos.len())
            .map(|i| format!("demonstration {i}"))
            .collect(),
        diagnostics: serde_json::Value::Null,
    }
}

/// (Max, final success, best success, mean success of the last 5 evaluations) per seed.
fn run(
    c: &DomainConfig,
    demos: &[Trajectory],
    rewards: Arc<dyn RewardSeq>,
    method: &str,
    steps: u64,
) -> Vec<(f64, f64, f64, f64)> {
    (0..SEEDS)
        .into_par_iter()
        .map(|i| {
            let mut env = c.build_env().expect("the domain builds");
            let dd = as_dyn(demos);
            let task = PolicyTask {
                demos: &dd,
                rewards: Some(rewards.clone()),
                budget: TrainBudget {
                    steps,
                    eval_every: steps / 20,
                    eval_episodes: 10,
                },
                seed: unit_seed(BASE_SEED, method, i, 0),
            };
            let params = QParams {
                representation: Representation::Tabular,
                reward_mode: RewardMode::Shaping,
                ..QParams::grid()
            };
            let t = QLearner::new(params)
                .learn(env.as_mut(), &task)
                .expect("Q-learning runs");
            let best = t
                .curve
                .points
                .iter()
                .map(|p| p.success_rate)
                .fold(0.0, f64::max);
            let last: Vec<f64> = t
                .curve
                .points
                .iter()
                .rev()
                .take(5)
                .map(|p| p.success_rate)
                .collect();
            let last5 = last.iter().sum::<f64>() / last.len() as f64;
            (t.curve.max(), t.curve.final_success(), best, last5)
        })
        .collect()
}

fn cell(v: &[(f64, f64, f64, f64)]) -> String {
    let n = v.len() as f64;
    let m = |f: fn(&(f64, f64, f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / n;
    let lo = v.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let hi = v.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
    format!(
        "{:.3} / {:.2} [{lo:.1}, {hi:.1}] / {:.2} / {:.2}",
        m(|x| x.0),
        m(|x| x.1),
        m(|x| x.2),
        m(|x| x.3)
    )
}

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "gridworld2".into());
    let c = DomainConfig::from_name(&name).expect("a grid domain");
    let map = c.grid_map().expect("the map").expect("a grid domain");
    let dir = format!("{}/../../fixtures/demos/{name}", env!("CARGO_MANIFEST_DIR"));
    let demos = swirl_core::io::read_demos(&[std::path::PathBuf::from(dir)]).expect("demos");
    let (best, greedy) = ceiling(&map, 0.1, 0.9);
    println!(
        "{name}: best success within the cap of a stage-aware policy {best:.3}; of the γ = 0.9 optimal one {greedy:.3}"
    );
    let model = c.build_model().expect("model").expect("grid model");
    // The experiment file's Phase I settings (GridWorld: `merge_threshold`).
    let seg_params = swirl_lab::preset::Preset::for_domain(&name)
        .expect("the domain's experiment file")
        .segment;
    let phase1 = TscSegmenter::new(seg_params)
        .expect("parameters")
        .segment(&as_dyn(&demos))
        .expect("Phase I");
    let means: Vec<String> = phase1
        .regions
        .iter()
        .map(|r| {
            let v = serde_json::to_value(r).expect("a region serializes");
            let at = |i: usize| v["mean"][i].as_f64().unwrap_or(f64::NAN);
            format!("({:.1}, {:.1})", at(0), at(1))
        })
        .collect();
    println!("Phase I regions: {}", means.join(", "));
    let orc = oracle(&map, &demos);
    println!(
        "\n| regions | budget | SWIRL-MB Max / final success [min, max] / best success / last 5 | SWIRL-MF Max / final success [min, max] / best success / last 5 |"
    );
    println!("|---|---|---|---|");
    for (label, seg) in [("Phase I", &phase1), ("oracle (goal cells)", &orc)] {
        let dd = as_dyn(&demos);
        let mb: Arc<dyn RewardSeq> = Arc::from(
            MaxEntLearner::new(MaxEntParams::default())
                .expect("parameters")
                .learn(&dd, seg, Some(model.as_ref()))
                .expect("Phase II")
                .expect("rewards"),
        );
        let mf: Arc<dyn RewardSeq> = Arc::from(
            QuadraticLearner::new(QuadraticParams::default())
                .expect("parameters")
                .learn(&dd, seg, None)
                .expect("Phase II")
                .expect("rewards"),
        );
        for steps in [150_000u64, 300_000] {
            println!(
                "| {label} ({}) | {steps} | {} | {} |",
                seg.regions.len(),
                cell(&run(&c, &demos, mb.clone(), "swirl-mb", steps)),
                cell(&run(&c, &demos, mf.clone(), "swirl-mf", steps)),
            );
        }
    }
    // Phase I's regions with one of them left out (the last, at goal "1", kept).
    for drop in 0..phase1.regions.len() - 1 {
        let keep: Vec<usize> = (0..phase1.regions.len()).filter(|&j| j != drop).collect();
        let seg = Segmentation {
            regions: keep.iter().map(|&j| phase1.regions[j].clone()).collect(),
            transitions: phase1
                .transitions
                .iter()
                .map(|t| keep.iter().map(|&j| t[j]).collect())
                .collect(),
            ..phase1.clone()
        };
        let dd = as_dyn(&demos);
        let mb: Arc<dyn RewardSeq> = Arc::from(
            MaxEntLearner::new(MaxEntParams::default())
                .expect("parameters")
                .learn(&dd, &seg, Some(model.as_ref()))
                .expect("Phase II")
                .expect("rewards"),
        );
        let mf: Arc<dyn RewardSeq> = Arc::from(
            QuadraticLearner::new(QuadraticParams::default())
                .expect("parameters")
                .learn(&dd, &seg, None)
                .expect("Phase II")
                .expect("rewards"),
        );
        println!(
            "| Phase I without {} ({}) | 150000 | {} | {} |",
            means[drop],
            seg.regions.len(),
            cell(&run(&c, &demos, mb, "swirl-mb", 150_000)),
            cell(&run(&c, &demos, mf, "swirl-mf", 150_000)),
        );
    }
}

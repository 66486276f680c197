//! Phase II benchmarks: MaxEnt-IRL on a 110-state, 4-action grid with
//! horizon 50 (the problem `tools/bench_reward.py` solves with the
//! `imitation` library), and the discretization of a continuous model.
//!
//! Run: `cargo bench -p swirl-benches --bench reward -- --warm-up-time 1 --measurement-time 3`
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use swirl_core::TabularMdp;
use swirl_reward::maxent::*;
use swirl_reward::{FeatureKind, FeatureMap};

const ROWS: usize = 11;
const COLS: usize = 10;
const HORIZON: usize = 50;
const STEPS: usize = 200;
const STEP_SIZE: f64 = 0.002;
const SLIP: f64 = 0.1;

/// Open 11×10 grid, actions N, S, E, W, border cells stay, with probability
/// `SLIP` the move is uniformly random (same construction as the Python script).
fn grid() -> TabularMdp {
    let ns = ROWS * COLS;
    let moves: [(i64, i64); 4] = [(-1, 0), (1, 0), (0, 1), (0, -1)];
    let mut transitions = Vec::new();
    for s in 0..ns {
        for a in 0..4 {
            let mut row: Vec<(usize, f64)> = Vec::new();
            for (m, mv) in moves.iter().enumerate() {
                let p = SLIP / 4.0 + if m == a { 1.0 - SLIP } else { 0.0 };
                let (r, c) = ((s / COLS) as i64 + mv.0, (s % COLS) as i64 + mv.1);
                let n = if r < 0 || c < 0 || r >= ROWS as i64 || c >= COLS as i64 {
                    s
                } else {
                    r as usize * COLS + c as usize
                };
                match row.iter_mut().find(|e| e.0 == n) {
                    Some(e) => e.1 += p,
                    None => row.push((n, p)),
                }
            }
            transitions.push(row);
        }
    }
    let observations = (0..ns)
        .flat_map(|s| [(s / COLS) as f64, (s % COLS) as f64])
        .collect();
    TabularMdp {
        n_states: ns,
        n_actions: 4,
        transitions,
        obs_dim: 2,
        observations,
        terminal: vec![false; ns],
    }
}

struct Setup {
    dynamics: Dynamics,
    features: FeatureMatrix,
    empirical: Vec<f64>,
    starts: Vec<StartMass>,
}

fn setup() -> Setup {
    let mdp = grid();
    let dynamics = Dynamics::new(&mdp).unwrap();
    let map = FeatureKind::Quadratic.build(&mdp.observations, 2).unwrap();
    let FeatureMap::Quadratic { center, scale, .. } = &map else {
        unreachable!()
    };
    let mut data = Vec::new();
    for s in 0..mdp.n_states {
        data.extend(map.eval(mdp.observation(s)));
    }
    let features = FeatureMatrix::state(mdp.n_states, 4, map.len(), data).unwrap();
    // Demonstration statistics: the expected counts of a bowl reward at (8, 3)
    // from a uniform start, i.e. infinitely many max-ent demonstrations.
    let goal = [8.0, 3.0];
    let w = 0.8;
    let mut truth = vec![0.0; 4];
    for j in 0..2 {
        truth[j] = 2.0 * w * (goal[j] - center[j]) / scale[j];
        truth[2 + j] = -w;
    }
    let n = mdp.n_states;
    let starts = vec![StartMass {
        length: HORIZON,
        mass: (0..n).map(|s| (s, 1.0 / n as f64)).collect(),
    }];
    let p0 = MaxEntProblem::new(&dynamics, &features, vec![0.0; 4], starts.clone()).unwrap();
    let empirical = p0.expected_counts(&truth);
    Setup {
        dynamics,
        features,
        empirical,
        starts,
    }
}

/// CPU time of this thread so far (`/proc/thread-self/schedstat`), seconds.
fn thread_cpu() -> Option<f64> {
    let t = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(t.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

fn bench(c: &mut Criterion) {
    let s = setup();
    let problem = MaxEntProblem::new(
        &s.dynamics,
        &s.features,
        s.empirical.clone(),
        s.starts.clone(),
    )
    .unwrap();
    let fixed = FitOptions {
        optimizer: Optimizer::GradientAscent { step: STEP_SIZE },
        tolerance: 0.0,
        max_iters: STEPS,
        l2: 0.0,
    };
    // `REWARD_CPU_RUNS=N`: run the 200-step fit N times, print the thread's
    // CPU time per run (median, min), and skip the criterion groups.
    if let Some(runs) = std::env::var("REWARD_CPU_RUNS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let mut cpu = Vec::with_capacity(runs);
        for _ in 0..runs.max(1) {
            let t0 = thread_cpu().unwrap_or(f64::NAN);
            black_box(problem.fit(&fixed, None).unwrap());
            cpu.push(thread_cpu().unwrap_or(f64::NAN) - t0);
        }
        cpu.sort_by(f64::total_cmp);
        eprintln!(
            "gradient_ascent_200_steps CPU time over {} runs: median {:.2} ms, min {:.2} ms (blocks: {})",
            cpu.len(),
            1e3 * cpu[cpu.len() / 2],
            1e3 * cpu[0],
            s.dynamics.uses_blocks()
        );
        return;
    }
    let fit = problem.fit(&fixed, None).unwrap();
    eprintln!(
        "200 gradient steps: θ = {:?} (gap {:.3e}); empirical counts {:?}",
        fit.theta, fit.gap, s.empirical
    );
    let lbfgs = FitOptions {
        tolerance: 1e-6,
        l2: 0.0,
        ..FitOptions::default()
    };
    let fit_l = problem.fit(&lbfgs, None).unwrap();
    eprintln!(
        "L-BFGS to 1e-6: {} iterations, θ = {:?}",
        fit_l.iterations, fit_l.theta
    );

    let mut g = c.benchmark_group("maxent_grid110x4_h50");
    g.bench_function("gradient_ascent_200_steps", |b| {
        b.iter(|| black_box(problem.fit(&fixed, None).unwrap()))
    });
    g.bench_function("lbfgs_to_1e-6", |b| {
        b.iter(|| black_box(problem.fit(&lbfgs, None).unwrap()))
    });
    let mut r = Vec::new();
    s.features.reward(&fit.theta, &mut r);
    g.bench_function("soft_backward", |b| {
        b.iter(|| black_box(soft_backward(&s.dynamics, &r, HORIZON)))
    });
    let pol = soft_backward(&s.dynamics, &r, HORIZON);
    g.bench_function("occupancy", |b| {
        b.iter(|| black_box(occupancy(&s.dynamics, &pol, &s.starts, false)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

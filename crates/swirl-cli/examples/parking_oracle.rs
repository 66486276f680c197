//! Is Parallel Parking out of reach for Phase III itself? A measurement,
//! not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example parking_oracle
//! ```
//!
//! Three measurements on PP-FO as built (`swirl_envs::parking`, noise on),
//! each separating Phase III from Phases I and II:
//!
//! 1. **Open loop.** Each committed PP-FO demonstration's actions replayed
//!    from its start state under the domain's steering noise (500 runs each):
//!    how often the demonstrated manoeuvre parks without any feedback; and
//!    a uniformly random policy continuing from each demonstration's state
//!    5, 10 and 20 steps before its end (2,000 runs each): how often
//!    exploration meets the delayed reward once the car is nearly there.
//! 2. **Hand-placed sub-goals.** Instead of Phase I's regions, `K` ∈ {4, 8,
//!    16} regions at equal fractions `i/K` of every demonstration's duration
//!    (mean of the demonstrations' states there; diagonal covariance, each
//!    standard deviation at least 0.05 m, 0.05 m, 0.15 rad, 0.03 m/s),
//!    quadratic local rewards (Phase II, model-free) and Q-learning with the
//!    experiment files' settings (1000 RBFs of width range/25, per-stage
//!    weight blocks, α₀ 0.7, N₀ 700, ε 0.3, γ 0.9, potential-based shaping;
//!    250,000 steps, 6 seeds). Printed: the best point of each seed's
//!    greedy success curve, the learning episodes that parked, and how many
//!    sub-goals 30 greedy episodes of seed 0's final policy reach.
//! 3. The same on five **time-optimal demonstrations** from the same start
//!    distribution: a weighted A* search (weight 1.5) over the noise-free
//!    dynamics, states merged on a 2 cm × 2 cm × 3° × one-speed-step grid,
//!    ending in a parked state whose last motion is backward, as the RRT's
//!    (a state parked after forward motion ends the episode, so it is a dead
//!    end; about 15 s). With a directory argument
//!    (`... --example parking_oracle -- DIR`) they are also written there as
//!    demonstration CSV files, for `swirl segment` or an experiment file.
//!
//! docs/RESULTS.md quotes the output.
use rayon::prelude::*;
use std::sync::Arc;
use swirl_core::{
    Demonstration, EllipsoidRegion, Env, Policy, PolicyTask, Result, RewardLearner, RewardSeq,
    Segmentation, Stage, TrainBudget, Trajectory, as_dyn, seed,
};
use swirl_envs::demos::replay_parking_plan;
use swirl_envs::parking::{Parking, ParkingDynamics, ParkingParams, ParkingVariant};
use swirl_envs::search::{Motion, SearchOutcome};
use swirl_policy::{QLearner, QParams, RewardMode};
use swirl_reward::{QuadraticLearner, QuadraticParams};

/// Smallest standard deviation of a hand-placed region, per state column.
const SD_FLOOR: [f64; 4] = [0.05, 0.05, 0.15, 0.03];

fn committed_demos() -> Vec<Trajectory> {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/demos/pp-fo-strict"
    );
    swirl_core::io::read_demos(&[std::path::PathBuf::from(dir)])
        .expect("the committed PP-FO demonstrations")
}

/// Part 1: open-loop replays of each demonstration under the noise.
fn open_loop(demos: &[Trajectory]) -> Result<()> {
    let mut env = Parking::new(ParkingVariant::FullObs, &ParkingParams::strict())?;
    println!("open-loop replays under the steering noise (500 each):");
    for (i, d) in demos.iter().enumerate() {
        let acts = d.actions().expect("parking demonstrations carry actions");
        let (mut parked, mut crashed) = (0, 0);
        for run in 0..500u64 {
            env.reset(Some(seed::derive(7, run)));
            env.set_state(d.state(0))?;
            for &a in acts {
                let o = env.step(a);
                if o.terminated || o.truncated {
                    if env.success() {
                        parked += 1;
                    } else if o.terminated {
                        crashed += 1;
                    }
                    break;
                }
            }
        }
        println!(
            "  demonstration {i} ({} steps): parked {parked}/500, crashed {crashed}/500",
            d.len() - 1
        );
    }
    Ok(())
}

/// Part 1b: a uniformly random policy continuing from each demonstration's
/// state `k` steps before its end.
fn random_from_demos(demos: &[Trajectory]) -> Result<()> {
    use rand::RngExt;
    let mut env = Parking::new(ParkingVariant::FullObs, &ParkingParams::strict())?;
    let mut rng = seed::rng(seed::derive(7, 1));
    println!("a random policy from a demonstration's state k steps before its end (2,000 tries):");
    for k in [5usize, 10, 20] {
        let mut cells = Vec::with_capacity(demos.len());
        for d in demos {
            let t0 = d.len() - 1 - k.min(d.len() - 1);
            let mut parked = 0u32;
            for run in 0..2000u64 {
                env.reset(Some(seed::derive(8, run)));
                env.set_state(d.state(t0))?;
                for _ in t0..env.max_steps() {
                    let o = env.step(rng.random_range(0..9usize));
                    if o.terminated || o.truncated {
                        parked += env.success() as u32;
                        break;
                    }
                }
            }
            cells.push(format!("{:.2}%", f64::from(parked) / 20.0));
        }
        println!("  k = {k:2}: parked {}", cells.join(", "));
    }
    Ok(())
}

/// `k` regions at equal fractions of the demonstrations' durations.
fn hand_placed(demos: &[Trajectory], k: usize) -> Result<Segmentation> {
    let d = demos[0].dim();
    let mut regions = Vec::with_capacity(k);
    let mut transitions = vec![Vec::with_capacity(k); demos.len()];
    for i in 1..=k {
        let mut pts = Vec::with_capacity(demos.len());
        for (j, dm) in demos.iter().enumerate() {
            let t = ((i as f64 / k as f64) * (dm.len() - 1) as f64).round() as usize;
            transitions[j].push(t);
            pts.push(dm.state(t).to_vec());
        }
        let n = pts.len() as f64;
        let mean: Vec<f64> = (0..d)
            .map(|c| pts.iter().map(|p| p[c]).sum::<f64>() / n)
            .collect();
        let mut cov = vec![0.0; d * d];
        for c in 0..d {
            let var = pts.iter().map(|p| (p[c] - mean[c]).powi(2)).sum::<f64>() / n;
            cov[c * d + c] = var.max(SD_FLOOR[c] * SD_FLOOR[c]);
        }
        let times: Vec<f64> = transitions.iter().map(|t| t[i - 1] as f64).collect();
        let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        regions.push(EllipsoidRegion::new(mean, cov, [lo, hi], None)?);
    }
    Ok(Segmentation {
        regions,
        transitions,
        columns: demos[0].column_names().to_vec(),
        lengths: demos.iter().map(|d| d.len()).collect(),
        sources: (0..demos.len())
            .map(|i| format!("demonstration {i}"))
            .collect(),
        diagnostics: serde_json::Value::Null,
    })
}

/// One seed's outcome: best success, learning episodes that parked,
/// learning episodes, seed 0's greedy episodes by sub-goals reached.
type Run = (f64, u64, u64, Vec<usize>);

/// Part 2/3: Q-learning on hand-placed sub-goals.
fn learn_with_sub_goals(label: &str, demos: &[Trajectory], k: usize) -> Result<()> {
    let seg = hand_placed(demos, k)?;
    let rewards: Arc<dyn RewardSeq> = Arc::from(
        QuadraticLearner::new(QuadraticParams::default())?
            .learn(&as_dyn(demos), &seg, None)?
            .expect("the quadratic learner always returns rewards"),
    );
    let params = QParams {
        reward_mode: RewardMode::Shaping,
        ..QParams::car()
    };
    let runs: Vec<Result<Run>> = (0..6u64)
        .into_par_iter()
        .map(|s| {
            let mut env = Parking::new(ParkingVariant::FullObs, &ParkingParams::strict())?;
            let task = PolicyTask {
                demos: &[],
                rewards: Some(rewards.clone()),
                budget: TrainBudget::paper(250_000),
                seed: seed::derive(2017, s),
            };
            let (mut policy, curve) = QLearner::new(params.clone())
                .learn_q(&mut env, &task)
                .map_err(|e| swirl_core::Error::Invalid(e.to_string()))?;
            let best = curve
                .points
                .iter()
                .map(|p| p.success_rate)
                .fold(0.0, f64::max);
            let mut reached = vec![0usize; k + 1];
            if s == 0 {
                for e in 0..30u64 {
                    env.reset(Some(seed::derive(99, e)));
                    policy.reset();
                    let mut stage = Stage::new();
                    loop {
                        let a = policy.act(env.observation());
                        let o = env.step(a);
                        stage.observe(rewards.as_ref(), env.observation());
                        if o.terminated || o.truncated {
                            break;
                        }
                    }
                    reached[stage.reached()] += 1;
                }
            }
            Ok((
                best,
                curve.learning_successes,
                curve.learning_episodes,
                reached,
            ))
        })
        .collect();
    let runs: Vec<_> = runs.into_iter().collect::<Result<_>>()?;
    let best: Vec<f64> = runs.iter().map(|r| r.0).collect();
    let parked: u64 = runs.iter().map(|r| r.1).sum();
    let episodes: u64 = runs.iter().map(|r| r.2).sum();
    println!(
        "  {label}, K = {k}: best success per seed {best:?}; learning episodes that parked {parked} of {episodes}; \
         seed 0's greedy episodes by sub-goals reached (0..={k}): {:?}",
        runs[0].3
    );
    Ok(())
}

/// Weighted A* (`swirl_envs::search`, weight 1.5, 190 steps) for a plan
/// ending by reversing; `None` past `max_expansions`.
fn search(d: &ParkingDynamics, start: [f64; 4], max_expansions: usize) -> Option<Vec<usize>> {
    match swirl_envs::search::search(d, start, Motion::EndsBackward, 1.5, 190, max_expansions) {
        SearchOutcome::Found(plan) => Some(plan),
        _ => None,
    }
}

/// Five time-optimal demonstrations from the PP-FO start distribution.
fn searched_demos() -> Result<Vec<Trajectory>> {
    let quiet = ParkingParams {
        noise: 0.0,
        ..ParkingParams::strict()
    };
    let mut env = Parking::new(ParkingVariant::FullObs, &quiet)?;
    let dynamics = *env.dynamics();
    let mut out = Vec::new();
    for i in 0..5u64 {
        let mut rng = seed::rng(seed::derive(2017, i));
        let start = env.sample_start(&mut rng);
        let Some(plan) = search(&dynamics, start, 20_000_000) else {
            println!("  start {i}: no plan within the search budget");
            continue;
        };
        out.push(
            replay_parking_plan(&mut env, start, &plan)
                .map_err(|e| swirl_core::Error::Invalid(e.to_string()))?,
        );
    }
    let lens: Vec<usize> = out.iter().map(|d| d.len() - 1).collect();
    println!("time-optimal demonstrations: {lens:?} steps");
    Ok(out)
}

fn main() -> Result<()> {
    let demos = committed_demos();
    open_loop(&demos)?;
    random_from_demos(&demos)?;
    println!("hand-placed sub-goals, Q-learning with shaping, PP-FO, 250,000 steps, 6 seeds:");
    for k in [4, 8, 16] {
        learn_with_sub_goals("committed RRT demonstrations", &demos, k)?;
    }
    let searched = searched_demos()?;
    if let Some(dir) = std::env::args().nth(1) {
        let dir = std::path::PathBuf::from(dir);
        for (i, d) in searched.iter().enumerate() {
            swirl_core::io::write_demo(&dir.join(format!("demo_{i:03}.csv")), d)?;
        }
        println!("  written to {}", dir.display());
    }
    open_loop(&searched)?;
    for k in [4, 8, 16] {
        learn_with_sub_goals("time-optimal demonstrations", &searched, k)?;
    }
    Ok(())
}

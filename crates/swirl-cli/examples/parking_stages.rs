//! Rows (a) and (b) of the PP-PO study (docs/RESULTS.md): does a stage
//! indicator alone, with the true reward and nothing else of SWIRL, let
//! Q-learning park without observing the speed? A measurement, not a
//! feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example parking_stages -- [DEMO_DIR]
//! ```
//!
//! On the default (calibrated) PP-PO and PP-FO, with the experiment files'
//! Q-learning settings (`QParams::car()`, 250,000 steps, the paper's
//! schedule, 10 seeds `derive(2017, i)`), each row learns on the *true*
//! reward over the augmented state `(s, v)`: the learned-reward potential is
//! switched off (`reward_mode: Shaping`, `shaping_scale: 0`), so `v` only
//! tells the value function which phase of the manoeuvre the car is in.
//!
//! - **none**: plain Q-learning (no stage).
//! - **(a) hand-placed**: three regions at the manoeuvre's phases, placed
//!   from the demonstrations (default `fixtures/demos/pp-fo`): where the
//!   forward motion ends (positioned), where the reversing car's heading is
//!   farthest from 0 (oriented), and the parked state; each region is the
//!   demonstrations' states there, with standard deviations at least
//!   5 cm, 5 cm and 0.15 rad.
//! - **(b) Phase I**: the regions `swirl segment` finds with its defaults
//!   in the demonstrations' full state, marginalised onto `(x, y, heading)`
//!   on PP-PO, as the experiment runner does.
//!
//! Printed: Max (best evaluation, mean over seeds, with its range) and the
//! final success, per row and observation.
use rayon::prelude::*;
use std::sync::Arc;
use swirl_core::{
    Demonstration, EllipsoidRegion, PolicyLearner, PolicyTask, RewardSeq, Segmenter, TrainBudget,
    Trajectory, TransitionRegion, as_dyn, seed,
};
use swirl_envs::parking::{Parking, ParkingParams, ParkingVariant};
use swirl_policy::{QLearner, QParams, RewardMode};
use swirl_segment::{SegmentParams, TscSegmenter};

const SD_FLOOR: [f64; 4] = [0.05, 0.05, 0.15, 0.03];

/// Regions with no local reward: the stage indicator alone.
struct StagesOnly(Vec<EllipsoidRegion>);

impl RewardSeq for StagesOnly {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        &self.0[segment]
    }
    fn reward(&self, _segment: usize, _x: &[f64], _action: usize) -> f64 {
        0.0
    }
}

/// A region from points on the columns `cols`, with the standard-deviation floors.
fn region_of(points: &[Vec<f64>], times: &[f64], cols: &[usize]) -> EllipsoidRegion {
    let d = points[0].len();
    let n = points.len() as f64;
    let mean: Vec<f64> = (0..d)
        .map(|c| points.iter().map(|p| p[c]).sum::<f64>() / n)
        .collect();
    let mut cov = vec![0.0; d * d];
    for c in 0..d {
        let var = points.iter().map(|p| (p[c] - mean[c]).powi(2)).sum::<f64>() / n;
        let floor = SD_FLOOR[cols[c]];
        cov[c * d + c] = var.max(floor * floor);
    }
    let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    EllipsoidRegion::new(mean, cov, [lo, hi], None).expect("a valid region")
}

/// (a): the manoeuvre's phases, on the columns `cols`.
fn hand_placed(demos: &[Trajectory], cols: &[usize]) -> Vec<EllipsoidRegion> {
    let mut phases: [Vec<(Vec<f64>, f64)>; 3] = Default::default();
    for d in demos {
        let last = d.len() - 1;
        // Positioned: the first step at which a forward motion has ended.
        let mut t1 = 0;
        let mut moved = false;
        for t in 0..=last {
            let v = d.state(t)[3];
            if v > 0.0 {
                moved = true;
            } else if moved {
                t1 = t;
                break;
            }
        }
        // Oriented: after t1, the heading farthest from 0.
        let t2 = (t1..=last)
            .max_by(|&a, &b| d.state(a)[2].abs().total_cmp(&d.state(b)[2].abs()))
            .unwrap_or(last);
        for (k, t) in [t1, t2.max(t1 + 1).min(last), last].into_iter().enumerate() {
            let s = d.state(t);
            phases[k].push((cols.iter().map(|&c| s[c]).collect(), t as f64));
        }
    }
    phases
        .iter()
        .map(|p| {
            let pts: Vec<Vec<f64>> = p.iter().map(|x| x.0.clone()).collect();
            let ts: Vec<f64> = p.iter().map(|x| x.1).collect();
            region_of(&pts, &ts, cols)
        })
        .collect()
}

/// (b): Phase I's regions, marginalised onto `cols`.
fn phase_one(demos: &[Trajectory], cols: &[usize]) -> Vec<EllipsoidRegion> {
    let seg = TscSegmenter::new(SegmentParams::default())
        .expect("default parameters")
        .segment(&as_dyn(demos))
        .expect("Phase I on the committed demonstrations");
    seg.marginal(cols).expect("marginal").regions
}

fn run(variant: ParkingVariant, stages: Option<Arc<dyn RewardSeq>>) -> Vec<(f64, f64)> {
    let params = QParams {
        reward_mode: RewardMode::Shaping,
        shaping_scale: 0.0,
        ..QParams::car()
    };
    (0..10u64)
        .into_par_iter()
        .map(|i| {
            let mut env = Parking::new(variant, &ParkingParams::default()).expect("valid");
            let demos: Vec<&dyn Demonstration> = Vec::new();
            let task = PolicyTask {
                demos: &demos,
                rewards: stages.clone(),
                budget: TrainBudget::paper(250_000),
                seed: seed::derive(2017, i),
            };
            let t = QLearner::new(params.clone())
                .learn(&mut env, &task)
                .expect("valid task");
            (t.curve.max(), t.curve.final_success())
        })
        .collect()
}

fn show(label: &str, obs: &str, r: &[(f64, f64)]) {
    let n = r.len() as f64;
    let max: f64 = r.iter().map(|x| x.0).sum::<f64>() / n;
    let lo = r.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
    let hi = r.iter().map(|x| x.0).fold(f64::NEG_INFINITY, f64::max);
    let fin: f64 = r.iter().map(|x| x.1).sum::<f64>() / n;
    println!("| {label} | {obs} | {max:.3} [{lo:.1}, {hi:.1}] | {fin:.3} |");
}

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/demos/pp-fo").to_string()
    });
    let demos = swirl_core::io::read_demos(&[std::path::PathBuf::from(&dir)])
        .expect("parking demonstrations with the speed column");
    println!(
        "| stage indicator | observation | Max, mean [min, max] over 10 seeds | final success |"
    );
    println!("|---|---|---|---|");
    for (variant, obs, cols) in [
        (ParkingVariant::PartialObs, "PP-PO", vec![0usize, 1, 2]),
        (ParkingVariant::FullObs, "PP-FO", vec![0usize, 1, 2, 3]),
    ] {
        show("none (plain Q-learning)", obs, &run(variant, None));
        let a: Arc<dyn RewardSeq> = Arc::new(StagesOnly(hand_placed(&demos, &cols)));
        show(
            "(a) hand-placed at the manoeuvre's phases",
            obs,
            &run(variant, Some(a)),
        );
        let b: Arc<dyn RewardSeq> = Arc::new(StagesOnly(phase_one(&demos, &cols)));
        show(
            &format!("(b) Phase I's {} regions", b.len()),
            obs,
            &run(variant, Some(b)),
        );
    }
}

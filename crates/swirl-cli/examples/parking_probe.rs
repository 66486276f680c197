//! How learnable is Parallel Parking? A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example parking_probe
//! ```
//!
//! For the parking domain as built (`swirl_envs::parking`), for six
//! relaxations of it and for one calibration task without a slot, prints (1) how often a uniformly random policy parks
//! within the 200-step episode (20,000 episodes) and (2) the best greedy
//! success rate plain Q-learning on the true reward reaches in 250,000
//! steps with the experiments' settings (1000 normalized RBFs of width
//! range/25, α₀ 0.7, N₀ 700, ε 0.3, γ 0.9; 6 seeds, evaluated every 12,500
//! steps on 10 episodes), and the same for SWIRL's model-free rewards
//! (default Phase I on the committed PP-FO demonstrations, quadratic
//! rewards, potential-based shaping as in the experiment files); (2) and
//! (3) both on PP-FO's observations and on PP-PO's (speed hidden, the
//! regions marginalized onto (x, y, heading) as the experiment runner
//! does). docs/RESULTS.md quotes the table.
//!
//! The relaxations change only the termination and success tests; the
//! car's kinematics, noise, start distribution, obstacles and slot are
//! those of `swirl_envs::parking`:
//! - `soft walls`: touching the room's wall stops the car (speed 0, pose
//!   unchanged) instead of ending the episode, as RLPy's RCCar does;
//!   a parked car is still an obstacle;
//! - `|v| <= 0.03`: "stopped" means at most one acceleration step from 0;
//! - `any speed`: no speed test;
//! - `loose box`: the car's centre in `[-0.3, 0.3] × [-0.95, -0.75]` with
//!   the heading within 20°, instead of the whole car in the slot within 15°
//!   (with `any speed`, and with the zero-speed test kept or at one
//!   acceleration step from 0);
//! - `stop in the open lane ahead`: no slot at all, a calibration of the
//!   learner: the car must stop (v = 0, within 15°) with its centre in
//!   `[0.3, 0.7] × [−0.7, −0.3]`, straight ahead of the start; collisions
//!   end the episode as built.
use rand::RngExt;
use rayon::prelude::*;
use std::sync::Arc;
use swirl_core::{
    Demonstration, Env, PolicyLearner, PolicyTask, Result, StepOutcome, TrainBudget, seed,
};
use swirl_core::{RewardLearner, RewardSeq, Segmenter, Trajectory, as_dyn};
use swirl_envs::parking::{
    ParkingDynamics, ParkingGeometry, ParkingParams, ParkingVariant, ROOM_X, ROOM_Y, START_HEADING,
    START_X, START_Y, corners, wrap_angle,
};
use swirl_policy::{QLearner, QParams, RewardMode};
use swirl_reward::{QuadraticLearner, QuadraticParams};
use swirl_segment::{SegmentParams, TscSegmenter};

/// SWIRL's model-free rewards from the committed PP-FO demonstrations, on
/// PP-FO's observations or (`po`) PP-PO's.
fn swirl_mf_rewards(po: bool) -> Arc<dyn RewardSeq> {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/demos/pp-fo-strict"
    );
    let demos = swirl_core::io::read_demos(&[std::path::PathBuf::from(dir)])
        .expect("committed demonstrations");
    let seg0 = TscSegmenter::new(SegmentParams::default())
        .expect("default parameters")
        .segment(&as_dyn(&demos))
        .expect("segmentation");
    // PP-PO: the regions marginalized onto (x, y, heading), as the
    // experiment runner does.
    let keep: &[usize] = if po { &[0, 1, 2] } else { &[0, 1, 2, 3] };
    let demos: Vec<Trajectory> = demos
        .iter()
        .map(|d| d.select_columns(keep))
        .collect::<Result<_>>()
        .expect("a projection of a valid demonstration");
    let seg = seg0
        .marginal(keep)
        .expect("a marginal of a valid segmentation");
    let demos = as_dyn(&demos);
    let rewards = QuadraticLearner::new(QuadraticParams::default())
        .expect("default parameters")
        .learn(&demos, &seg, None)
        .expect("rewards");
    Arc::from(rewards.expect("the quadratic learner always returns rewards"))
}

/// The tests one variant changes.
#[derive(Clone, Copy, Debug)]
struct Variant {
    name: &'static str,
    soft_walls: bool,
    /// `None`: no speed test.
    speed_tol: Option<f64>,
    loose_box: bool,
    /// No slot: stop anywhere with the centre in `[0.3, 0.7] × [−0.7, −0.3]`
    /// (the open lane ahead of the start), within 15°.
    open_stop: bool,
}

#[derive(Clone)]
struct Probe {
    po: bool,
    dynamics: ParkingDynamics,
    variant: Variant,
    state: [f64; 4],
    t: usize,
    parked: bool,
    rng: seed::Rng,
}

impl Probe {
    fn new(variant: Variant, po: bool) -> Probe {
        let dynamics = ParkingDynamics::new(ParkingVariant::FullObs, &ParkingParams::strict())
            .expect("default parking parameters are valid");
        Probe {
            po,
            dynamics,
            variant,
            state: [0.0; 4],
            t: 0,
            parked: false,
            rng: seed::rng(0),
        }
    }

    fn is_parked(&self, s: &[f64; 4]) -> bool {
        let v = self.variant;
        let speed_ok = v.speed_tol.is_none_or(|tol| s[3].abs() <= tol);
        let pose_ok = if v.open_stop {
            wrap_angle(s[2]).abs() <= 15f64.to_radians()
                && (0.3..=0.7).contains(&s[0])
                && (-0.7..=-0.3).contains(&s[1])
        } else if v.loose_box {
            wrap_angle(s[2]).abs() <= 20f64.to_radians()
                && (-0.3..=0.3).contains(&s[0])
                && (-0.95..=-0.75).contains(&s[1])
        } else {
            wrap_angle(s[2]).abs() <= 15f64.to_radians()
                && ParkingGeometry::strict().in_slot(s[0], s[1], s[2])
        };
        speed_ok && pose_ok
    }
}

impl Env for Probe {
    fn name(&self) -> &str {
        self.variant.name
    }
    fn obs_dim(&self) -> usize {
        if self.po { 3 } else { 4 }
    }
    fn n_actions(&self) -> usize {
        9
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        let mut b = swirl_envs::parking::state_bounds();
        b.truncate(self.obs_dim());
        b
    }
    fn obs_names(&self) -> Vec<String> {
        let mut n = self.state_names();
        n.truncate(self.obs_dim());
        n
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "heading", "speed"].map(String::from).to_vec()
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = seed::rng(s);
        }
        self.state = [
            self.rng.random_range(START_X.0..START_X.1),
            self.rng.random_range(START_Y.0..START_Y.1),
            self.rng.random_range(-START_HEADING..START_HEADING),
            0.0,
        ];
        self.t = 0;
        self.parked = false;
        &self.state[..self.obs_dim()]
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        let u: f64 = self.rng.random();
        let noise = self.dynamics.noise;
        let branch = if u < 0.5 * noise {
            1
        } else if u < noise {
            2
        } else {
            0
        };
        let (next, hit) = self.dynamics.advance_branch(&self.state, action, branch);
        self.t += 1;
        let leaves_room = corners(next[0], next[1], next[2])
            .iter()
            .any(|p| p[0].abs() > ROOM_X || p[1].abs() > ROOM_Y);
        let mut terminated = false;
        if hit && leaves_room && self.variant.soft_walls {
            self.state[3] = 0.0;
        } else {
            self.state = next;
            terminated = hit;
        }
        self.parked = !terminated && self.is_parked(&self.state);
        let terminated = terminated || self.parked;
        StepOutcome {
            reward: if self.parked { 1.0 } else { 0.0 },
            terminated,
            truncated: !terminated && self.t >= self.dynamics.max_steps,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.state[..self.obs_dim()]
    }
    fn state(&self) -> &[f64] {
        &self.state
    }
    fn set_state(&mut self, s: &[f64]) -> Result<()> {
        self.state = [s[0], s[1], s[2], s[3]];
        Ok(())
    }
    fn success(&self) -> bool {
        self.parked
    }
    fn max_steps(&self) -> usize {
        self.dynamics.max_steps
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// Fraction of `episodes` random-policy episodes that park.
fn random_success(variant: Variant, episodes: u64) -> f64 {
    let mut env = Probe::new(variant, false);
    let mut rng = seed::rng(seed::derive(1, 0x7a11));
    env.reset(Some(2));
    let mut parked = 0;
    for _ in 0..episodes {
        env.reset(None);
        loop {
            let o = env.step(rng.random_range(0..9));
            if o.terminated || o.truncated {
                parked += env.success() as u64;
                break;
            }
        }
    }
    parked as f64 / episodes as f64
}

/// Best point of the greedy success curve of Q-learning, per seed: plain
/// (`rewards == None`) or with learned rewards entering as shaping.
fn q_learning_best(
    po: bool,
    variant: Variant,
    rewards: Option<Arc<dyn RewardSeq>>,
    steps: u64,
    seeds: u64,
) -> Vec<f64> {
    (0..seeds)
        .into_par_iter()
        .map(|s| {
            let mut env = Probe::new(variant, po);
            let demos: Vec<&dyn Demonstration> = Vec::new();
            let mut params = QParams::car();
            params.reward_mode = RewardMode::Shaping;
            let task = PolicyTask {
                demos: &demos,
                rewards: rewards.clone(),
                budget: TrainBudget::paper(steps),
                seed: s,
            };
            let trained = QLearner::new(params)
                .learn(&mut env, &task)
                .expect("valid task");
            trained
                .curve
                .points
                .iter()
                .map(|p| p.success_rate)
                .fold(0.0, f64::max)
        })
        .collect()
}

/// `mean [min, max]` of per-seed figures.
fn cell(q: &[f64]) -> String {
    let mean = q.iter().sum::<f64>() / q.len() as f64;
    let (lo, hi) = q
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    format!("{mean:.2} [{lo:.1}, {hi:.1}]")
}

fn main() {
    let variants = [
        Variant {
            name: "as built",
            soft_walls: false,
            speed_tol: Some(1e-9),
            loose_box: false,
            open_stop: false,
        },
        Variant {
            name: "soft walls",
            soft_walls: true,
            speed_tol: Some(1e-9),
            loose_box: false,
            open_stop: false,
        },
        Variant {
            name: "soft walls, |v| <= 0.03",
            soft_walls: true,
            speed_tol: Some(0.031),
            loose_box: false,
            open_stop: false,
        },
        Variant {
            name: "soft walls, any speed",
            soft_walls: true,
            speed_tol: None,
            loose_box: false,
            open_stop: false,
        },
        Variant {
            name: "soft walls, any speed, loose box",
            soft_walls: true,
            speed_tol: None,
            loose_box: true,
            open_stop: false,
        },
        Variant {
            name: "soft walls, v = 0, loose box",
            soft_walls: true,
            speed_tol: Some(1e-9),
            loose_box: true,
            open_stop: false,
        },
        Variant {
            name: "soft walls, |v| <= 0.03, loose box",
            soft_walls: true,
            speed_tol: Some(0.031),
            loose_box: true,
            open_stop: false,
        },
        Variant {
            name: "as built, but stop in the open lane ahead (no slot), v = 0, within 15°",
            soft_walls: false,
            speed_tol: Some(1e-9),
            loose_box: false,
            open_stop: true,
        },
    ];
    let fo_rewards = swirl_mf_rewards(false);
    let po_rewards = swirl_mf_rewards(true);
    println!(
        "| variant | random policy parks (20,000 episodes) | PP-FO Q-learning: best success, mean over 6 seeds [min, max] | PP-FO SWIRL-MF (shaping) | PP-PO Q-learning | PP-PO SWIRL-MF (shaping) |"
    );
    println!("|---|---|---|---|---|---|");
    for v in variants {
        let r = random_success(v, 20_000);
        let q = q_learning_best(false, v, None, 250_000, 6);
        let qp = q_learning_best(true, v, None, 250_000, 6);
        // The sub-goals lead into the slot: no SWIRL columns without one.
        let (sw, swp) = if v.open_stop {
            ("-".to_string(), "-".to_string())
        } else {
            (
                cell(&q_learning_best(
                    false,
                    v,
                    Some(fo_rewards.clone()),
                    250_000,
                    6,
                )),
                cell(&q_learning_best(
                    true,
                    v,
                    Some(po_rewards.clone()),
                    250_000,
                    6,
                )),
            )
        };
        println!(
            "| {} | {:.2}% | {} | {} | {} | {} |",
            v.name,
            100.0 * r,
            cell(&q),
            sw,
            cell(&qp),
            swp
        );
    }
}

//! Why the learned segments do not speed Acrobot learning up: one cause per
//! row. A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example acrobot_study
//! ```
//!
//! Everything as `envs/acrobot.ron` (the committed 5 demonstrations, which
//! are the set the experiment generates; Phase I with 6-state windows;
//! default Phase II; Q-learning with 1000 RBFs, α₀ 0.7, N₀ 700, ε 0.3,
//! γ 0.9, shaping, shared by every method; 50,000 steps, 20 evaluations of
//! 10 greedy episodes; the experiment's unit seeds for base seed 2017), and
//! one change per row. Prints:
//! 1. Phase I's regions: centre, tip height at the centre, time interval;
//! 2. the learned rewards' scale: along each demonstration, the shaping
//!    potential at the start and the end, the share of states where its
//!    logistic squash is between 0.05 and 0.95 (where it has a slope), the
//!    range of the local reward, and what the task reward is worth from the
//!    start (γ^(T−1));
//! 3. Max / AUC [95% interval] / final success of Q-learning, MaxEnt-IRL,
//!    SWIRL-MF and SWIRL-MB as shipped, with hand-placed regions at the
//!    authors' earlier sub-goal tip heights (0.7, 0.75, 0.8, then 1), and
//!    with the torque noise at 0 and at 0.3 N·m, with the shaping
//!    temperature at 100 and 10,000, with a stage-blind value function
//!    (one weight block for every stage; `-- shared` prints this row
//!    alone), and with the discount at 0.99 for every method;
//! 4. plain Q-learning's mean success curve over 200,000 steps;
//! 5. with `-- pump`: four hand-written energy-pumping controllers (torque
//!    = ±sign of one joint velocity), their success rate and episode length
//!    (100 episodes), and the four methods with 5 demonstrations of the
//!    most reliable one (ties: the shortest), Phase I as shipped. This
//!    demonstrator is not the paper's; it asks whether shorter, more
//!    regular demonstrations change the ranking.
use rayon::prelude::*;
use std::sync::Arc;
use swirl_core::{
    Demonstration, EllipsoidRegion, Model, PolicyLearner, PolicyTask, RewardLearner, RewardSeq,
    Segmentation, Segmenter, SingleSegment, Stage, TrainBudget, Trajectory, as_dyn, seed,
};
use swirl_envs::DomainConfig;
use swirl_policy::qlearn::potential;
use swirl_policy::{QLearner, QParams, Representation, RewardMode, StageEncoding};
use swirl_reward::{MaxEntLearner, MaxEntParams, QuadraticLearner, QuadraticParams};
use swirl_segment::{SegmentParams, TscSegmenter};

const SEEDS: usize = 10;
const BASE_SEED: u64 = 2017;
const STEPS: u64 = 50_000;
/// Student-t 97.5% quantile for 9 degrees of freedom.
const T9: f64 = 2.262;
/// The authors' earlier sub-goal tip heights.
const TIP_HEIGHTS: [f64; 4] = [0.7, 0.75, 0.8, 1.0];
/// Standard-deviation floor of a hand-placed region per column (rad, rad, rad/s, rad/s).
const SD_FLOOR: [f64; 4] = [0.1, 0.1, 0.5, 0.5];

fn unit_seed(base: u64, method: &str, seed_index: usize, point: usize) -> u64 {
    seed::derive(
        seed::derive(seed::derive_str(base, method), seed_index as u64),
        point as u64,
    )
}

fn tip(s: &[f64]) -> f64 {
    -s[0].cos() - (s[0] + s[1]).cos()
}

/// The experiment's Q-learning settings with the shaping temperature and the discount of a row.
fn q_params((temperature, discount): (f64, f64)) -> QParams {
    QParams {
        shaping_temperature: temperature,
        discount,
        alpha0: 0.7,
        n0: 700.0,
        representation: Representation::Rbf(Default::default()),
        reward_mode: RewardMode::Shaping,
        ..QParams::grid()
    }
}

/// Regions where each demonstration first reaches each tip height.
fn hand_placed(demos: &[Trajectory]) -> Segmentation {
    let d = 4;
    let mut transitions = vec![vec![]; demos.len()];
    let mut regions = vec![];
    for (j, &h) in TIP_HEIGHTS.iter().enumerate() {
        let mut pts = vec![];
        for (i, dm) in demos.iter().enumerate() {
            let t0 = if j == 0 { 0 } else { transitions[i][j - 1] };
            let t = (t0..dm.len())
                .find(|&t| tip(dm.state(t)) >= h)
                .unwrap_or(dm.len() - 1);
            transitions[i].push(t);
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
        let times: Vec<f64> = transitions.iter().map(|t| t[j] as f64).collect();
        let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        regions.push(EllipsoidRegion::new(mean, cov, [lo, hi], None).expect("a valid region"));
    }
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

/// (Max, AUC, final success) per seed.
fn run(
    c: &DomainConfig,
    demos: &[Trajectory],
    rewards: Option<Arc<dyn RewardSeq>>,
    method: &str,
    budget: TrainBudget,
    params: QParams,
) -> Vec<(f64, f64, f64, Vec<f64>)> {
    (0..SEEDS)
        .into_par_iter()
        .map(|i| {
            let mut env = c.build_env().expect("the domain builds");
            let dd = as_dyn(demos);
            let task = PolicyTask {
                demos: &dd,
                rewards: rewards.clone(),
                budget,
                seed: unit_seed(BASE_SEED, method, i, 0),
            };
            let t = QLearner::new(params.clone())
                .learn(env.as_mut(), &task)
                .expect("Q-learning runs");
            let succ = t.curve.points.iter().map(|p| p.success_rate).collect();
            (t.curve.max(), t.curve.auc(), t.curve.final_success(), succ)
        })
        .collect()
}

fn mean_ci(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, T9 * (var / n).sqrt())
}

fn cell(v: &[(f64, f64, f64, Vec<f64>)]) -> String {
    let max = mean_ci(&v.iter().map(|x| x.0).collect::<Vec<_>>()).0;
    let (auc, h) = mean_ci(&v.iter().map(|x| x.1).collect::<Vec<_>>());
    let fin = mean_ci(&v.iter().map(|x| x.2).collect::<Vec<_>>()).0;
    format!(
        "{max:.2} / {auc:.2} [{:.2}, {:.2}] / {fin:.2}",
        auc - h,
        auc + h
    )
}

struct Rewards {
    maxent: Arc<dyn RewardSeq>,
    mf: Arc<dyn RewardSeq>,
    mb: Arc<dyn RewardSeq>,
}

fn learn(
    demos: &[Trajectory],
    seg: &Segmentation,
    model: &dyn Model,
) -> (Arc<dyn RewardSeq>, Arc<dyn RewardSeq>) {
    let dd = as_dyn(demos);
    let mf: Arc<dyn RewardSeq> = Arc::from(
        QuadraticLearner::new(QuadraticParams::default())
            .expect("parameters")
            .learn(&dd, seg, None)
            .expect("Phase II")
            .expect("rewards"),
    );
    let mb: Arc<dyn RewardSeq> = Arc::from(
        MaxEntLearner::new(MaxEntParams::default())
            .expect("parameters")
            .learn(&dd, seg, Some(model))
            .expect("Phase II")
            .expect("rewards"),
    );
    (mf, mb)
}

/// The shaping potential along the demonstrations.
fn scale(label: &str, r: &dyn RewardSeq, demos: &[Trajectory]) {
    let p = q_params((1.0, 0.9));
    let (mut slope, mut n) = (0usize, 0usize);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ends = vec![];
    for d in demos {
        let mut stage = Stage::new();
        let mut first = None;
        let mut last = 0.0;
        for t in 0..d.len() {
            let x = d.state(t);
            if t > 0 {
                stage.observe(r, x);
            }
            let seg = stage.segment(r.len());
            let rbar = (0..3).map(|a| r.reward(seg, x, a)).sum::<f64>() / 3.0;
            lo = lo.min(rbar);
            hi = hi.max(rbar);
            let sig = 1.0 / (1.0 + (-rbar / p.shaping_temperature).exp());
            slope += (0.05..=0.95).contains(&sig) as usize;
            n += 1;
            let phi = potential(
                r,
                x,
                stage,
                3,
                p.shaping_scale,
                p.shaping_temperature,
                p.shaping_normalize,
            );
            first.get_or_insert(phi);
            last = phi;
        }
        ends.push(format!(
            "T = {}: Φ {:.3} → {:.3} ({} of {} sub-goals), γ^(T−1) = {:.1e}",
            d.len(),
            first.unwrap_or(0.0),
            last,
            stage.reached(),
            r.len(),
            p.discount.powi(d.len() as i32 - 1)
        ));
    }
    println!(
        "{label}: local reward R̄ in [{lo:.3}, {hi:.3}]; logistic slope (σ in [0.05, 0.95]) at {:.0}% of demonstration states",
        100.0 * slope as f64 / n as f64
    );
    for e in ends {
        println!("  {e}");
    }
}

/// Torque ±1 (actions 2 / 0) in the direction `sign · sign(velocity of joint)`.
struct Pump {
    joint: usize,
    sign: f64,
}

impl swirl_core::Policy for Pump {
    fn reset(&mut self) {}
    fn act(&mut self, obs: &[f64]) -> usize {
        if self.sign * obs[2 + self.joint] >= 0.0 {
            2
        } else {
            0
        }
    }
}

fn pump(c: &DomainConfig) {
    let model = c.build_model().expect("model").expect("acrobot model");
    let mut best: Option<(f64, f64, usize, f64)> = None;
    for joint in 0..2 {
        for sign in [1.0, -1.0] {
            let mut env = c.build_env().expect("env");
            let mut p = Pump { joint, sign };
            let (mut wins, mut len) = (0.0, 0.0);
            for e in 0..100u64 {
                env.reset(Some(seed::derive(5, e)));
                let mut t = 0;
                loop {
                    let o = env.step(swirl_core::Policy::act(&mut p, env.observation()));
                    t += 1;
                    if o.terminated || o.truncated {
                        break;
                    }
                }
                wins += env.success() as u8 as f64;
                len += t as f64;
            }
            println!(
                "pump: torque = {sign:+} sign(dtheta{}): success {:.2}, mean length {:.0}",
                joint + 1,
                wins / 100.0,
                len / 100.0
            );
            let key = (wins, -len);
            if best.is_none_or(|b| key > (b.0, b.1)) {
                best = Some((wins, -len, joint, sign));
            }
        }
    }
    let (_, _, joint, sign) = best.expect("four controllers");
    let mut env = c.build_env().expect("env");
    let demos = swirl_envs::demos::rollout_demos(env.as_mut(), &mut Pump { joint, sign }, 5, 1)
        .expect("pump demonstrations");
    let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();
    let dd = as_dyn(&demos);
    let phase1 = TscSegmenter::new(SegmentParams {
        window: 6,
        ..SegmentParams::default()
    })
    .expect("parameters")
    .segment(&dd)
    .expect("Phase I");
    println!(
        "pump demonstrations (torque = {sign:+} sign(dtheta{})): lengths {lens:?}; Phase I: {} regions, transitions {:?}",
        joint + 1,
        phase1.regions.len(),
        phase1.transitions
    );
    let single = SingleSegment::default().segment(&dd).expect("one segment");
    let maxent: Arc<dyn RewardSeq> = Arc::from(
        MaxEntLearner::new(MaxEntParams::default())
            .expect("parameters")
            .learn(&dd, &single, Some(model.as_ref()))
            .expect("Phase II")
            .expect("rewards"),
    );
    let (mf, mb) = learn(&demos, &phase1, model.as_ref());
    let b = TrainBudget::paper(STEPS);
    println!(
        "| pump demonstrations | {} | {} | {} | {} |",
        cell(&run(c, &demos, None, "q-learning", b, q_params((1.0, 0.9)))),
        cell(&run(
            c,
            &demos,
            Some(maxent),
            "maxent-irl",
            b,
            q_params((1.0, 0.9))
        )),
        cell(&run(
            c,
            &demos,
            Some(mf),
            "swirl-mf",
            b,
            q_params((1.0, 0.9))
        )),
        cell(&run(
            c,
            &demos,
            Some(mb),
            "swirl-mb",
            b,
            q_params((1.0, 0.9))
        )),
    );
}

/// SWIRL's rewards with a stage-blind value function (one weight block for
/// every stage, `StageEncoding::Shared`): what the per-stage blocks cost.
fn shared_row(c: &DomainConfig, demos: &[Trajectory], r: &Rewards, b: TrainBudget) {
    let mut p = q_params((1.0, 0.9));
    if let Representation::Rbf(rbf) = &mut p.representation {
        rbf.encoding = StageEncoding::Shared;
    }
    println!(
        "| stage-blind value function (one weight block for every stage) | - | {} | {} | {} |",
        cell(&run(
            c,
            demos,
            Some(r.maxent.clone()),
            "maxent-irl",
            b,
            p.clone()
        )),
        cell(&run(c, demos, Some(r.mf.clone()), "swirl-mf", b, p.clone())),
        cell(&run(c, demos, Some(r.mb.clone()), "swirl-mb", b, p)),
    );
}

fn main() {
    let c = DomainConfig::from_name("acrobot").expect("acrobot");
    if std::env::args().nth(1).as_deref() == Some("pump") {
        pump(&c);
        return;
    }
    let only_shared = std::env::args().nth(1).as_deref() == Some("shared");
    let model = c.build_model().expect("model").expect("acrobot model");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/demos/acrobot");
    let demos = swirl_core::io::read_demos(&[std::path::PathBuf::from(dir)]).expect("demos");
    let dd = as_dyn(&demos);
    let phase1 = TscSegmenter::new(SegmentParams {
        window: 6,
        ..SegmentParams::default()
    })
    .expect("parameters")
    .segment(&dd)
    .expect("Phase I");
    println!("Phase I: {} regions", phase1.regions.len());
    for r in &phase1.regions {
        let v = serde_json::to_value(r).expect("a region serializes");
        let m: Vec<f64> = (0..4)
            .map(|i| v["mean"][i].as_f64().unwrap_or(f64::NAN))
            .collect();
        let sd: Vec<f64> = (0..4)
            .map(|i| v["covariance"][i][i].as_f64().unwrap_or(f64::NAN).sqrt())
            .collect();
        println!(
            "  centre ({:.2}, {:.2}, {:.2}, {:.2}) sd ({:.2}, {:.2}, {:.2}, {:.2}), tip height at centre {:.2}, steps {:?}",
            m[0],
            m[1],
            m[2],
            m[3],
            sd[0],
            sd[1],
            sd[2],
            sd[3],
            tip(&m),
            r.time()
        );
    }
    let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();
    println!(
        "demonstration lengths {lens:?}; transitions {:?}",
        phase1.transitions
    );
    let hand = hand_placed(&demos);
    println!("hand-placed tip-height transitions {:?}", hand.transitions);
    let single = SingleSegment::default().segment(&dd).expect("one segment");
    let maxent: Arc<dyn RewardSeq> = Arc::from(
        MaxEntLearner::new(MaxEntParams::default())
            .expect("parameters")
            .learn(&dd, &single, Some(model.as_ref()))
            .expect("Phase II")
            .expect("rewards"),
    );
    let (mf, mb) = learn(&demos, &phase1, model.as_ref());
    let shipped = Rewards { maxent, mf, mb };
    let (hmf, hmb) = learn(&demos, &hand, model.as_ref());
    println!();
    scale("SWIRL-MF (Phase I)", shipped.mf.as_ref(), &demos);
    scale("SWIRL-MB (Phase I)", shipped.mb.as_ref(), &demos);
    scale("MaxEnt-IRL (one segment)", shipped.maxent.as_ref(), &demos);
    scale("SWIRL-MF (tip heights)", hmf.as_ref(), &demos);
    println!("\n| row | Q-learning | MaxEnt-IRL | SWIRL-MF | SWIRL-MB |\n|---|---|---|---|---|");
    let b = TrainBudget::paper(STEPS);
    if only_shared {
        shared_row(&c, &demos, &shipped, b);
        return;
    }
    for (label, noise) in [
        ("shipped (noise 0.1)", 0.1),
        ("torque noise 0", 0.0),
        ("torque noise 0.3", 0.3),
    ] {
        let mut cn = c.clone();
        cn.set("noise", &format!("{noise}")).expect("noise");
        println!(
            "| {label} | {} | {} | {} | {} |",
            cell(&run(
                &cn,
                &demos,
                None,
                "q-learning",
                b,
                q_params((1.0, 0.9))
            )),
            cell(&run(
                &cn,
                &demos,
                Some(shipped.maxent.clone()),
                "maxent-irl",
                b,
                q_params((1.0, 0.9))
            )),
            cell(&run(
                &cn,
                &demos,
                Some(shipped.mf.clone()),
                "swirl-mf",
                b,
                q_params((1.0, 0.9))
            )),
            cell(&run(
                &cn,
                &demos,
                Some(shipped.mb.clone()),
                "swirl-mb",
                b,
                q_params((1.0, 0.9))
            )),
        );
    }
    println!(
        "| hand-placed tip heights 0.7, 0.75, 0.8, 1 | - | - | {} | {} |",
        cell(&run(
            &c,
            &demos,
            Some(hmf.clone()),
            "swirl-mf",
            b,
            q_params((1.0, 0.9))
        )),
        cell(&run(
            &c,
            &demos,
            Some(hmb.clone()),
            "swirl-mb",
            b,
            q_params((1.0, 0.9))
        )),
    );
    for t in [100.0, 10_000.0] {
        println!(
            "| shaping temperature {t} (default 1) | - | {} | {} | {} |",
            cell(&run(
                &c,
                &demos,
                Some(shipped.maxent.clone()),
                "maxent-irl",
                b,
                q_params((t, 0.9))
            )),
            cell(&run(
                &c,
                &demos,
                Some(shipped.mf.clone()),
                "swirl-mf",
                b,
                q_params((t, 0.9))
            )),
            cell(&run(
                &c,
                &demos,
                Some(shipped.mb.clone()),
                "swirl-mb",
                b,
                q_params((t, 0.9))
            )),
        );
    }
    shared_row(&c, &demos, &shipped, b);
    let g = (1.0, 0.99);
    println!(
        "| discount 0.99 for every method (default 0.9) | {} | {} | {} | {} |",
        cell(&run(&c, &demos, None, "q-learning", b, q_params(g))),
        cell(&run(
            &c,
            &demos,
            Some(shipped.maxent.clone()),
            "maxent-irl",
            b,
            q_params(g)
        )),
        cell(&run(
            &c,
            &demos,
            Some(shipped.mf.clone()),
            "swirl-mf",
            b,
            q_params(g)
        )),
        cell(&run(
            &c,
            &demos,
            Some(shipped.mb.clone()),
            "swirl-mb",
            b,
            q_params(g)
        )),
    );
    let long = TrainBudget {
        steps: 200_000,
        eval_every: 10_000,
        eval_episodes: 10,
    };
    let q = run(&c, &demos, None, "q-learning", long, q_params((1.0, 0.9)));
    let curve: Vec<String> = (0..20)
        .map(|k| {
            format!(
                "{:.2}",
                q.iter().map(|x| x.3[k]).sum::<f64>() / SEEDS as f64
            )
        })
        .collect();
    println!(
        "\nplain Q-learning, 200,000 steps, mean success every 10,000 steps: {}",
        curve.join(" ")
    );
}

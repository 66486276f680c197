//! Where do SWIRL's greedy parking episodes end? A measurement, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example parking_trace -- [mb|mf] [pp-po|pp-fo] [SEEDS]
//! ```
//!
//! Runs SWIRL as `envs/pp-po.ron` does (default Phase I on the committed
//! PP-FO demonstrations, the regions marginalized onto the observed columns
//! for PP-PO; MaxEnt-IRL rewards on the domain's model for `mb`, quadratic
//! rewards for `mf`; Q-learning with the car settings and potential-based
//! shaping, 250,000 steps), then rolls out 50 greedy episodes of each seed's
//! final policy and counts how they end: parked, crashed or timed out, by
//! the number of sub-goals reached. docs/RESULTS.md (PP-PO) quotes it.
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use swirl_core::{
    PolicyTask, RewardLearner, RewardSeq, Segmenter, TrainBudget, Trajectory, as_dyn, io, seed,
};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QParams, RewardMode};
use swirl_reward::{MaxEntLearner, MaxEntParams, QuadraticLearner, QuadraticParams};
use swirl_segment::{SegmentParams, TscSegmenter};

type Res<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mb = args.first().is_none_or(|a| a == "mb");
    let domain = args.get(1).cloned().unwrap_or_else(|| "pp-po".into());
    let seeds: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(3);
    // The default (calibrated) layout and its demonstrations.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/demos/pp-fo");
    let demos = io::read_demos(&[PathBuf::from(dir)])?;
    let seg = TscSegmenter::new(SegmentParams::default())?.segment(&as_dyn(&demos))?;
    let cfg = DomainConfig::from_name(&domain)?;
    let mut env = cfg.build_env()?;
    // The observed columns: PP-PO drops the speed (the last column); the
    // regions are marginalized onto them, as the experiment runner does.
    let keep: Vec<usize> = (0..env.obs_dim()).collect();
    let projected: Vec<Trajectory> = demos
        .iter()
        .map(|d| d.select_columns(&keep))
        .collect::<swirl_core::Result<_>>()?;
    let pseg = seg.marginal(&keep)?;
    let dd = as_dyn(&projected);
    let rewards: Arc<dyn RewardSeq> = if mb {
        let model = cfg.build_model()?.ok_or("the domain has no model")?;
        let learner = MaxEntLearner::new(MaxEntParams::default())?;
        Arc::from(
            learner
                .learn(&dd, &pseg, Some(model.as_ref()))?
                .ok_or("no rewards")?,
        )
    } else {
        let learner = QuadraticLearner::new(QuadraticParams::default())?;
        Arc::from(learner.learn(&dd, &pseg, None)?.ok_or("no rewards")?)
    };
    let mut params = QParams::car();
    params.reward_mode = RewardMode::Shaping;
    let mut ends: BTreeMap<(&str, usize), usize> = BTreeMap::new();
    let mut best = Vec::new();
    for s in 0..seeds {
        let task = PolicyTask {
            demos: &dd,
            rewards: Some(rewards.clone()),
            budget: TrainBudget {
                steps: 250_000,
                eval_every: 12_500,
                eval_episodes: 10,
            },
            seed: seed::derive_str(s, "parking-trace"),
        };
        let (mut policy, curve) = QLearner::new(params.clone()).learn_q(env.as_mut(), &task)?;
        best.push(curve.max());
        for ep in 0..50 {
            env.reset(Some(seed::derive(
                seed::derive_str(s, "trace-episodes"),
                ep,
            )));
            swirl_core::Policy::reset(&mut policy);
            let mut reached = 0;
            let mut end = "timeout";
            for _ in 0..env.max_steps() {
                let a = swirl_core::Policy::act(&mut policy, env.observation());
                let out = env.step(a);
                reached = reached.max(policy.stage().reached());
                if out.terminated {
                    end = if env.success() { "parked" } else { "crashed" };
                    break;
                }
                if out.truncated {
                    break;
                }
            }
            *ends.entry((end, reached)).or_insert(0) += 1;
        }
    }
    println!(
        "{domain}, SWIRL-{}, {} sub-goals, {seeds} seeds x 50 greedy episodes after 250,000 steps",
        if mb { "MB" } else { "MF" },
        rewards.len()
    );
    println!("best success of each seed's curve: {best:?}");
    println!("| end | sub-goals reached | episodes |\n|---|---|---|");
    for ((end, reached), n) in &ends {
        println!("| {end} | {reached} | {n} |");
    }
    Ok(())
}

//! Where a learned SWIRL policy's stage stands when a grid task's goals are
//! reached: a diagnostic of the augmented state, not a feature.
//!
//! ```text
//! cargo run --release -p swirl-cli --example stage_trace -- DIR [DOMAIN] [EPISODES]
//! ```
//!
//! `DIR` is the output of `swirl train DOMAIN --method swirl` (its
//! `policy.json` and `rewards.json`); DOMAIN is a grid domain (default
//! `gridworld`). Runs EPISODES greedy episodes (default 100, environment
//! seeds 0..EPISODES) and prints, per episode outcome, how often it occurs and
//! the policy's stage (sub-goals reached, of k) when the episode ended and
//! when each of the task's goals was reached.
use std::collections::BTreeMap;
use std::sync::Arc;

use swirl_core::{Env, Policy, RewardSeq};
use swirl_envs::DomainConfig;
use swirl_envs::grid::{GridParams, GridWorld};
use swirl_policy::{QModel, QPolicy};
use swirl_reward::LearnedRewards;

#[derive(serde::Deserialize)]
enum PolicyFile {
    Q(QModel),
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).expect("DIR"));
    let name = args.get(2).cloned().unwrap_or_else(|| "gridworld".into());
    let episodes: u64 = args.get(3).map_or(100, |s| s.parse().expect("EPISODES"));
    let PolicyFile::Q(model) = serde_json::from_str(
        &std::fs::read_to_string(dir.join("policy.json")).expect("policy.json"),
    )
    .expect("a Q policy");
    let rewards: Arc<dyn RewardSeq> =
        Arc::new(LearnedRewards::read(&dir.join("rewards.json")).expect("rewards.json"));
    let k = rewards.len();
    let map = DomainConfig::from_name(&name)
        .expect("domain")
        .grid_map()
        .expect("map")
        .expect("a grid domain");
    let mut env = GridWorld::new(&name, map, GridParams::default()).expect("env");
    let mut policy = QPolicy::new(model, Some(rewards.clone())).expect("policy");
    // `SWIRL_PHI_STAGE=J`: the shaping potential of stage J on every cell
    // (rows: the second coordinate, columns: the first), then exit.
    if let Some(j) = std::env::var("SWIRL_PHI_STAGE")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let qp = swirl_policy::QParams::default();
        let mut stage = swirl_core::Stage::new();
        while stage.reached() < j.min(k) {
            let c = rewards.region(stage.reached()).center().to_vec();
            stage.observe(&*rewards, &c);
        }
        let bounds = env.obs_bounds();
        let (hi0, hi1) = (bounds[0].1 as usize, bounds[1].1 as usize);
        for y in 0..=hi1 {
            let row: Vec<String> = (0..=hi0)
                .map(|x| {
                    let phi = swirl_policy::qlearn::potential(
                        &*rewards,
                        &[x as f64, y as f64],
                        stage,
                        4,
                        qp.shaping_scale,
                        qp.shaping_temperature,
                        qp.shaping_normalize,
                    );
                    format!("{phi:.4}")
                })
                .collect();
            println!("{}", row.join(" "));
        }
        return;
    }
    // outcome -> (count, stage at each goal, final stage) histograms
    let mut table: BTreeMap<String, usize> = BTreeMap::new();
    let trace = std::env::var_os("SWIRL_TRACE").is_some();
    for ep in 0..episodes {
        env.reset(Some(ep));
        policy.reset();
        let mut at_goal: Vec<usize> = Vec::new();
        let mut goals = env.goals_reached();
        loop {
            let obs = env.observation().to_vec();
            let a = policy.act(&obs);
            if trace && ep == 0 {
                let st = policy.stage().reached();
                let q = policy.q_values(&obs, st).expect("q").to_vec();
                let qp = swirl_policy::QParams::default();
                let phi = swirl_policy::qlearn::potential(
                    &*rewards,
                    &obs,
                    policy.stage(),
                    q.len(),
                    qp.shaping_scale,
                    qp.shaping_temperature,
                    qp.shaping_normalize,
                );
                println!("obs {obs:?} stage {st} action {a} q {q:.3?} potential {phi:.4}");
            }
            let out = env.step(a);
            // The policy advances its stage when it next acts; mirror it here.
            let mut st = policy.stage();
            st.observe(&*rewards, env.observation());
            if env.goals_reached() > goals {
                goals = env.goals_reached();
                at_goal.push(st.reached());
            }
            if out.terminated || out.truncated {
                let end = if env.success() {
                    "success"
                } else if out.terminated {
                    "pit"
                } else {
                    "time limit"
                };
                let key = format!(
                    "{end}: goals {goals}, stage at each goal {at_goal:?}, final stage {} of {k}",
                    st.reached()
                );
                *table.entry(key).or_default() += 1;
                break;
            }
        }
    }
    println!("{} greedy episodes of {name} ({k} regions)", episodes);
    for (key, n) in &table {
        println!("{n:>5}  {key}");
    }
}

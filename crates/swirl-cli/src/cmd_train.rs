//! `swirl train`: Phase III, learn a policy on a domain.
//!
//! Methods: `swirl` (Q-learning on the augmented state with the learned
//! rewards of `--rewards`), `q` (plain Q-learning on the true reward) and
//! `svm` (the supervised baseline fitted to the `--demos` pairs). Writes
//! `DIR/policy.json` (or `.ron`), `DIR/curve.csv`
//! (`step,mean_return,success_rate`) and `DIR/summary.json`, each atomically.
use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use swirl_core::io::{Format, atomic_write, read_demos, read_value, write_value};
use swirl_core::{LearningCurve, PolicyTask, RewardSeq, TrainBudget, as_dyn};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QModel, QParams, SvmLearner, SvmParams, SvmPolicy};
use swirl_reward::LearnedRewards;

use crate::CliResult;

/// Arguments of `swirl train`.
#[derive(clap::Args)]
pub struct Args {
    /// The domain (see `swirl env list`).
    pub domain: String,
    /// Demonstration files or directories (needed by `--method svm`).
    #[arg(long, num_args = 1..)]
    pub demos: Vec<PathBuf>,
    /// Learned rewards (`swirl reward` output; needed by `--method swirl`).
    #[arg(long, value_name = "FILE")]
    pub rewards: Option<PathBuf>,
    /// `swirl` (augmented Q-learning on the learned rewards), `q` (plain
    /// Q-learning on the true reward) or `svm` (supervised baseline).
    #[arg(long, default_value = "swirl", value_name = "swirl|q|svm")]
    pub method: String,
    /// Learning steps.
    #[arg(long)]
    pub steps: u64,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluate every this many steps (default: steps / 20, the paper's).
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Greedy evaluation episodes per point (default 10, the paper's).
    #[arg(long, default_value_t = 10)]
    pub eval_episodes: usize,
    /// Learner parameters (JSON or RON): `QParams` for swirl/q, `SvmParams`
    /// for svm. Unknown fields are rejected. Default: the authors' grid
    /// settings on grid domains, their car settings elsewhere.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Override a domain parameter, `KEY=VALUE` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Format of the policy file (default json).
    #[arg(long, value_name = "json|ron")]
    pub format: Option<String>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// What `swirl train` writes as the policy.
// One value per run: boxing the large variant buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Serialize, Deserialize)]
pub enum PolicyFile {
    /// A greedy Q-policy (swirl or q). Its stage tracking needs the rewards
    /// file it was learned with.
    Q(QModel),
    /// A fitted SVM policy.
    Svm(SvmPolicy),
}

#[derive(Serialize)]
struct Summary<'a> {
    domain: &'a str,
    method: &'a str,
    seed: u64,
    steps: u64,
    points: usize,
    auc: f64,
    max: f64,
    final_success: f64,
    /// Learning episodes finished (0 for the SVM, which does not explore).
    learning_episodes: u64,
    /// Learning episodes that completed the task.
    learning_successes: u64,
}

/// Run `swirl train`.
pub fn run(args: Args) -> CliResult {
    let format = match args.format.as_deref() {
        None | Some("json") => Format::Json,
        Some("ron") => Format::Ron,
        Some(s) => return Err(format!("--format must be json or ron, not `{s}`").into()),
    };
    let mut config = DomainConfig::from_name(&args.domain)?;
    for kv in &args.set {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("--set expects KEY=VALUE, got `{kv}`"))?;
        config.set(k, v)?;
    }
    let mut env = config.build_env()?;
    let budget = TrainBudget {
        steps: args.steps,
        eval_every: args
            .eval_every
            .unwrap_or_else(|| TrainBudget::paper(args.steps).eval_every),
        eval_episodes: args.eval_episodes,
    };
    budget.validate()?;
    let demos = if args.demos.is_empty() {
        vec![]
    } else {
        read_demos(&args.demos)?
    };
    let demo_refs = as_dyn(&demos);

    let (policy, curve): (PolicyFile, LearningCurve) = match args.method.as_str() {
        "swirl" | "q" => {
            let rewards: Option<Arc<dyn RewardSeq>> = if args.method == "swirl" {
                let path = args.rewards.as_ref().ok_or(
                    "--method swirl needs --rewards FILE (the output of `swirl reward`); use --method q for plain Q-learning",
                )?;
                let r = LearnedRewards::read(path)?;
                Some(Arc::new(r))
            } else {
                if args.rewards.is_some() {
                    return Err("--method q learns on the true reward; drop --rewards or use --method swirl".into());
                }
                None
            };
            let params: QParams = match &args.params {
                Some(p) => read_value(p)?,
                None if env.n_discrete_states().is_some() => QParams::grid(),
                None => QParams::car(),
            };
            let task = PolicyTask {
                demos: &demo_refs,
                rewards,
                budget,
                seed: args.seed,
            };
            let (pol, curve) = QLearner::new(params).learn_q(env.as_mut(), &task)?;
            (PolicyFile::Q(pol.model().clone()), curve)
        }
        "svm" => {
            if demos.is_empty() {
                return Err("--method svm needs --demos (demonstrations with actions)".into());
            }
            let params: SvmParams = match &args.params {
                Some(p) => read_value(p)?,
                None => SvmParams::default(),
            };
            let task = PolicyTask {
                demos: &demo_refs,
                rewards: None,
                budget,
                seed: args.seed,
            };
            let (fit, curve) = SvmLearner::new(params).learn_svm(env.as_mut(), &task)?;
            (PolicyFile::Svm(fit.policy), curve)
        }
        other => return Err(format!("--method must be swirl, q or svm, not `{other}`").into()),
    };

    let ext = if format == Format::Ron { "ron" } else { "json" };
    write_value(
        &args.out.join(format!("policy.{ext}")),
        &policy,
        Some(format),
    )?;
    atomic_write(&args.out.join("curve.csv"), curve.to_csv().as_bytes())?;
    let summary = Summary {
        domain: &args.domain,
        method: &args.method,
        seed: args.seed,
        steps: args.steps,
        points: curve.points.len(),
        auc: curve.auc(),
        max: curve.max(),
        final_success: curve.final_success(),
        learning_episodes: curve.learning_episodes,
        learning_successes: curve.learning_successes,
    };
    write_value(&args.out.join("summary.json"), &summary, Some(Format::Json))?;
    println!(
        "{} on {}: {} points, AUC {:.4}, max {:.4}, final success {:.2}, task completed in {} of {} learning episodes -> {}",
        args.method,
        args.domain,
        curve.points.len(),
        curve.auc(),
        curve.max(),
        curve.final_success(),
        curve.learning_successes,
        curve.learning_episodes,
        args.out.display()
    );
    Ok(())
}

//! `swirl train`: Phase III, learn a policy on a domain.
//!
//! Methods: `swirl` (Q-learning on the augmented state with the learned
//! rewards of `--rewards`; without `--rewards`, Phases I and II run first on
//! `--demos`), `q` (plain Q-learning on the true reward) and `svm` (the
//! supervised baseline fitted to the `--demos` pairs). Every phase takes
//! the settings of `--preset` (default: the domain's experiment file, see
//! [`swirl_lab::preset`]). Writes `DIR/policy.json` (or `.ron`), `DIR/curve.csv`
//! (`step,mean_return,success_rate`) and `DIR/summary.json`, each
//! atomically, and, when Phases I and II ran, `DIR/segmentation.json` and
//! `DIR/rewards.json`.
use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use swirl_core::io::{Format, atomic_write, read_demos_with, write_value};
use swirl_core::{LearningCurve, PolicyTask, RewardSeq, TrainBudget, Trajectory, as_dyn};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QModel, QParams, SvmLearner, SvmParams, SvmPolicy};
use swirl_reward::LearnedRewards;

use crate::CliResult;
use swirl_lab::preset::Preset;

/// Arguments of `swirl train`.
#[derive(clap::Args)]
pub struct Args {
    /// The domain (see `swirl env list`).
    pub domain: String,
    /// Demonstration files or directories (needed by `--method svm`, and by
    /// `--method swirl` without `--rewards`).
    #[arg(long, num_args = 1..)]
    pub demos: Vec<PathBuf>,
    /// The Parquet list column holding the state (default
    /// `observation.state`); only Parquet inputs have one, so naming it for
    /// another format is an error.
    #[arg(long, value_name = "NAME")]
    pub column: Option<String>,
    /// Learned rewards (`swirl reward` output). Without it, `--method swirl`
    /// runs Phases I and II on `--demos` itself.
    #[arg(long, value_name = "FILE")]
    pub rewards: Option<PathBuf>,
    /// Settings of every phase: an experiment name or file (its `segment`,
    /// `maxent`, `quadratic`, `q` and `svm`), or `paper` (the paper's own:
    /// library defaults, learned rewards replacing the true reward).
    /// Default: the experiment named like the domain, else `paper`.
    #[arg(long, value_name = "NAME|FILE|paper")]
    pub preset: Option<String>,
    /// Phase II when `--method swirl` runs it: `maxent` (MaxEnt-IRL on the
    /// domain's dynamics model) or `quadratic` (model-free). Default:
    /// `maxent` when the domain has a model.
    #[arg(long, value_name = "maxent|quadratic")]
    pub reward_learner: Option<String>,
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
    /// for svm. Unknown fields are rejected. Default: the preset's.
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
        read_demos_with(&args.demos, &crate::read_options(&args.column))?
    };
    let demo_refs = as_dyn(&demos);
    if !matches!(args.method.as_str(), "swirl" | "q" | "svm") {
        return Err(format!("--method must be swirl, q or svm, not `{}`", args.method).into());
    }
    if args.reward_learner.is_some() && (args.method != "swirl" || args.rewards.is_some()) {
        return Err(
            "--reward-learner applies only to --method swirl without --rewards (when Phase II runs here)"
                .into(),
        );
    }
    let preset = Preset::choose(args.preset.as_deref(), &args.domain)?;

    let (policy, curve): (PolicyFile, LearningCurve) = match args.method.as_str() {
        "swirl" | "q" => {
            let mut train_demos = demos.clone();
            let rewards: Option<Arc<dyn RewardSeq>> = if args.method == "swirl" {
                match &args.rewards {
                    Some(path) => Some(Arc::new(LearnedRewards::read(path)?)),
                    None => {
                        if demos.is_empty() {
                            return Err("--method swirl needs --demos DIR (Phases I and II run on them) or --rewards FILE (the output of `swirl reward`); use --method q for plain Q-learning".into());
                        }
                        let (d, r) =
                            phases_one_two(&args, &config, &preset, &demos, &env.obs_names())?;
                        train_demos = d;
                        Some(Arc::new(r))
                    }
                }
            } else {
                if args.rewards.is_some() {
                    return Err("--method q learns on the true reward; drop --rewards or use --method swirl".into());
                }
                None
            };
            let params: QParams = match &args.params {
                Some(p) => crate::read_params(p, QParams::validate)?,
                None => preset.q_params(env.n_discrete_states().is_some()),
            };
            let train_refs = as_dyn(&train_demos);
            let task = PolicyTask {
                demos: &train_refs,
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
                Some(p) => crate::read_params(p, SvmParams::validate)?,
                None => preset.svm.clone(),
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
        other => unreachable!("method `{other}` checked above"),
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

/// Phases I and II on `--demos` (`swirl_lab::phases`, the step Python's
/// `train` runs too), their outputs written beside the policy.
fn phases_one_two(
    args: &Args,
    config: &DomainConfig,
    preset: &Preset,
    demos: &[Trajectory],
    obs: &[String],
) -> Result<(Vec<Trajectory>, LearnedRewards), Box<dyn std::error::Error>> {
    use swirl_lab::phases::{self, ChoiceError};
    let model = config.build_model()?;
    let learner = phases::choose_reward_learner(args.reward_learner.as_deref(), model.is_some())
        .map_err(|e| match e {
            ChoiceError::Unknown(s) => {
                format!("--reward-learner must be maxent or quadratic, not `{s}`")
            }
            ChoiceError::NoModel => format!(
                "domain `{}` has no dynamics model for MaxEnt-IRL; use --reward-learner quadratic",
                args.domain
            ),
        })?;
    let out = phases::phases_one_two(preset, demos, Some(obs), model.as_deref(), learner)?;
    // A number of regions the seed decides is worth a line.
    for m in &out.warnings {
        eprintln!("swirl: warning: Phase I: {m}");
    }
    write_value(
        &args.out.join("segmentation.json"),
        &out.segmentation,
        Some(Format::Json),
    )?;
    out.rewards
        .write(&args.out.join("rewards.json"), Some(Format::Json))?;
    println!(
        "Phase I: {} regions from {} demonstrations; Phase II: {} local rewards ({}); settings of {}",
        out.segmentation.len(),
        out.demos.len(),
        out.rewards.len(),
        learner.name(),
        preset.source
    );
    Ok((out.demos, out.rewards))
}

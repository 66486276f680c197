//! `swirl reward`: Phase II, one local reward per segment.
//!
//! Without `--model` the model-free quadratic reward is learned; with
//! `--model DOMAIN` MaxEnt-IRL runs per segment on the domain's exact
//! tabular model or on a grid discretization of its dynamics. The result
//! (regions and rewards) is written as JSON or RON.
use std::path::PathBuf;

use swirl_core::io::{Format, read_demos_with, read_value};
use swirl_core::{Model, RewardSeq, Segmentation, TransitionRegion, as_dyn};
use swirl_envs::DomainConfig;
use swirl_reward::{
    LearnedRewards, LocalReward, MaxEntLearner, MaxEntParams, QuadraticLearner, QuadraticParams,
};

use crate::CliResult;

/// Arguments of `swirl reward`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration files or directories (CSV, JSON, RON, .npy, .npz,
    /// Parquet), in the order the segmentation was computed on.
    #[arg(long, num_args = 1.., required = true)]
    pub demos: Vec<PathBuf>,
    /// The Parquet list column holding the state (default
    /// `observation.state`); only Parquet inputs have one, so naming it for
    /// another format is an error.
    #[arg(long, value_name = "NAME")]
    pub column: Option<String>,
    /// The segmentation (`swirl segment` output, JSON or RON).
    #[arg(long)]
    pub segmentation: PathBuf,
    /// Learn with MaxEnt-IRL on this domain's dynamics model (see `swirl env
    /// list`); without it the model-free quadratic reward is learned.
    #[arg(long, value_name = "DOMAIN")]
    pub model: Option<String>,
    /// Override a domain parameter, `KEY=VALUE` (repeatable; with `--model`).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "model")]
    pub set: Vec<String>,
    /// Learner parameters (JSON or RON): `QuadraticParams` without `--model`,
    /// `MaxEntParams` with it. Unknown fields are rejected.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Take the learner's parameters (`quadratic`, or `maxent` with
    /// `--model`) from an experiment: a name (e.g. `gridworld`) or file.
    #[arg(long, value_name = "NAME|FILE", conflicts_with = "params")]
    pub preset: Option<String>,
    /// Seed of the discretization's sample points (MaxEnt-IRL on a continuous domain).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output format (default: from the extension of `--out`).
    #[arg(long, value_name = "json|ron")]
    pub format: Option<String>,
    /// Where to write the rewards.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `swirl reward`.
pub fn run(args: Args) -> CliResult {
    let format = match args.format.as_deref() {
        None => None,
        Some(s) => match Format::parse(s) {
            Some(f @ (Format::Json | Format::Ron)) => Some(f),
            _ => return Err(format!("--format must be json or ron, not `{s}`").into()),
        },
    };
    if format.is_none()
        && !matches!(
            Format::from_path(&args.out),
            Some(Format::Json | Format::Ron)
        )
    {
        return Err(format!(
            "{}: cannot tell the format: use a .json or .ron extension or --format",
            args.out.display()
        )
        .into());
    }
    let demos = read_demos_with(&args.demos, &crate::read_options(&args.column))?;
    let segmentation: Segmentation = read_value(&args.segmentation)?;
    let dyn_demos = as_dyn(&demos);
    let rewards = match &args.model {
        None => {
            if args.seed.is_some() {
                return Err("--seed only applies with --model (MaxEnt-IRL)".into());
            }
            let params: QuadraticParams = match (&args.params, &args.preset) {
                (Some(p), _) => crate::read_params(p, QuadraticParams::validate)?,
                (None, Some(name)) => swirl_lab::preset::Preset::load(name)?.quadratic,
                (None, None) => QuadraticParams::default(),
            };
            QuadraticLearner::new(params)?.learn_rewards(&dyn_demos, &segmentation)?
        }
        Some(name) => {
            let mut config = DomainConfig::from_name(name)?;
            for kv in &args.set {
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| format!("--set expects KEY=VALUE, got `{kv}`"))?;
                config.set(k.trim(), v.trim())?;
            }
            let model: Box<dyn Model> = config
                .build_model()?
                .ok_or_else(|| format!("domain `{name}` has no dynamics model for MaxEnt-IRL"))?;
            let mut params: MaxEntParams = match (&args.params, &args.preset) {
                (Some(p), _) => crate::read_params(p, |v: &MaxEntParams| {
                    MaxEntLearner::new(v.clone()).map(|_| ())
                })?,
                (None, Some(name)) => swirl_lab::preset::Preset::load(name)?.maxent,
                (None, None) => MaxEntParams::default(),
            };
            if let Some(s) = args.seed {
                params.grid.seed = s;
            }
            MaxEntLearner::new(params)?.learn_rewards(&dyn_demos, &segmentation, Some(&*model))?
        }
    };
    rewards.write(&args.out, format)?;
    summarize(&rewards, &args.out);
    Ok(())
}

fn summarize(rewards: &LearnedRewards, out: &std::path::Path) {
    println!(
        "{} local rewards ({}) written to {}",
        rewards.len(),
        rewards.method(),
        out.display()
    );
    for (j, s) in rewards.segments().iter().enumerate() {
        match (&s.reward, &s.fit) {
            (LocalReward::Linear { .. }, Some(f)) => {
                println!(
                    "  segment {j}: {} states, horizon {}, {} model states, {} iterations, feature gap {:.1e}{}",
                    f.states,
                    f.horizon,
                    f.model_states,
                    f.iterations,
                    f.gap,
                    if f.converged {
                        ""
                    } else {
                        " (iteration cap reached before the tolerance)"
                    }
                );
            }
            _ => println!("  segment {j}: target {:?}", s.region.center()),
        }
    }
}

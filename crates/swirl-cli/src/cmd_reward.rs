//! `swirl reward`: Phase II, one local reward per segment.
//!
//! Without `--model` the model-free quadratic reward is learned; with
//! `--model DOMAIN` MaxEnt-IRL runs per segment on the domain's exact
//! tabular model or on a grid discretization of its dynamics. The result
//! (regions and rewards) is written as JSON or RON.
use std::path::PathBuf;

use swirl_core::io::{Format, read_demos_with, read_value};
use swirl_core::{Demonstration, Model, RewardSeq, Segmentation, TransitionRegion, as_dyn};
use swirl_envs::DomainConfig;
use swirl_reward::{
    LearnModel, LearnedRewards, LocalReward, Locate, MaxEntLearner, MaxEntParams, QuadraticLearner,
    QuadraticParams, QualityParams, SegmentStart, reach_quality,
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
    /// Override a domain parameter, `KEY=VALUE` (repeatable; with `--model`
    /// or `--check-on`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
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
    /// Run the reach check of the model-free reward on this domain (its
    /// environment, and the model MaxEnt-IRL would use); with `--model` the
    /// check always runs on that domain.
    #[arg(long, value_name = "DOMAIN", conflicts_with = "model")]
    pub check_on: Option<String>,
    /// Rollouts per start state of the reach check (0 skips it). With a
    /// model (`--model`), every segment's reward is solved on the model
    /// MaxEnt-IRL uses and rolled out in the domain's environment from the
    /// segment's start states (docs/REWARDS.md, "Reward quality").
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub rollouts: usize,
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
    let full = read_demos_with(&args.demos, &crate::read_options(&args.column))?;
    let full_segmentation: Segmentation = read_value(&args.segmentation)?;
    if args.model.is_none() && args.check_on.is_none() && !args.set.is_empty() {
        return Err("--set needs a domain: give --model or --check-on".into());
    }
    let config = match args.model.as_ref().or(args.check_on.as_ref()) {
        None => None,
        Some(name) => {
            let mut config = DomainConfig::from_name(name)?;
            for kv in &args.set {
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| format!("--set expects KEY=VALUE, got `{kv}`"))?;
                config.set(k.trim(), v.trim())?;
            }
            Some(config)
        }
    };
    let env = config.as_ref().map(|c| c.build_env()).transpose()?;
    // Demonstrations with more columns than the domain observes (PP-FO's for
    // PP-PO) are projected onto the observed columns by name, as the
    // experiment runner does; the full columns stay the rollouts' states.
    let (demos, segmentation) = match &env {
        Some(e) if full.first().is_some_and(|d| d.dim() > e.obs_dim()) => {
            let names = e.obs_names();
            let cols = full[0].column_names();
            let idx = names
                .iter()
                .map(|n| cols.iter().position(|c| c == n))
                .collect::<Option<Vec<usize>>>()
                .ok_or_else(|| {
                    format!(
                        "the demonstrations have {} columns {cols:?}; the domain observes {names:?}",
                        cols.len()
                    )
                })?;
            (
                full.iter()
                    .map(|d| d.select_columns(&idx))
                    .collect::<swirl_core::Result<Vec<_>>>()?,
                full_segmentation.marginal(&idx)?,
            )
        }
        _ => (full.clone(), full_segmentation.clone()),
    };
    let dyn_demos = as_dyn(&demos);
    let mut reach_model: Option<LearnModel> = None;
    let mut rewards = match &args.model {
        None => {
            if args.seed.is_some() {
                return Err("--seed only applies with --model (MaxEnt-IRL)".into());
            }
            let params: QuadraticParams = match (&args.params, &args.preset) {
                (Some(p), _) => crate::read_params(p, QuadraticParams::validate)?,
                (None, Some(name)) => swirl_lab::preset::Preset::load(name)?.quadratic,
                (None, None) => QuadraticParams::default(),
            };
            let r = QuadraticLearner::new(params)?.learn_rewards(&dyn_demos, &segmentation)?;
            if let Some(config) = &config {
                let model = config.build_model()?.ok_or_else(|| {
                    format!(
                        "domain `{}` has no dynamics model to check the reward on",
                        config.name()
                    )
                })?;
                let maxent = match &args.preset {
                    Some(name) => swirl_lab::preset::Preset::load(name)?.maxent,
                    None => MaxEntParams::default(),
                };
                reach_model = Some(MaxEntLearner::new(maxent)?.model_for(&*model, &dyn_demos)?);
            }
            r
        }
        Some(name) => {
            let config = config
                .as_ref()
                .ok_or_else(|| format!("unknown domain `{name}`"))?;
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
            let learner = MaxEntLearner::new(params)?;
            segmentation.check_against(&dyn_demos)?;
            let m = learner.model_for(&*model, &dyn_demos)?;
            let r = learner.learn_on_with(&dyn_demos, &segmentation, &m.mdp, &m.angles)?;
            reach_model = Some(m);
            r
        }
    };
    if let (Some(mut env), Some(LearnModel { mdp, grid, .. })) = (env, reach_model.as_ref())
        && args.rollouts > 0
    {
        let qp = QualityParams {
            rollouts: args.rollouts,
            ..QualityParams::default()
        };
        let state_dim = env.state().len();
        if full[0].dim() == state_dim {
            let mut segments = rewards.segments().to_vec();
            for (j, seg) in segments.iter_mut().enumerate() {
                let mut starts = Vec::with_capacity(full.len());
                let mut longest = 1;
                for (i, d) in full.iter().enumerate() {
                    let range = full_segmentation.segment_ranges(i)[j].clone();
                    longest = longest.max(range.len());
                    starts.push(SegmentStart {
                        state: d.state(range.start).to_vec(),
                        actions: d.actions().map(|a| a[range.start..].to_vec()),
                    });
                }
                let locate = match grid {
                    Some(g) => Locate::Grid(g),
                    None => Locate::Observation,
                };
                let q = reach_quality(
                    mdp,
                    locate,
                    &seg.reward,
                    &seg.region,
                    &starts,
                    longest,
                    env.as_mut(),
                    &qp,
                )
                .map_err(|e| format!("reach check of segment {j}: {e}"))?;
                seg.quality = Some(q);
            }
            rewards = LearnedRewards::new(
                rewards.method().to_string(),
                rewards.columns().to_vec(),
                segments,
            )?;
        } else {
            eprintln!(
                "swirl: reach check skipped: the demonstrations have {} columns, the environment's state {state_dim} (give demonstrations with the full state)",
                full[0].dim()
            );
        }
    }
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
    let pct = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{:.2}", v));
    for (j, s) in rewards.segments().iter().enumerate() {
        let mut line = match (&s.reward, &s.fit) {
            (LocalReward::Linear { .. }, Some(f)) => format!(
                "  segment {j}: {} states, horizon {}, {} model states, {} iterations, feature gap {:.1e}{}; gap/spread {}, λθ/spread {}, cell moves {}, in terminal cells {}",
                f.states,
                f.horizon,
                f.model_states,
                f.iterations,
                f.gap,
                if f.converged {
                    ""
                } else {
                    " (iteration cap reached before the tolerance)"
                },
                f.gap_rel.map_or_else(|| "-".into(), |v| format!("{v:.1e}")),
                f.slack_rel
                    .map_or_else(|| "-".into(), |v| format!("{v:.1e}")),
                pct(f.cell_moves),
                pct(f.terminal_share),
            ),
            _ => format!("  segment {j}: target {:?}", s.region.center()),
        };
        if let Some(q) = &s.quality {
            line.push_str(&format!(
                "; reaches its region: learned {:.2}, replay {}, task {:.2} ({} rollouts, horizon {})",
                q.learned,
                pct(q.replay),
                q.task,
                q.rollouts,
                q.horizon
            ));
        }
        println!("{line}");
    }
}

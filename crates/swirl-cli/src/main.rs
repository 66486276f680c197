//! `swirl`: the command line of the SWIRL toolkit.
//!
//! Every subcommand reports failure as one line on stderr (`swirl: ...`)
//! and a non-zero exit status; outputs are written atomically.
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd_env;
mod cmd_inspect;
mod cmd_reward;
mod cmd_segment;
mod cmd_train;
mod experiment;

/// Result of a subcommand.
pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// Read a `--params` file and check its values, naming the file in either
/// error: a value the learner rejects is the file's fault as much as a
/// syntax error is.
fn read_params<T, E: std::fmt::Display>(
    path: &std::path::Path,
    check: impl FnOnce(&T) -> Result<(), E>,
) -> Result<T, Box<dyn std::error::Error>>
where
    T: serde::de::DeserializeOwned,
{
    let v: T = swirl_core::io::read_value(path)?;
    check(&v).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(v)
}

/// The demonstration read options of a `--column` flag.
fn read_options(column: &Option<String>) -> swirl_core::io::ReadOptions {
    match column {
        Some(c) => swirl_core::io::ReadOptions::default().with_column(c.clone()),
        None => swirl_core::io::ReadOptions::default(),
    }
}

#[derive(Parser)]
#[command(
    name = "swirl",
    version,
    about = "SWIRL: learn policies for sequential tasks with delayed rewards from a few demonstrations"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Phase I: find the ordered sub-goal regions of demonstrations.
    Segment(cmd_segment::Args),
    /// Print lengths, dimensions and ranges of demonstrations.
    Inspect(cmd_inspect::Args),
    /// Phase II: learn one local reward per segment.
    Reward(cmd_reward::Args),
    /// Phase III: learn a policy (SWIRL, Q-learning or the SVM baseline).
    Train(cmd_train::Args),
    /// The domains: list, roll out, generate demonstrations, render.
    Env(cmd_env::Args),
    /// Run an experiment of the paper (built in, or any experiment file).
    Experiment(experiment::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Segment(a) => cmd_segment::run(a),
        Command::Inspect(a) => cmd_inspect::run(a),
        Command::Reward(a) => cmd_reward::run(a),
        Command::Train(a) => cmd_train::run(a),
        Command::Env(a) => cmd_env::run(a),
        Command::Experiment(a) => experiment::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg = e.to_string().replace('\n', " ");
            eprintln!("swirl: {msg}");
            ExitCode::FAILURE
        }
    }
}

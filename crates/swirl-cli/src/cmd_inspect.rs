//! Not built yet.
use crate::CliResult;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {}

/// Run.
pub fn run(_args: Args) -> CliResult {
    Err("this subcommand is not built yet".into())
}

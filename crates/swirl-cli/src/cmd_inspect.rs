//! `swirl inspect`: lengths, dimensions and per-column ranges of demonstrations.
use std::path::PathBuf;

use swirl_core::{Demonstration, io};

use crate::CliResult;

/// Arguments of `swirl inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration files or directories.
    demos: Vec<PathBuf>,
    /// The Parquet list column holding the state (default
    /// `observation.state`); only Parquet inputs have one, so naming it for
    /// another format is an error.
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
}

/// Run `swirl inspect`.
pub fn run(args: Args) -> CliResult {
    let demos = io::read_demos_with(&args.demos, &crate::read_options(&args.column))?;
    let cols = demos[0].column_names().to_vec();
    let p = cols.len();
    println!(
        "{} demonstrations, {} columns: {}",
        demos.len(),
        p,
        cols.join(", ")
    );
    let mut lo = vec![f64::INFINITY; p];
    let mut hi = vec![f64::NEG_INFINITY; p];
    let mut sum = vec![0.0; p];
    let mut sq = vec![0.0; p];
    let mut total = 0usize;
    for d in &demos {
        let actions = if d.actions().is_some() {
            ", with actions"
        } else {
            ""
        };
        println!(
            "  {}: {} steps, {} columns{actions}",
            d.source(),
            d.len(),
            d.dim()
        );
        for t in 0..d.len() {
            for (j, &v) in d.state(t).iter().enumerate() {
                lo[j] = lo[j].min(v);
                hi[j] = hi[j].max(v);
                sum[j] += v;
                sq[j] += v * v;
            }
        }
        total += d.len();
    }
    let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();
    println!(
        "lengths: min {}, max {}, total {total}",
        lens.iter().min().unwrap_or(&0),
        lens.iter().max().unwrap_or(&0)
    );
    println!(
        "{:<16} {:>14} {:>14} {:>14} {:>14}",
        "column", "min", "max", "mean", "std"
    );
    for j in 0..p {
        let m = sum[j] / total as f64;
        let sd = (sq[j] / total as f64 - m * m).max(0.0).sqrt();
        let note = if hi[j] == lo[j] { "  (constant)" } else { "" };
        println!(
            "{:<16} {:>14.6} {:>14.6} {:>14.6} {:>14.6}{note}",
            cols[j], lo[j], hi[j], m, sd
        );
    }
    Ok(())
}

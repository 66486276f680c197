//! `swirl experiment`: a thin shell over [`swirl_lab`], which runs an
//! experiment of the paper (an `envs/NAME.ron` file, built in or found on
//! the search path, see [`swirl_lab::resolve`]), any experiment file, or
//! `table1` (the six domains of Table 1).
use std::path::PathBuf;

use swirl_lab::spec::Overrides;
use swirl_lab::{
    TABLE1, default_out, lab, load, merge_experiment, parse_shard, run_experiment, run_shard,
    write_table1,
};

use crate::CliResult;

/// Arguments of `swirl experiment`.
#[derive(clap::Args)]
pub struct Args {
    /// An experiment file (any path; its relative paths resolve against its
    /// directory), an experiment NAME (`NAME.ron` in `$SWIRL_EXPERIMENTS`,
    /// then `./envs`, then the built-in `envs/NAME.ron`), or `table1`
    /// (GridWorld, GridWorld-2, Two-Bridges, PP-FO, PP-PO, Acrobot).
    pub experiment: String,
    /// Seeds per method (default: the file's, at least 10 in the shipped files).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Learning steps per unit (default: the file's budget); the evaluation
    /// schedule keeps its number of points.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Base seed (default: the file's `base_seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A small budget and few seeds (the file's `quick` section), for a look in seconds.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (default `results/NAME`, or `results/NAME-quick` with `--quick`;
    /// for `table1`, the directory holding one sub-directory per domain).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Check the experiment file and print its units without running them.
    #[arg(long)]
    pub dry_run: bool,
    /// Compute only shard I of N (1 ≤ I ≤ N) of the units into `--out`, and
    /// write no curves, summary, table or plots (`--merge` does, once every
    /// shard has finished). Shards may run at once on machines sharing the
    /// output directory.
    #[arg(long, value_name = "I/N", conflicts_with_all = ["merge", "dry_run"])]
    pub shard: Option<String>,
    /// Compute nothing: assemble curves, summary, table and plots from the
    /// unit files of `--out` (every unit must be there, e.g. from `--shard`
    /// runs).
    #[arg(long, conflicts_with = "dry_run")]
    pub merge: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

fn overrides(args: &Args) -> Overrides {
    Overrides {
        seeds: args.seeds,
        steps: args.steps,
        base_seed: args.seed,
        quick: args.quick,
    }
}

/// Command-line values no experiment accepts, named as the user typed them.
fn check_overrides(args: &Args) -> CliResult {
    if args.seeds == Some(0) {
        return Err("--seeds must be at least 1".into());
    }
    if args.steps == Some(0) {
        return Err("--steps must be at least 1".into());
    }
    Ok(())
}

fn threads(args: &Args) -> usize {
    args.threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// Run `swirl experiment`.
pub fn run(args: Args) -> CliResult {
    if args.threads == Some(0) {
        return Err("--threads must be at least 1".into());
    }
    check_overrides(&args)?;
    if args.experiment == "table1" {
        if args.shard.is_some() || args.merge {
            return Err(
                "--shard and --merge take one experiment, not table1 (run them per domain)".into(),
            );
        }
        return table1(&args);
    }
    let exp = load(&args.experiment, &overrides(&args))?;
    if args.dry_run {
        let lab = lab::PaperLab::of(&exp)?;
        let f = &exp.file;
        println!(
            "{}: {} point(s) x {} method(s) x {} seed(s) = {} units of {} steps",
            exp.name,
            lab.points().len(),
            f.methods.len(),
            f.seeds,
            lab.points().len() * f.methods.len() * f.seeds,
            f.budget.steps
        );
        return Ok(());
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&exp.name, args.quick));
    if let Some(text) = &args.shard {
        let (index, count) = parse_shard(text)?;
        let (share, computed) = run_shard(&exp, &out, index, count, threads(&args), !args.quiet)?;
        if !args.quiet {
            println!(
                "shard {}/{count}: {share} units ({computed} computed now) -> {}; assemble with --merge",
                index + 1,
                out.display()
            );
        }
        return Ok(());
    }
    let done = if args.merge {
        merge_experiment(&exp, &out, threads(&args))?
    } else {
        run_experiment(&exp, &out, threads(&args), !args.quiet)?
    };
    if !args.quiet {
        print!(
            "{}",
            std::fs::read_to_string(out.join("table.md")).unwrap_or_default()
        );
        println!(
            "\n{} units ({} computed now) -> {}",
            done.units,
            done.computed,
            out.display()
        );
    }
    Ok(())
}

fn table1(args: &Args) -> CliResult {
    let root = args.out.clone().unwrap_or_else(|| PathBuf::from("results"));
    let mut summaries = vec![];
    for (name, _, _) in TABLE1 {
        let exp = load(name, &overrides(args))?;
        let out = root.join(if args.quick {
            format!("{name}-quick")
        } else {
            name.to_string()
        });
        let start = std::time::Instant::now();
        let done = run_experiment(&exp, &out, threads(args), !args.quiet)?;
        if !args.quiet {
            eprintln!(
                "{name}: {} units ({} computed) in {:.1} s -> {}",
                done.units,
                done.computed,
                start.elapsed().as_secs_f64(),
                out.display()
            );
        }
        summaries.push((exp, done.summary));
    }
    let (text, dir) = write_table1(&root, &summaries, args.quick)?;
    if !args.quiet {
        print!("{text}");
        println!("\n-> {}", dir.display());
    }
    Ok(())
}

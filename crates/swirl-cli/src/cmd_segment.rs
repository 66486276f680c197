//! `swirl segment`: Phase I on demonstration files.
//!
//! Reads the demonstrations (files or directories: CSV, JSON, RON, .npy,
//! .npz, LeRobot Parquet), runs the
//! Transition State Clustering segmenter and writes the segmentation as JSON
//! or RON (by `--format`, else the output's extension), atomically: on any
//! error nothing is written.
use std::path::PathBuf;

use swirl_core::io::{self, Format};
use swirl_core::{Demonstration, as_dyn};
use swirl_segment::{Kernel, Representation, SegmentParams, TscSegmenter, WindowAnchor};

use crate::CliResult;

/// Arguments of `swirl segment`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration files or directories (a directory stands for its
    /// `.csv`, `.json`, `.ron`, `.npy`, `.npz` and `.parquet` files in name
    /// order; an `.npz` gives one demonstration per array, a Parquet file one
    /// per episode).
    demos: Vec<PathBuf>,
    /// The Parquet list column holding the state (default
    /// `observation.state`); only Parquet inputs have one, so naming it for
    /// another format is an error.
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    /// Output file (`.json` or `.ron`, or any name with `--format`).
    #[arg(long)]
    out: PathBuf,
    /// Output format: json or ron (default: from the extension of `--out`).
    #[arg(long)]
    format: Option<String>,
    /// Parameters file (JSON or RON `SegmentParams`); flags override it.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Start from the paper's plain pipeline instead of the default one.
    #[arg(long, conflicts_with_all = ["params", "preset"])]
    plain: bool,
    /// Start from the Phase I settings (`segment`) of an experiment: a name
    /// (e.g. `gridworld`) or file; flags override them.
    #[arg(long, value_name = "NAME|FILE", conflicts_with = "params")]
    preset: Option<String>,
    /// Window length w (states per window).
    #[arg(long)]
    window: Option<usize>,
    /// Window anchor: end (window ends at t) or centre.
    #[arg(long)]
    anchor: Option<String>,
    /// Window representation: differences or stacked.
    #[arg(long)]
    representation: Option<String>,
    /// Kernel: linear or rbf.
    #[arg(long)]
    kernel: Option<String>,
    /// RBF gamma (default 1 / number of window features).
    #[arg(long)]
    gamma: Option<f64>,
    /// Pruning fraction rho in (0, 1] (default: chosen from the number of demonstrations).
    #[arg(long)]
    prune: Option<f64>,
    /// DP-GMM truncation (maximum number of window clusters).
    #[arg(long)]
    truncation: Option<usize>,
    /// Initial DP concentration alpha.
    #[arg(long)]
    concentration: Option<f64>,
    /// Keep alpha fixed instead of re-estimating it.
    #[arg(long)]
    fixed_concentration: bool,
    /// Merge threshold (disagreement of adjacent clusters' local laws).
    #[arg(long)]
    merge_threshold: Option<f64>,
    /// Do not merge adjacent clusters whose local laws agree.
    #[arg(long)]
    no_merge: bool,
    /// Do not standardize the columns.
    #[arg(long)]
    no_standardize: bool,
    /// Do not count the end of each demonstration as a transition.
    #[arg(long)]
    no_end_transitions: bool,
    /// Membership probability of the regions (chi-square threshold).
    #[arg(long)]
    region_probability: Option<f64>,
    /// Seed of every random choice.
    #[arg(long)]
    seed: Option<u64>,
    /// Set one field of `SegmentParams` (`docs/SEGMENTATION.md`,
    /// *Parameters, by stage*), after the other options: `FIELD=VALUE`, the value
    /// in JSON (`merge_threshold=3.2`, `pause_min_steps=null`,
    /// `merge_smooth_pass=[0.85,0.4]`; a bare word is a string, as in
    /// `time_split=always`). Repeatable.
    #[arg(long, value_name = "FIELD=VALUE")]
    set: Vec<String>,
    /// Print the warnings (left-out columns) on stderr. A segmentation with
    /// no region, or whose number of regions depends on the seed (the seed
    /// ensemble's runs have no majority), is said there in any case.
    #[arg(long, short)]
    verbose: bool,
}

fn parse_kernel(s: &str, gamma: Option<f64>) -> Result<Kernel, String> {
    match s.to_ascii_lowercase().as_str() {
        "linear" => Ok(Kernel::Linear),
        "rbf" => Ok(Kernel::Rbf { gamma }),
        _ => Err(format!("invalid --kernel `{s}`: expected linear or rbf")),
    }
}

/// The parameters the arguments describe, validated.
fn params(a: &Args) -> Result<SegmentParams, Box<dyn std::error::Error>> {
    let mut p = match &a.params {
        Some(path) => crate::read_params(path, SegmentParams::validate)?,
        None if a.plain => SegmentParams::plain(),
        None => match &a.preset {
            Some(name) => swirl_lab::preset::Preset::load(name)?.segment,
            None => SegmentParams::default(),
        },
    };
    if let Some(w) = a.window {
        p.window = w;
    }
    if let Some(s) = &a.anchor {
        p.anchor = match s.to_ascii_lowercase().as_str() {
            "end" => WindowAnchor::End,
            "centre" | "center" => WindowAnchor::Centre,
            _ => return Err(format!("invalid --anchor `{s}`: expected end or centre").into()),
        };
    }
    if let Some(s) = &a.representation {
        p.representation = match s.to_ascii_lowercase().as_str() {
            "differences" => Representation::Differences,
            "stacked" => Representation::Stacked,
            _ => {
                return Err(format!(
                    "invalid --representation `{s}`: expected differences or stacked"
                )
                .into());
            }
        };
    }
    match (&a.kernel, a.gamma) {
        (Some(k), g) => p.kernel = parse_kernel(k, g)?,
        (None, Some(g)) => match p.kernel {
            Kernel::Rbf { .. } => p.kernel = Kernel::Rbf { gamma: Some(g) },
            Kernel::Linear => return Err("--gamma needs --kernel rbf".into()),
        },
        (None, None) => {}
    }
    if let Some(r) = a.prune {
        p.prune = Some(r);
    }
    if let Some(t) = a.truncation {
        p.truncation = t;
    }
    if let Some(c) = a.concentration {
        p.concentration = c;
    }
    if a.fixed_concentration {
        p.estimate_concentration = false;
    }
    if let Some(t) = a.merge_threshold {
        p.merge_threshold = t;
    }
    if a.no_merge {
        p.merge = false;
    }
    if a.no_standardize {
        p.standardize = false;
    }
    if a.no_end_transitions {
        p.end_transitions = false;
    }
    if let Some(r) = a.region_probability {
        p.region_probability = r;
    }
    if let Some(s) = a.seed {
        p.seed = s;
    }
    for s in &a.set {
        p = set_field(p, s)?;
    }
    p.validate()?;
    Ok(p)
}

/// `p` with the field `FIELD=VALUE` names set (`--set`).
fn set_field(p: SegmentParams, arg: &str) -> Result<SegmentParams, String> {
    let Some((field, value)) = arg.split_once('=') else {
        return Err(format!("invalid --set `{arg}`: expected FIELD=VALUE"));
    };
    p.with_field(field.trim(), value.trim())
        .map_err(|e| format!("invalid --set `{arg}`: {e}"))
}

/// Run `swirl segment`.
pub fn run(args: Args) -> CliResult {
    let format = match &args.format {
        Some(f) => match Format::parse(f) {
            Some(f @ (Format::Json | Format::Ron)) => f,
            _ => return Err(format!("invalid --format `{f}`: expected json or ron").into()),
        },
        None => match Format::from_path(&args.out) {
            Some(f @ (Format::Json | Format::Ron)) => f,
            _ => {
                return Err(format!(
                    "{}: cannot tell the output format: use a .json or .ron extension or --format",
                    args.out.display()
                )
                .into());
            }
        },
    };
    let params = params(&args)?;
    let segmenter = TscSegmenter::new(params)?;
    let demos = io::read_demos_with(&args.demos, &crate::read_options(&args.column))?;
    let seg = segmenter
        .run(&as_dyn(&demos))
        .map_err(swirl_core::Error::from)?;
    if let Some(w) = seg.diagnostics.get("warnings").and_then(|w| w.as_array()) {
        // A segmentation without regions, or whose number of regions the
        // seed decides, is always worth a line.
        for m in w.iter().filter_map(|m| m.as_str()).filter(|m| {
            args.verbose
                || seg.is_empty() && m.starts_with("no region")
                || m.starts_with(swirl_segment::UNSTABLE_COUNT)
        }) {
            eprintln!("swirl: warning: {m}");
        }
    }
    io::write_value(&args.out, &seg, Some(format))?;
    let steps: usize = demos.iter().map(|d| d.len()).sum();
    println!(
        "{} regions from {} demonstrations ({} steps) -> {}",
        seg.len(),
        demos.len(),
        steps,
        args.out.display()
    );
    Ok(())
}

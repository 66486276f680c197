//! # swirl-lab: the experiment engine of the SWIRL toolkit
//!
//! Runs an experiment of the paper (an `envs/NAME.ron` file, built in or
//! found on the search path, see [`resolve`]) or any experiment file, and
//! writes its unit files, curves, summary, table and plots. The `swirl
//! experiment` command is a thin shell over this crate; a Rust program runs
//! an experiment with [`load`] then [`run_experiment`].
//!
//! Layout: [`spec`] parses and checks experiment files, [`engine`] runs the
//! units of work (point, method, seed) in parallel and resumably against a
//! [`engine::Lab`], [`lab`] is the shipped lab of the paper's domains and
//! methods, [`report`] and [`plot`] write the outputs, [`shipped`] holds the
//! experiment files and fixtures built into the crate, [`preset`] takes
//! an experiment's phase settings for the phase commands, and [`phases`] is
//! the Phase I → II step that `swirl train` and Python's `train` share.
#![deny(missing_docs)]
use std::path::{Path, PathBuf};

use swirl_core::{Error, Segmentation, Trajectory, io};

pub mod engine;
pub mod lab;
pub mod phases;
pub mod plot;
pub mod preset;
pub mod report;
pub mod shipped;
pub mod spec;
#[cfg(test)]
mod tests;

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

use engine::Plan;
pub use report::Summary;
use report::SweepLabel;
use spec::Method;
pub use spec::{Experiment, Overrides};

/// The environment variable holding extra directories of experiment files
/// (separated like `PATH`), searched first.
pub const SEARCH_VAR: &str = "SWIRL_EXPERIMENTS";

/// Where an experiment file was found.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// A file on disk.
    File(PathBuf),
    /// The built-in `envs/NAME.ron`.
    BuiltIn(String),
}

/// The directories searched for `NAME.ron`, in order: every directory of
/// `$SWIRL_EXPERIMENTS`, then `./envs`.
fn search_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os(SEARCH_VAR)
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default();
    dirs.retain(|d| !d.as_os_str().is_empty());
    dirs.push(PathBuf::from("envs"));
    dirs
}

/// Find the experiment the user named: an existing file is taken as it is
/// (whatever its name); anything else that looks like a path is an error;
/// a bare `NAME` is `NAME.ron` in the first search directory holding it
/// (`$SWIRL_EXPERIMENTS`, then `./envs`), else the built-in `envs/NAME.ron`.
pub fn resolve(name: &str) -> Result<Source, Error> {
    let p = Path::new(name);
    if p.is_file() {
        return Ok(Source::File(p.to_path_buf()));
    }
    if name.ends_with(".ron") || name.contains('/') || name.contains(std::path::MAIN_SEPARATOR) {
        let why = if p.is_dir() {
            "is a directory, not an experiment file"
        } else {
            "no such experiment file"
        };
        return Err(Error::input(name, why));
    }
    let dirs = search_dirs();
    for d in &dirs {
        let f = d.join(format!("{name}.ron"));
        if f.is_file() {
            return Ok(Source::File(f));
        }
    }
    if shipped::experiment(name).is_some() {
        return Ok(Source::BuiltIn(name.to_string()));
    }
    let note = if shipped::EMBEDS_FILES {
        ""
    } else {
        " (this build has no built-in experiments: its `swirl-lab` had no `shipped/envs`; see $SWIRL_EXPERIMENTS)"
    };
    Err(Error::Invalid(format!(
        "unknown experiment `{name}`: expected one of table1, {} or a path to an experiment file{note}",
        known_names().join(", ")
    )))
}

/// The experiment names found on the search path or built in, sorted.
pub fn known_names() -> Vec<String> {
    let mut known: Vec<String> = search_dirs()
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "ron" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .chain(shipped::experiment_names())
        .collect();
    known.sort();
    known.dedup();
    known
}

/// Load the experiment the user named (see [`resolve`]).
pub fn load(name: &str, overrides: &Overrides) -> Result<Experiment, Error> {
    match resolve(name)? {
        Source::File(p) => spec::load(&p, overrides),
        Source::BuiltIn(n) => spec::load_builtin(&n, overrides),
    }
}

/// The default output directory of experiment `name`: `results/NAME`, or
/// `results/NAME-quick` for a `--quick` run.
pub fn default_out(name: &str, quick: bool) -> PathBuf {
    let dir = if quick {
        format!("{name}-quick")
    } else {
        name.to_string()
    };
    Path::new("results").join(dir)
}

/// What one finished experiment reports.
pub struct Done {
    /// Its summary.
    pub summary: Summary,
    /// Number of units.
    pub units: usize,
    /// Units computed in this run.
    pub computed: usize,
}

/// `I/N` (1 ≤ I ≤ N) as a 0-based shard index and the shard count.
pub fn parse_shard(text: &str) -> Result<(usize, usize), Error> {
    let bad = || {
        Error::Invalid(format!(
            "--shard expects I/N with 1 ≤ I ≤ N (e.g. 2/8), got `{text}`"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i - 1, n))
}

fn plan_of(exp: &Experiment, lab: &lab::PaperLab, threads: usize, progress: bool) -> Plan {
    let f = &exp.file;
    Plan {
        name: exp.name.clone(),
        methods: f.methods.iter().map(|m| m.name().to_string()).collect(),
        seeds: f.seeds,
        base_seed: f.base_seed,
        points: lab.points(),
        budget: f.budget.train_budget(),
        fingerprint: engine::fingerprint(&f.fingerprint_text()),
        threads,
        progress,
    }
}

fn write_phase_one(phase_one: &[engine::PhaseOne], out: &Path) -> Result<(), Error> {
    for p in phase_one.iter().filter(|p| p.segmenter_key != "none") {
        let file = out
            .join("phase1")
            .join(format!("set{}-{}.json", p.demo_set, p.segmenter_key));
        io::write_value(&file, &p.segmentation, None)?;
    }
    Ok(())
}

/// Compute shard `index` (0-based) of `count` of an experiment's units into
/// `out` (resuming finished ones). Returns the shard's number of units and
/// how many were computed now.
pub fn run_shard(
    exp: &Experiment,
    out: &Path,
    index: usize,
    count: usize,
    threads: usize,
    progress: bool,
) -> Result<(usize, usize), Error> {
    let lab = lab::PaperLab::of(exp)?.with_cache(out.join("demos.json"));
    let plan = plan_of(exp, &lab, threads, progress);
    let keys = engine::shard_keys(&plan, index, count);
    let (phase_one, computed) = engine::run_some(&lab, &plan, out, &keys)?;
    write_phase_one(&phase_one, out)?;
    Ok((keys.len(), computed))
}

/// Assemble an experiment's outputs from the unit files in `out` (computing nothing).
pub fn merge_experiment(exp: &Experiment, out: &Path, threads: usize) -> Result<Done, Error> {
    let lab = lab::PaperLab::of(exp)?.with_cache(out.join("demos.json"));
    let plan = plan_of(exp, &lab, threads, false);
    let units = engine::read_units(&plan, out)?;
    finish(exp, &lab, &plan, units, 0, out)
}

/// Run one experiment into `out` (resuming finished units).
pub fn run_experiment(
    exp: &Experiment,
    out: &Path,
    threads: usize,
    progress: bool,
) -> Result<Done, Error> {
    let lab = lab::PaperLab::of(exp)?.with_cache(out.join("demos.json"));
    let plan = plan_of(exp, &lab, threads, progress);
    let outcome = engine::run_units(&lab, &plan, out)?;
    write_phase_one(&outcome.phase_one, out)?;
    finish(exp, &lab, &plan, outcome.units, outcome.computed, out)
}

/// Write the curves, summary, table and plots of finished units.
fn finish(
    exp: &Experiment,
    lab: &lab::PaperLab,
    plan: &Plan,
    units: Vec<engine::UnitResult>,
    computed: usize,
    out: &Path,
) -> Result<Done, Error> {
    let f = &exp.file;
    let sweep = f.sweep.as_ref().map(|s| SweepLabel {
        param: s.param.clone(),
        label: s.label.clone().unwrap_or_else(|| s.param.clone()),
    });
    let summary = report::write_outputs(plan, &f.title, sweep.as_ref(), &units, out)?;
    figure_two(lab, exp, out);
    Ok(Done {
        summary,
        units: units.len(),
        computed,
    })
}

/// The demonstrations with the learned sub-goals (Figure 2), drawn by the
/// domain, from the first demonstration set's Phase I result on disk.
fn figure_two(lab: &lab::PaperLab, exp: &Experiment, out: &Path) {
    let uses_tsc = exp
        .file
        .methods
        .iter()
        .any(|m| matches!(m, Method::SwirlMb | Method::SwirlMf));
    let seg_file = out.join("phase1").join("set0-tsc.json");
    let regions = if uses_tsc {
        match io::read_value::<Segmentation>(&seg_file) {
            Ok(s) => s.regions,
            Err(_) => return,
        }
    } else {
        vec![]
    };
    let demos: Vec<Trajectory> = match engine::Lab::demos(lab, 0) {
        Ok(d) => d,
        Err(_) => return,
    };
    let svg = lab.demo_domain().render_svg(&demos, &regions);
    if let Err(e) = io::atomic_write(&out.join("domain.svg"), svg.as_bytes()) {
        eprintln!("swirl: warning: {e}");
    }
}

/// One Table 1 domain: experiment name, column title, and the paper's
/// (Max, AUC) per row: Q-learning, MaxEnt-IRL, SWIRL (MF), SWIRL (MB).
pub type Table1Domain = (&'static str, &'static str, [(f64, f64); 4]);

/// The Table 1 domains.
pub const TABLE1: [Table1Domain; 6] = [
    (
        "gridworld",
        "GridWorld",
        [
            (0.984, 10.976),
            (0.987, 299.556),
            (1.830, 322.125),
            (1.835, 514.113),
        ],
    ),
    (
        "gridworld2",
        "GridWorld-2",
        [
            (0.861, 15.440),
            (0.861, 16.956),
            (1.764, 14.070),
            (1.827, 28.632),
        ],
    ),
    (
        "two-bridges",
        "Two-Bridges",
        [
            (1.090, 16.270),
            (0.759, 16.270),
            (1.751, 18.953),
            (1.577, 17.141),
        ],
    ),
    (
        "pp-fo",
        "PP(FO)",
        [
            (0.911, 109.76),
            (0.950, 299.556),
            (0.991, 164.127),
            (0.965, 514.113),
        ],
    ),
    (
        "pp-po",
        "PP(PO)",
        [
            (0.311, 27.419),
            (0.444, 33.128),
            (0.934, 123.115),
            (0.958, 333.897),
        ],
    ),
    (
        "acrobot",
        "Acrobot",
        [
            (0.944, 3.447),
            (0.920, 44.111),
            (0.906, 20.935),
            (0.987, 65.512),
        ],
    ),
];

/// The rows of Table 1.
pub const TABLE1_ROWS: [(&str, &str); 4] = [
    ("q-learning", "Q-Learning"),
    ("maxent-irl", "MaxEnt-IRL"),
    ("swirl-mf", "SWIRL (MF)"),
    ("swirl-mb", "SWIRL (MB)"),
];

/// Write the combined Table 1 of `summaries` (one per [`TABLE1`] domain
/// run) into `root/table1` (`root/table1-quick` for a quick run):
/// `table.md` (see [`table1_md`]) and `summary.json` (the summaries by
/// experiment name). Returns the table's text and the directory.
pub fn write_table1(
    root: &Path,
    summaries: &[(Experiment, Summary)],
    quick: bool,
) -> Result<(String, PathBuf), Error> {
    let text = table1_md(summaries, quick);
    let dir = root.join(if quick { "table1-quick" } else { "table1" });
    io::atomic_write(&dir.join("table.md"), text.as_bytes())?;
    let json: serde_json::Map<String, serde_json::Value> = summaries
        .iter()
        .map(|(e, s)| (e.name.clone(), serde_json::to_value(s).unwrap_or_default()))
        .collect();
    let mut j = serde_json::to_string_pretty(&json)
        .map_err(|e| Error::Invalid(format!("summary.json: {e}")))?;
    j.push('\n');
    io::atomic_write(&dir.join("summary.json"), j.as_bytes())?;
    Ok((text, dir))
}

/// The combined Table 1 in the paper's layout, measured and as printed.
pub fn table1_md(summaries: &[(Experiment, Summary)], quick: bool) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("# Table 1: convergence rate (AUC) and max reward (Max)\n\n");
    if quick {
        s.push_str("**Quick run** (`--quick`): tiny budgets and 2 seeds, for a look only; these numbers say nothing about the paper's claims.\n\n");
    }
    s.push_str("Max is the best point of the seed's learning curve (mean true return of 10 greedy episodes), AUC the sum of its points; both are averaged over seeds. ");
    s.push_str("Our AUC sums the evaluation points of the schedule below (the paper's 20 per budget); the paper does not say how many points its AUC sums, so compare AUC between methods, not across the two tables.\n\n");
    let head = |s: &mut String| {
        s.push_str("| |");
        for (_, title, _) in TABLE1 {
            let _ = write!(s, " {title} Max | {title} AUC |");
        }
        s.push_str("\n|---|");
        for _ in TABLE1 {
            s.push_str("---|---|");
        }
        s.push('\n');
    };
    s.push_str("## Measured (mean over seeds)\n\n");
    head(&mut s);
    for (key, label) in TABLE1_ROWS {
        let _ = write!(s, "| {label} |");
        for (name, _, _) in TABLE1 {
            match summaries
                .iter()
                .find(|(e, _)| e.name == name)
                .and_then(|(_, sm)| sm.methods.get(key))
            {
                Some(m) => {
                    let _ = write!(
                        s,
                        " {} | {} |",
                        report::fmt3(m.max.mean),
                        report::fmt3(m.auc.mean)
                    );
                }
                None => s.push_str(" - | - |"),
            }
        }
        s.push('\n');
    }
    s.push_str("\n## The paper's Table 1\n\n");
    head(&mut s);
    for (row, (_, label)) in TABLE1_ROWS.iter().enumerate() {
        let _ = write!(s, "| {label} |");
        for (_, _, paper) in TABLE1 {
            let _ = write!(s, " {} | {} |", paper[row].0, paper[row].1);
        }
        s.push('\n');
    }
    s.push_str("\n## Measured, with 95% intervals over seeds\n\n| domain | method | seeds | steps | Max | AUC | final success |\n|---|---|---|---|---|---|---|\n");
    for (e, sm) in summaries {
        for (key, label) in TABLE1_ROWS {
            if let Some(m) = sm.methods.get(key) {
                let _ = writeln!(
                    s,
                    "| {} | {label} | {} | {} | {} | {} | {} |",
                    e.name,
                    sm.seeds,
                    sm.steps,
                    m.max.show(),
                    m.auc.show(),
                    m.final_success.show()
                );
            }
        }
    }
    s
}

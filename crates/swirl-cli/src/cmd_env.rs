//! `swirl env`: list the domains, roll them out, generate their
//! demonstrations and draw them.
use std::path::{Path, PathBuf};

use swirl_core::{Segmentation, Trajectory, io, seed};
use swirl_envs::DomainConfig;

use crate::CliResult;

/// Arguments of `swirl env`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: EnvCommand,
}

#[derive(clap::Subcommand)]
enum EnvCommand {
    /// List the domains with their observations, actions and parameters.
    List,
    /// Run a domain and write the trajectory as CSV: one row per step
    /// starting with the initial state (its action cell is empty, its reward 0);
    /// columns are the state columns, then `action` (the action that led to the
    /// row's state), `reward`, `terminated`, `truncated`.
    Rollout(RolloutArgs),
    /// Generate demonstrations with the domain's demonstrator.
    Demos(DemosArgs),
    /// Draw the domain as SVG, with demonstrations and sub-goal regions.
    Render(RenderArgs),
}

#[derive(clap::Args)]
struct RolloutArgs {
    /// Domain name (see `swirl env list`).
    domain: String,
    /// CSV file with an `action` column: the actions to apply, in order.
    #[arg(long, conflicts_with = "policy")]
    actions: Option<PathBuf>,
    /// `random`: uniformly random actions (seeded).
    #[arg(long)]
    policy: Option<String>,
    /// Initial state, comma-separated, in the domain's state order.
    #[arg(long, allow_hyphen_values = true)]
    init: Option<String>,
    /// Override a parameter: `--set key=value` (repeatable; `noise=0` turns noise off).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Maximum number of steps.
    #[arg(long)]
    steps: usize,
    /// Seed of the environment (and of the random policy).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct DemosArgs {
    /// Domain name (see `swirl env list`).
    domain: String,
    /// Number of demonstrations.
    #[arg(short = 'n', default_value_t = 5)]
    n: usize,
    /// Seed of the demonstrator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Override a parameter: `--set key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// File format: csv, json or ron.
    #[arg(long, default_value = "csv")]
    format: String,
    /// Output directory (files `demo_000.<format>`, ...).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Domain name (see `swirl env list`).
    domain: String,
    /// Demonstration files or directories to draw.
    #[arg(long)]
    demos: Vec<PathBuf>,
    /// The Parquet list column holding the state (default
    /// `observation.state`); only Parquet inputs have one, so naming it for
    /// another format is an error.
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    /// A segmentation (JSON or RON) whose regions are drawn.
    #[arg(long)]
    segmentation: Option<PathBuf>,
    /// Override a parameter: `--set key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output SVG file.
    #[arg(long)]
    out: PathBuf,
}

/// Run `swirl env`.
pub fn run(args: Args) -> CliResult {
    match args.command {
        EnvCommand::List => list(),
        EnvCommand::Rollout(a) => rollout(a),
        EnvCommand::Demos(a) => demos(a),
        EnvCommand::Render(a) => render(a),
    }
}

fn config(domain: &str, sets: &[String]) -> Result<DomainConfig, Box<dyn std::error::Error>> {
    let mut c = DomainConfig::from_name(domain)?;
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| format!("--set `{s}`: expected key=value"))?;
        c.set(k.trim(), v)?;
    }
    Ok(c)
}

fn list() -> CliResult {
    let mut out = String::new();
    for &name in swirl_envs::names() {
        let c = DomainConfig::from_name(name)?;
        let env = c.build_env()?;
        let model = match c.build_model()? {
            Some(m) if m.tabular().is_some() => "tabular model",
            Some(_) => "model",
            None => "no model",
        };
        out.push_str(&format!(
            "{name:<12} state ({}) obs ({}) actions {} max_steps {} {model}; keys: {}\n",
            env.state_names().join(","),
            env.obs_names().join(","),
            env.n_actions(),
            env.max_steps(),
            c.keys().join(",")
        ));
    }
    print!("{out}");
    Ok(())
}

fn read_actions(
    path: &Path,
    n_actions: usize,
    domain: &str,
) -> Result<Vec<usize>, Box<dyn std::error::Error>> {
    let src = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| swirl_core::Error::io(path, e))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| {
        swirl_core::Error::input(
            &src,
            "empty file: expected a header with an `action` column",
        )
    })?;
    let cols: Vec<&str> = header
        .split(',')
        .map(|c| c.trim().trim_matches('"'))
        .collect();
    let col = cols
        .iter()
        .position(|c| *c == "action")
        .ok_or_else(|| swirl_core::Error::input_at(&src, hl, "no `action` column in the header"))?;
    let mut out = Vec::new();
    for (ln, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = cells.get(col).copied().unwrap_or("");
        if cell.is_empty() {
            continue; // e.g. the initial row of a rollout file
        }
        let a: usize = cell.parse().map_err(|_| {
            swirl_core::Error::input_at(
                &src,
                ln,
                format!("action `{cell}` is not a non-negative integer"),
            )
        })?;
        if a >= n_actions {
            return Err(swirl_core::Error::input_at(
                &src,
                ln,
                format!(
                    "action {a} is out of range: {domain} has actions 0..{}",
                    n_actions - 1
                ),
            )
            .into());
        }
        out.push(a);
    }
    Ok(out)
}

fn rollout(a: RolloutArgs) -> CliResult {
    let c = config(&a.domain, &a.set)?;
    let mut env = c.build_env()?;
    let n = env.n_actions();
    let actions = match (&a.actions, a.policy.as_deref()) {
        (Some(p), _) => Some(read_actions(p, n, &a.domain)?),
        (None, Some("random")) => None,
        (None, Some(other)) => {
            return Err(format!(
                "unknown --policy `{other}`: the only built-in policy is `random`"
            )
            .into());
        }
        (None, None) => return Err("give the actions: --actions FILE or --policy random".into()),
    };
    env.reset(Some(a.seed));
    if let Some(init) = &a.init {
        let values: Vec<f64> = init
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("--init: `{}` is not a number", v.trim()))
            })
            .collect::<Result<_, _>>()?;
        if values.len() != env.state_names().len() {
            return Err(format!(
                "--init: {} has {} state values ({}), got {}",
                a.domain,
                env.state_names().len(),
                env.state_names().join(","),
                values.len()
            )
            .into());
        }
        env.set_state(&values)?;
    }
    let policy_seed = seed::derive_str(a.seed, "random-policy");
    let mut names = env.state_names();
    names.extend(["action", "reward", "terminated", "truncated"].map(String::from));
    let mut csv = names.join(",");
    csv.push('\n');
    let row = |csv: &mut String, s: &[f64], act: Option<usize>, r: f64, te: bool, tr: bool| {
        let cells: Vec<String> = s.iter().map(|v| format!("{v}")).collect();
        let act = act.map(|x| x.to_string()).unwrap_or_default();
        csv.push_str(&format!("{},{act},{r},{te},{tr}\n", cells.join(",")));
    };
    row(&mut csv, env.state(), None, 0.0, false, false);
    for t in 0..a.steps {
        let act = match &actions {
            Some(list) => match list.get(t) {
                Some(&x) => x,
                None => break,
            },
            None => (seed::derive(policy_seed, t as u64) % n as u64) as usize,
        };
        let o = env.step(act);
        row(
            &mut csv,
            env.state(),
            Some(act),
            o.reward,
            o.terminated,
            o.truncated,
        );
        if o.terminated || o.truncated {
            break;
        }
    }
    io::atomic_write(&a.out, csv.as_bytes())?;
    Ok(())
}

fn demos(a: DemosArgs) -> CliResult {
    let format = io::Format::parse(&a.format)
        .ok_or_else(|| format!("--format `{}`: expected csv, json or ron", a.format))?;
    let ext = match format {
        io::Format::Csv => "csv",
        io::Format::Json => "json",
        io::Format::Ron => "ron",
    };
    if a.n == 0 {
        return Err("-n must be at least 1".into());
    }
    let c = config(&a.domain, &a.set)?;
    let demos = c.demonstrate(a.n, a.seed)?;
    std::fs::create_dir_all(&a.out).map_err(|e| swirl_core::Error::io(&a.out, e))?;
    for (i, d) in demos.iter().enumerate() {
        io::write_demo(&a.out.join(format!("demo_{i:03}.{ext}")), d)?;
    }
    eprintln!(
        "wrote {} {} demonstrations to {}",
        demos.len(),
        a.domain,
        a.out.display()
    );
    Ok(())
}

fn render(a: RenderArgs) -> CliResult {
    let c = config(&a.domain, &a.set)?;
    let demos: Vec<Trajectory> = if a.demos.is_empty() {
        Vec::new()
    } else {
        io::read_demos_with(&a.demos, &crate::read_options(&a.column))?
    };
    let regions = match &a.segmentation {
        Some(p) => io::read_value::<Segmentation>(p)?.regions,
        None => Vec::new(),
    };
    let svg = c.render_svg(&demos, &regions);
    io::atomic_write(&a.out, svg.as_bytes())?;
    Ok(())
}

//! The experiment file format (`envs/NAME.ron`), parsed with serde + ron
//! (`deny_unknown_fields` everywhere) and checked before any work.
//!
//! See `docs/EXPERIMENTS.md` for the format with examples.
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use swirl_core::io::{Format, from_str};
use swirl_core::{Error, Result, TrainBudget};
use swirl_envs::DomainConfig;
use swirl_policy::{QParams, SvmParams};
use swirl_reward::{MaxEntParams, QuadraticParams};
use swirl_segment::SegmentParams;

/// A method of the paper (§5.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Method {
    /// SWIRL, model-based: transition-state clustering, MaxEnt-IRL per segment, Q-learning on `(s, v)`.
    SwirlMb,
    /// SWIRL, model-free: transition-state clustering, quadratic reward per segment, Q-learning on `(s, v)`.
    SwirlMf,
    /// Q-learning on the true delayed reward, no demonstrations.
    QLearning,
    /// MaxEnt-IRL on whole demonstrations (one segment), then Q-learning.
    MaxentIrl,
    /// A linear multi-class SVM fitted to the demonstrations' (state, action) pairs.
    Svm,
    /// A kernelized (RBF) multi-class SVM (Figure 4).
    SvmRbf,
}

impl Method {
    /// Every method, in the paper's order.
    pub const ALL: [Method; 6] = [
        Method::SwirlMb,
        Method::SwirlMf,
        Method::QLearning,
        Method::MaxentIrl,
        Method::Svm,
        Method::SvmRbf,
    ];
    /// The name used in files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Method::SwirlMb => "swirl-mb",
            Method::SwirlMf => "swirl-mf",
            Method::QLearning => "q-learning",
            Method::MaxentIrl => "maxent-irl",
            Method::Svm => "svm",
            Method::SvmRbf => "svm-rbf",
        }
    }
    /// The method called `name`.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }
    /// Whether Phase III is Q-learning (and so takes the shared hyper-parameters).
    pub fn is_q_based(self) -> bool {
        !matches!(self, Method::Svm | Method::SvmRbf)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl TryFrom<String> for Method {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        Method::from_name(&s).ok_or_else(|| {
            format!(
                "unknown method `{s}`, expected one of {}",
                Method::ALL
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    }
}

impl From<Method> for String {
    fn from(m: Method) -> String {
        m.name().to_string()
    }
}

/// Where the demonstrations come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Demonstrations {
    /// Committed demonstration files: every `.csv`/`.json`/`.ron` of `dir`
    /// (relative to the experiment file), in name order.
    Fixture {
        /// The directory.
        dir: String,
        /// Use only the first `count` files (default: all).
        #[serde(default)]
        count: Option<usize>,
    },
    /// Rollouts of a policy trained with Q-learning on the task's own reward
    /// (the paper's Acrobot demonstrations: "training the Q-Learning
    /// baseline to convergence and then sampling from the learned policy").
    /// The trainer uses the experiment's `q` hyper-parameters; only
    /// successful rollouts are kept.
    Rollout {
        /// Seed of the training and of the rollouts.
        seed: u64,
        /// Number of demonstrations.
        count: usize,
        /// Q-learning steps of the demonstrator.
        train_steps: u64,
        /// The demonstrator's Q-learning hyper-parameters (default: the
        /// experiment's `q`; `--quick` does not change them).
        #[serde(default)]
        q: Option<QParams>,
    },
    /// Generated with the domain's demonstrator.
    Generate {
        /// Demonstrator seed.
        seed: u64,
        /// Number of demonstrations.
        count: usize,
    },
}

/// Step budget and evaluation schedule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    /// Learning steps of Phase III (environment transitions).
    pub steps: u64,
    /// Evaluation points along learning (the paper: 20, i.e. every budget/20 steps).
    #[serde(default = "default_eval_points")]
    pub eval_points: u64,
    /// Greedy episodes per evaluation (the paper: 10).
    #[serde(default = "default_eval_episodes")]
    pub eval_episodes: usize,
}

fn default_eval_points() -> u64 {
    20
}
fn default_eval_episodes() -> usize {
    10
}
fn default_seeds() -> usize {
    10
}

impl Budget {
    /// The core budget: evaluate every `steps / eval_points` steps.
    pub fn train_budget(&self) -> TrainBudget {
        TrainBudget {
            steps: self.steps,
            eval_every: (self.steps / self.eval_points.max(1)).max(1),
            eval_episodes: self.eval_episodes,
        }
    }
}

/// A sweep over one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// `"demonstrations"` sweeps the number of demonstrations given to
    /// Phases I and II (and to the SVM); any other name is a parameter of
    /// `domain` (the policy domain), set like `swirl env --set NAME=VALUE`.
    pub param: String,
    /// The values, in plot order.
    pub values: Vec<f64>,
    /// Axis label (default: `param`).
    #[serde(default)]
    pub label: Option<String>,
}

/// Overrides of `--quick` (a small run for a look in seconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Quick {
    /// Learning steps (default 2000).
    pub steps: u64,
    /// Seeds (default 2).
    pub seeds: usize,
    /// Greedy episodes per evaluation (default 3).
    pub eval_episodes: usize,
    /// Evaluation points (default 5).
    pub eval_points: u64,
    /// Sweep values (default: the first, middle and last of the full sweep).
    pub sweep_values: Option<Vec<f64>>,
    /// Q-learning hyper-parameters (default: the experiment's).
    pub q: Option<QParams>,
    /// MaxEnt-IRL parameters (default: the experiment's).
    pub maxent: Option<MaxEntParams>,
    /// Phase I parameters (default: the experiment's).
    pub segment: Option<SegmentParams>,
}

impl Default for Quick {
    fn default() -> Self {
        Quick {
            steps: 2000,
            seeds: 2,
            eval_episodes: 3,
            eval_points: 5,
            sweep_values: None,
            q: None,
            maxent: None,
            segment: None,
        }
    }
}

/// One experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// What the experiment reproduces (titles of tables and plots).
    pub title: String,
    /// The domain policies learn in and are measured on.
    pub domain: DomainConfig,
    /// The domain whose dynamics model Phase II is given (default: `domain`).
    /// Transfer experiments learn rewards on the unperturbed domain.
    #[serde(default)]
    pub reward_domain: Option<DomainConfig>,
    /// The domain the demonstrations come from (default: `reward_domain`,
    /// then `domain`): the demonstrator's domain, and the domain whose
    /// picture (Figure 2) shows the demonstrations and sub-goals.
    #[serde(default)]
    pub demo_domain: Option<DomainConfig>,
    /// The demonstrations.
    pub demonstrations: Demonstrations,
    /// The methods to compare, in report order.
    pub methods: Vec<Method>,
    /// Step budget and evaluation schedule.
    pub budget: Budget,
    /// Independent seeds per method (default 10).
    #[serde(default = "default_seeds")]
    pub seeds: usize,
    /// Base seed every unit's seed derives from (default 0).
    #[serde(default)]
    pub base_seed: u64,
    /// Q-learning hyper-parameters shared by every Q-learning-based method
    /// (none is tuned alone).
    #[serde(default)]
    pub q: QParams,
    /// Phase I (transition state clustering) parameters.
    #[serde(default)]
    pub segment: SegmentParams,
    /// Model-based Phase II (MaxEnt-IRL) parameters, for `swirl-mb` and `maxent-irl`.
    #[serde(default)]
    pub maxent: MaxEntParams,
    /// Model-free Phase II (quadratic reward) parameters.
    #[serde(default)]
    pub quadratic: QuadraticParams,
    /// Linear SVM parameters (`svm`).
    #[serde(default)]
    pub svm: SvmParams,
    /// Kernel SVM parameters (`svm-rbf`; default: `svm` with an RBF kernel).
    #[serde(default)]
    pub svm_rbf: Option<SvmParams>,
    /// An optional sweep.
    #[serde(default)]
    pub sweep: Option<Sweep>,
    /// `--quick` overrides.
    #[serde(default)]
    pub quick: Quick,
}

/// Run-time overrides from the command line.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--seeds`.
    pub seeds: Option<usize>,
    /// `--steps`.
    pub steps: Option<u64>,
    /// `--seed` (base seed).
    pub base_seed: Option<u64>,
    /// `--quick`.
    pub quick: bool,
}

/// Where the relative paths of an experiment file resolve.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// A directory on disk (the file's own directory).
    Dir(PathBuf),
    /// A directory of the files built into the binary (`envs`).
    BuiltIn(String),
}

/// A parsed, checked experiment with its overrides applied.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Name (file stem).
    pub name: String,
    /// The file it came from, as errors name it (for a built-in file,
    /// `NAME (built-in envs/NAME.ron)`).
    pub path: PathBuf,
    /// Where its relative paths resolve.
    pub base: Base,
    /// The resolved contents.
    pub file: ExperimentFile,
}

fn located(path: &str, message: impl Into<String>) -> Error {
    Error::input(path, message)
}

impl ExperimentFile {
    /// Check everything that can be checked without running.
    pub fn validate(&self, src: &str) -> Result<()> {
        if self.methods.is_empty() {
            return Err(located(
                src,
                "`methods` is empty: expected at least one method",
            ));
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(located(src, format!("method `{m}` is listed twice")));
            }
        }
        if self.budget.steps == 0 {
            return Err(located(src, "`budget.steps` must be positive"));
        }
        if self.budget.eval_points == 0 || self.budget.eval_points > self.budget.steps {
            return Err(located(
                src,
                "`budget.eval_points` must be between 1 and `budget.steps`",
            ));
        }
        if self.budget.eval_episodes == 0 {
            return Err(located(src, "`budget.eval_episodes` must be positive"));
        }
        if self.seeds == 0 {
            return Err(located(src, "`seeds` must be positive"));
        }
        match &self.demonstrations {
            Demonstrations::Fixture { count: Some(0), .. }
            | Demonstrations::Generate { count: 0, .. } => {
                return Err(located(src, "`demonstrations.count` must be positive"));
            }
            _ => {}
        }
        if let Some(s) = &self.sweep {
            if s.values.is_empty() {
                return Err(located(src, "`sweep.values` is empty"));
            }
            if let Some(v) = s.values.iter().find(|v| !v.is_finite()) {
                return Err(located(
                    src,
                    format!("`sweep.values` holds {v}: expected finite numbers"),
                ));
            }
            if s.param == "demonstrations"
                && let Some(v) = s.values.iter().find(|v| **v < 1.0 || v.fract() != 0.0)
            {
                return Err(located(
                    src,
                    format!("a sweep over `demonstrations` needs whole counts ≥ 1, found {v}"),
                ));
            }
        }
        let phase =
            |r: Result<()>, what: &str| r.map_err(|e| located(src, format!("`{what}`: {e}")));
        phase(self.q.validate().map_err(Error::from), "q")?;
        phase(self.segment.validate().map_err(Error::from), "segment")?;
        phase(self.maxent.validate().map_err(Error::from), "maxent")?;
        phase(self.quadratic.validate().map_err(Error::from), "quadratic")?;
        phase(self.svm.validate().map_err(Error::from), "svm")?;
        if let Some(s) = &self.svm_rbf {
            phase(s.validate().map_err(Error::from), "svm_rbf")?;
        }
        Ok(())
    }

    /// Apply `--quick` and the command-line overrides.
    pub fn apply(&mut self, o: &Overrides) {
        if o.quick {
            let q = self.quick.clone();
            self.budget.steps = q.steps.min(self.budget.steps);
            self.budget.eval_points = q.eval_points.min(self.budget.steps).max(1);
            self.budget.eval_episodes = q.eval_episodes;
            self.seeds = q.seeds;
            if let Some(p) = q.q {
                if let Demonstrations::Rollout { q: dq @ None, .. } = &mut self.demonstrations {
                    *dq = Some(self.q.clone());
                }
                self.q = p;
            }
            if let Some(p) = q.maxent {
                self.maxent = p;
            }
            if let Some(p) = q.segment {
                self.segment = p;
            }
            if let Some(s) = &mut self.sweep {
                s.values = match q.sweep_values {
                    Some(v) => v,
                    None => {
                        let v = &s.values;
                        let mut pick = vec![v[0], v[v.len() / 2], v[v.len() - 1]];
                        pick.dedup();
                        pick
                    }
                };
            }
        }
        if let Some(s) = o.steps {
            self.budget.steps = s;
            self.budget.eval_points = self.budget.eval_points.min(s.max(1));
        }
        if let Some(n) = o.seeds {
            self.seeds = n;
        }
        if let Some(b) = o.base_seed {
            self.base_seed = b;
        }
    }

    /// The fingerprint text of everything that determines a unit's result
    /// (the file without its seed count).
    pub fn fingerprint_text(&self) -> String {
        let mut f = self.clone();
        f.seeds = 0;
        f.quick = Quick::default();
        f.title.clear();
        serde_json::to_string(&f).unwrap_or_default()
    }
}

/// Parse and check an experiment file.
pub fn load(path: &Path, overrides: &Overrides) -> Result<Experiment> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into());
    let base = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    load_text(
        &text,
        &path.display().to_string(),
        name,
        Base::Dir(base),
        overrides,
    )
}

/// Parse and check the built-in experiment `name` (`envs/NAME.ron` built
/// into the binary).
pub fn load_builtin(name: &str, overrides: &Overrides) -> Result<Experiment> {
    let text = super::shipped::experiment(name)
        .ok_or_else(|| Error::Invalid(format!("no built-in experiment `{name}`")))?;
    let label = format!("{name} (built-in envs/{name}.ron)");
    load_text(
        text,
        &label,
        name.to_string(),
        Base::BuiltIn("envs".into()),
        overrides,
    )
}

/// Parse and check an experiment file's text; `src` names it in errors.
pub fn load_text(
    text: &str,
    src: &str,
    name: String,
    base: Base,
    overrides: &Overrides,
) -> Result<Experiment> {
    let mut file: ExperimentFile = from_str(text, Format::Ron, src).map_err(|e| match e {
        Error::Input {
            file,
            line,
            message,
        } if message.contains("Integer is out of bounds") => Error::Input {
            file,
            line,
            message: format!("{message}: expected a non-negative whole number"),
        },
        e => e,
    })?;
    file.validate(src)?;
    file.apply(overrides);
    file.validate(src)?;
    Ok(Experiment {
        name,
        path: PathBuf::from(src),
        base,
        file,
    })
}

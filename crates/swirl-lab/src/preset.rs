//! Presets: the phase settings an experiment file uses, for the phase
//! subcommands (`swirl segment|reward|train --preset NAME`).
//!
//! `--preset NAME` loads the experiment NAME (found as `swirl experiment
//! NAME` finds it: `$SWIRL_EXPERIMENTS`, `./envs`, then built in) and takes
//! its Phase I (`segment`), Phase II (`maxent`, `quadratic`) and Phase III
//! (`q`, `svm`) settings, not its `--quick` ones. `--preset paper` is the
//! paper's own setting: every library default, with the authors' grid or
//! car Q-learning settings (learned rewards replace the true reward).
use swirl_core::Result;
use swirl_policy::{QParams, SvmParams};
use swirl_reward::{MaxEntParams, QuadraticParams};
use swirl_segment::SegmentParams;

use crate::spec::Overrides;

/// The name of the paper's own settings.
pub const PAPER: &str = "paper";

/// The settings of one preset.
#[derive(Clone, Debug)]
pub struct Preset {
    /// What it came from (the experiment file as errors name it, or `paper`).
    pub source: String,
    /// Q-learning (`None`: the authors' grid settings on grid domains, car elsewhere).
    pub q: Option<QParams>,
    /// Phase I.
    pub segment: SegmentParams,
    /// Model-based Phase II.
    pub maxent: MaxEntParams,
    /// Model-free Phase II.
    pub quadratic: QuadraticParams,
    /// The SVM baseline.
    pub svm: SvmParams,
}

impl Preset {
    /// The paper's own settings.
    pub fn paper() -> Preset {
        Preset {
            source: PAPER.into(),
            q: None,
            segment: SegmentParams::default(),
            maxent: MaxEntParams::default(),
            quadratic: QuadraticParams::default(),
            svm: SvmParams::default(),
        }
    }

    /// The preset `name` (`paper`, or an experiment name or file).
    pub fn load(name: &str) -> Result<Preset> {
        if name == PAPER {
            return Ok(Preset::paper());
        }
        if crate::resolve(name).is_err() && !std::path::Path::new(name).exists() {
            return Err(swirl_core::Error::Invalid(format!(
                "unknown preset `{name}`: expected {PAPER}, one of {} or an experiment file",
                crate::known_names().join(", ")
            )));
        }
        let exp = crate::load(name, &Overrides::default())?;
        let f = exp.file;
        Ok(Preset {
            source: exp.path.display().to_string(),
            q: Some(f.q),
            segment: f.segment,
            maxent: f.maxent,
            quadratic: f.quadratic,
            svm: f.svm,
        })
    }

    /// The default preset of `domain`: the experiment of the same name when
    /// one is found, else the paper's settings.
    pub fn for_domain(domain: &str) -> Result<Preset> {
        match crate::resolve(domain) {
            Ok(_) => Preset::load(domain),
            Err(_) => Ok(Preset::paper()),
        }
    }

    /// The preset `choice` names, or `domain`'s default.
    pub fn choose(choice: Option<&str>, domain: &str) -> Result<Preset> {
        match choice {
            Some(name) => Preset::load(name),
            None => Preset::for_domain(domain),
        }
    }

    /// The Q-learning settings, on an environment with or without discrete states.
    pub fn q_params(&self, discrete: bool) -> QParams {
        match &self.q {
            Some(q) => q.clone(),
            None if discrete => QParams::grid(),
            None => QParams::car(),
        }
    }
}

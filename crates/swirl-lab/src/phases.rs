//! Phases I and II in one step, as `swirl train --method swirl --demos`
//! and Python's `swirl.train(..., method="swirl")` without `rewards` run
//! them: segment the demonstrations with the settings' `segment`, project
//! demonstrations and regions onto the columns the environment observes,
//! then learn one local reward per segment, by MaxEnt-IRL on the domain's
//! model or by the quadratic learner.
use swirl_core::{Demonstration, Error, Model, Result, Segmentation, Trajectory, as_dyn};
use swirl_reward::{LearnedRewards, MaxEntLearner, QuadraticLearner};
use swirl_segment::TscSegmenter;

use crate::preset::Preset;

/// The Phase II learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardLearnerKind {
    /// MaxEnt-IRL on the domain's dynamics model.
    MaxEnt,
    /// The covariance-scaled quadratic distance to the next sub-goal.
    Quadratic,
}

impl RewardLearnerKind {
    /// The name the command line and Python use (`maxent`, `quadratic`).
    pub fn name(self) -> &'static str {
        match self {
            RewardLearnerKind::MaxEnt => "maxent",
            RewardLearnerKind::Quadratic => "quadratic",
        }
    }
}

/// Why [`choose_reward_learner`] refused; each interface words it with its
/// own spelling of the option.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ChoiceError {
    /// A name other than `maxent` or `quadratic`.
    Unknown(String),
    /// `maxent` asked for on a domain without a dynamics model.
    NoModel,
}

/// The Phase II learner: the one `requested`, else MaxEnt-IRL where the
/// domain has a dynamics model and the quadratic learner where it has not
/// (the paper's rule).
pub fn choose_reward_learner(
    requested: Option<&str>,
    has_model: bool,
) -> std::result::Result<RewardLearnerKind, ChoiceError> {
    match requested {
        Some("maxent") if has_model => Ok(RewardLearnerKind::MaxEnt),
        Some("maxent") => Err(ChoiceError::NoModel),
        Some("quadratic") => Ok(RewardLearnerKind::Quadratic),
        Some(s) => Err(ChoiceError::Unknown(s.to_string())),
        None if has_model => Ok(RewardLearnerKind::MaxEnt),
        None => Ok(RewardLearnerKind::Quadratic),
    }
}

/// What [`phases_one_two`] learned.
#[derive(Debug)]
pub struct PhasesOneTwo {
    /// The demonstrations on the environment's columns (as given when no
    /// projection was needed).
    pub demos: Vec<Trajectory>,
    /// Phase I's regions, projected like the demonstrations.
    pub segmentation: Segmentation,
    /// Phase II's local rewards.
    pub rewards: LearnedRewards,
    /// Phase I's warnings that a user should see: the number of regions
    /// depends on the seed ([`swirl_segment::UNSTABLE_COUNT`]).
    pub warnings: Vec<String>,
}

/// Phases I and II on `demos` with `preset`'s settings.
///
/// `observed` names the columns the environment observes: demonstrations
/// and regions are projected onto them before Phase II (`None`: no
/// projection, the demonstrations' columns are the environment's).
/// `model` is the domain's dynamics model, which [`RewardLearnerKind::MaxEnt`]
/// needs.
pub fn phases_one_two(
    preset: &Preset,
    demos: &[Trajectory],
    observed: Option<&[String]>,
    model: Option<&dyn Model>,
    learner: RewardLearnerKind,
) -> Result<PhasesOneTwo> {
    if demos.is_empty() {
        return Err(Error::Invalid(
            "Phases I and II need at least one demonstration".into(),
        ));
    }
    let seg = TscSegmenter::new(preset.segment.clone())?.run(&as_dyn(demos))?;
    let warnings = seg
        .diagnostics
        .get("warnings")
        .and_then(|w| w.as_array())
        .into_iter()
        .flatten()
        .filter_map(|m| m.as_str())
        .filter(|m| m.starts_with(swirl_segment::UNSTABLE_COUNT))
        .map(str::to_string)
        .collect();
    let proj = match observed {
        Some(cols) => crate::engine::projection(demos[0].column_names(), cols)?,
        None => None,
    };
    let (demos, segmentation) = match proj {
        None => (demos.to_vec(), seg),
        Some(idx) => (
            demos
                .iter()
                .map(|d| d.select_columns(&idx))
                .collect::<Result<Vec<_>>>()?,
            seg.marginal(&idx)?,
        ),
    };
    let dd: Vec<&dyn Demonstration> = as_dyn(&demos);
    let rewards = match learner {
        RewardLearnerKind::MaxEnt => {
            let model = model.ok_or_else(|| {
                Error::Invalid("MaxEnt-IRL needs the domain's dynamics model".into())
            })?;
            MaxEntLearner::new(preset.maxent.clone())?.learn_rewards(
                &dd,
                &segmentation,
                Some(model),
            )?
        }
        RewardLearnerKind::Quadratic => {
            QuadraticLearner::new(preset.quadratic)?.learn_rewards(&dd, &segmentation)?
        }
    };
    Ok(PhasesOneTwo {
        demos,
        segmentation,
        rewards,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learner_follows_the_papers_rule_unless_asked() {
        use RewardLearnerKind::*;
        assert_eq!(choose_reward_learner(None, true), Ok(MaxEnt));
        assert_eq!(choose_reward_learner(None, false), Ok(Quadratic));
        assert_eq!(
            choose_reward_learner(Some("quadratic"), true),
            Ok(Quadratic)
        );
        assert_eq!(choose_reward_learner(Some("maxent"), true), Ok(MaxEnt));
        assert_eq!(
            choose_reward_learner(Some("maxent"), false),
            Err(ChoiceError::NoModel)
        );
        assert_eq!(
            choose_reward_learner(Some("svm"), true),
            Err(ChoiceError::Unknown("svm".into()))
        );
    }

    /// On GridWorld's committed demonstrations with the experiment's
    /// settings: the step gives what running Phase I and Phase II by hand
    /// gives, for both learners.
    #[test]
    fn matches_the_phases_run_one_by_one() {
        let preset = Preset::load("gridworld").unwrap();
        let demos = crate::shipped::demos("fixtures/demos/gridworld")
            .unwrap()
            .unwrap();
        let config = swirl_envs::DomainConfig::from_name("gridworld").unwrap();
        let model = config.build_model().unwrap().unwrap();
        let seg = TscSegmenter::new(preset.segment.clone())
            .unwrap()
            .run(&as_dyn(&demos))
            .unwrap();
        let dd = as_dyn(&demos);
        for kind in [RewardLearnerKind::MaxEnt, RewardLearnerKind::Quadratic] {
            let out = phases_one_two(&preset, &demos, None, Some(&*model), kind).unwrap();
            let by_hand = match kind {
                RewardLearnerKind::MaxEnt => MaxEntLearner::new(preset.maxent.clone())
                    .unwrap()
                    .learn_rewards(&dd, &seg, Some(&*model))
                    .unwrap(),
                RewardLearnerKind::Quadratic => QuadraticLearner::new(preset.quadratic)
                    .unwrap()
                    .learn_rewards(&dd, &seg)
                    .unwrap(),
            };
            assert_eq!(out.rewards, by_hand, "{}", kind.name());
            assert_eq!(
                serde_json::to_string(&out.segmentation).unwrap(),
                serde_json::to_string(&seg).unwrap()
            );
        }
    }
}

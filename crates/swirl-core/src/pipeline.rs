//! The phase traits and the generic pipeline that composes them.
//!
//! The paper's methods are compositions of the same three stages:
//!
//! | method | segmenter | reward learner | policy learner |
//! |---|---|---|---|
//! | SWIRL (model-based) | transition-state clustering | MaxEnt-IRL per segment | Q-learning on `(s, v)` |
//! | SWIRL (model-free) | transition-state clustering | quadratic per segment | Q-learning on `(s, v)` |
//! | MaxEnt-IRL | [`SingleSegment`] | MaxEnt-IRL, [`StationaryLearner`] | Q-learning on `s` |
//! | Q-learning | [`NoSegments`] | [`TaskReward`] | Q-learning |
//! | SVM | [`NoSegments`] | [`TaskReward`] | supervised SVM |
use std::sync::Arc;

use crate::demo::Demonstration;
use crate::env::{Env, Model};
use crate::error::Result;
use crate::policy::{LearningCurve, Policy, TrainBudget};
use crate::reward::{RewardSeq, Stationary};
use crate::segmentation::Segmentation;

/// Phase I: demonstrations → ordered sub-goal regions.
pub trait Segmenter: Send + Sync {
    /// Segment the demonstrations.
    fn segment(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation>;
}

/// Phase II: demonstrations + segmentation (+ dynamics) → local rewards.
pub trait RewardLearner: Send + Sync {
    /// Learn one local reward per segment. `Ok(None)` means "keep the task's
    /// own reward" (the Q-learning and supervised baselines).
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        model: Option<&dyn Model>,
    ) -> Result<Option<Box<dyn RewardSeq>>>;
}

/// What a policy learner is given besides the environment.
pub struct PolicyTask<'a> {
    /// The demonstrations (the supervised learner fits them; others may ignore them).
    pub demos: &'a [&'a dyn Demonstration],
    /// Learned local rewards, or `None` for the task's own reward. Shared, so
    /// a learned policy can keep the regions it tracks its stage with.
    pub rewards: Option<Arc<dyn RewardSeq>>,
    /// Step budget and evaluation schedule.
    pub budget: TrainBudget,
    /// Seed of every random choice of the learner.
    pub seed: u64,
}

/// A learned policy and its learning curve on the true reward.
pub struct Trained {
    /// The policy (greedy).
    pub policy: Box<dyn Policy>,
    /// Greedy evaluations along learning.
    pub curve: LearningCurve,
}

/// Phase III: environment + rewards → policy.
pub trait PolicyLearner: Send + Sync {
    /// Learn a policy on `env`, measuring it on the true reward.
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> Result<Trained>;
}

impl<T: Segmenter + ?Sized> Segmenter for Box<T> {
    fn segment(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        (**self).segment(demos)
    }
}
impl<T: RewardLearner + ?Sized> RewardLearner for Box<T> {
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        model: Option<&dyn Model>,
    ) -> Result<Option<Box<dyn RewardSeq>>> {
        (**self).learn(demos, segmentation, model)
    }
}
impl<T: PolicyLearner + ?Sized> PolicyLearner for Box<T> {
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> Result<Trained> {
        (**self).learn(env, task)
    }
}

/// The segmenter of methods without segments: no regions.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSegments;

impl Segmenter for NoSegments {
    fn segment(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        Ok(Segmentation {
            regions: vec![],
            transitions: vec![vec![]; demos.len()],
            columns: demos
                .first()
                .and_then(|d| d.columns())
                .map(|c| c.to_vec())
                .unwrap_or_default(),
            lengths: demos.iter().map(|d| d.len()).collect(),
            sources: demos.iter().map(|d| d.source().to_string()).collect(),
            diagnostics: serde_json::Value::Null,
        })
    }
}

/// The segmenter of the MaxEnt-IRL baseline: one segment per demonstration,
/// ending at its last state ([`Segmentation::single`]).
#[derive(Clone, Copy, Debug)]
pub struct SingleSegment {
    /// Ridge added to the final-state covariance.
    pub ridge: f64,
}

impl Default for SingleSegment {
    fn default() -> Self {
        SingleSegment { ridge: 1e-3 }
    }
}

impl Segmenter for SingleSegment {
    fn segment(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        Segmentation::single(demos, self.ridge)
    }
}

/// A reward learner whose output is one stationary reward
/// ([`Stationary`]): the first local reward of the inner learner, with no
/// stage. The MaxEnt-IRL baseline is MaxEnt-IRL on [`SingleSegment`]'s one
/// segment wrapped in it.
#[derive(Clone, Debug)]
pub struct StationaryLearner<L>(pub L);

impl<L: RewardLearner> RewardLearner for StationaryLearner<L> {
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        model: Option<&dyn Model>,
    ) -> Result<Option<Box<dyn RewardSeq>>> {
        Ok(self
            .0
            .learn(demos, segmentation, model)?
            .map(|r| Box::new(Stationary(r)) as Box<dyn RewardSeq>))
    }
}

/// The reward learner of methods that keep the task's own reward.
#[derive(Clone, Copy, Debug, Default)]
pub struct TaskReward;

impl RewardLearner for TaskReward {
    fn learn(
        &self,
        _demos: &[&dyn Demonstration],
        _segmentation: &Segmentation,
        _model: Option<&dyn Model>,
    ) -> Result<Option<Box<dyn RewardSeq>>> {
        Ok(None)
    }
}

/// Everything one run of the pipeline produced.
pub struct SwirlRun {
    /// Phase I output.
    pub segmentation: Segmentation,
    /// Phase II output (`None`: the task's own reward).
    pub rewards: Option<Arc<dyn RewardSeq>>,
    /// Phase III output.
    pub trained: Trained,
}

/// The SWIRL pipeline: a segmenter, a reward learner and a policy learner.
#[derive(Clone, Debug, Default)]
pub struct Swirl<S, R, P> {
    /// Phase I.
    pub segmenter: S,
    /// Phase II.
    pub reward_learner: R,
    /// Phase III.
    pub policy_learner: P,
}

impl<S: Segmenter, R: RewardLearner, P: PolicyLearner> Swirl<S, R, P> {
    /// Compose three phases.
    pub fn new(segmenter: S, reward_learner: R, policy_learner: P) -> Self {
        Swirl {
            segmenter,
            reward_learner,
            policy_learner,
        }
    }

    /// Run all three phases: segment `demos`, learn rewards (with `model`
    /// when given), learn a policy on `env` within `budget`.
    pub fn run(
        &self,
        demos: &[&dyn Demonstration],
        model: Option<&dyn Model>,
        env: &mut dyn Env,
        budget: TrainBudget,
        seed: u64,
    ) -> Result<SwirlRun> {
        budget.validate()?;
        let segmentation = self.segmenter.segment(demos)?;
        let rewards: Option<Arc<dyn RewardSeq>> = self
            .reward_learner
            .learn(demos, &segmentation, model)?
            .map(Arc::from);
        let task = PolicyTask {
            demos,
            rewards: rewards.clone(),
            budget,
            seed,
        };
        let trained = self.policy_learner.learn(env, &task)?;
        Ok(SwirlRun {
            segmentation,
            rewards,
            trained,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::{Trajectory, as_dyn};

    fn is_send_sync<T: Send + Sync>() {}

    #[test]
    fn public_types_are_send_sync() {
        is_send_sync::<Segmentation>();
        is_send_sync::<Trajectory>();
        is_send_sync::<crate::region::EllipsoidRegion>();
        is_send_sync::<Box<dyn Segmenter>>();
        is_send_sync::<Box<dyn RewardLearner>>();
        is_send_sync::<Box<dyn PolicyLearner>>();
    }

    #[test]
    fn baseline_segmenters() {
        let d = [Trajectory::from_rows(1, vec![0.0, 1.0, 2.0], None).unwrap()];
        let demos = as_dyn(&d);
        assert!(NoSegments.segment(&demos).unwrap().is_empty());
        assert_eq!(SingleSegment::default().segment(&demos).unwrap().len(), 1);
        let s = NoSegments.segment(&demos).unwrap();
        assert!(TaskReward.learn(&demos, &s, None).unwrap().is_none());
    }
}

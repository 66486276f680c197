//! Policies, training budgets, learning curves and the metrics of the paper.
use serde::{Deserialize, Serialize};

use crate::env::Env;
use crate::error::{Error, Result};
use crate::seed;

/// A policy over observations. Policies over the augmented state keep their
/// stage internally: `reset` starts an episode, `act` observes and chooses.
pub trait Policy: Send {
    /// Start a new episode.
    fn reset(&mut self);
    /// Choose the action for observation `obs` (greedy: no exploration).
    fn act(&mut self, obs: &[f64]) -> usize;
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn reset(&mut self) {
        (**self).reset()
    }
    fn act(&mut self, obs: &[f64]) -> usize {
        (**self).act(obs)
    }
}

/// How long to learn and how often to measure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainBudget {
    /// Learning steps (environment transitions).
    pub steps: u64,
    /// Evaluate every this many steps (the paper: budget / 20).
    pub eval_every: u64,
    /// Greedy evaluation episodes per point (the paper: 10).
    pub eval_episodes: usize,
}

impl TrainBudget {
    /// The paper's schedule: 20 evaluation points of 10 greedy episodes each.
    pub fn paper(steps: u64) -> Self {
        TrainBudget {
            steps,
            eval_every: (steps / 20).max(1),
            eval_episodes: 10,
        }
    }
    /// Check the budget.
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 {
            return Err(Error::param("steps", "must be positive"));
        }
        if self.eval_every == 0 {
            return Err(Error::param("eval_every", "must be positive"));
        }
        if self.eval_episodes == 0 {
            return Err(Error::param("eval_episodes", "must be positive"));
        }
        Ok(())
    }
}

/// One point of a learning curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Learning steps taken before this evaluation.
    pub step: u64,
    /// Mean true (delayed) return over the evaluation episodes.
    pub mean_return: f64,
    /// Fraction of evaluation episodes that completed the task.
    pub success_rate: f64,
    /// Fraction of evaluation episodes that ended before the step limit,
    /// whatever ended them (success, collision, pit): what the authors'
    /// earlier evaluation harness recorded as success.
    #[serde(default)]
    pub ended_early: f64,
}

/// A learning curve: greedy evaluations on the true reward along learning.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearningCurve {
    /// Evaluation points in step order.
    pub points: Vec<CurvePoint>,
    /// Learning (exploration) episodes finished within the budget; 0 for a
    /// learner that does not act in the environment (the supervised SVM).
    #[serde(default)]
    pub learning_episodes: u64,
    /// How many of those episodes completed the task (the environment's
    /// `success()` at termination): how often the delayed reward itself was
    /// met while learning, whatever reward the learner was given.
    #[serde(default)]
    pub learning_successes: u64,
}

impl LearningCurve {
    /// "AUC" as the paper reports it: the sum of the curve's mean returns.
    pub fn auc(&self) -> f64 {
        self.points.iter().map(|p| p.mean_return).sum()
    }
    /// "Max": the best mean return of the curve.
    pub fn max(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.mean_return)
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// Success rate of the last point.
    pub fn final_success(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.success_rate)
    }
    /// The first step at which the success rate reaches `level`, if ever.
    pub fn steps_to_success(&self, level: f64) -> Option<u64> {
        self.points
            .iter()
            .find(|p| p.success_rate >= level)
            .map(|p| p.step)
    }
    /// CSV with the header `step,mean_return,success_rate`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("step,mean_return,success_rate\n");
        for p in &self.points {
            s.push_str(&format!(
                "{},{},{}\n",
                p.step, p.mean_return, p.success_rate
            ));
        }
        s
    }
}

/// What a greedy evaluation measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Mean true return.
    pub mean_return: f64,
    /// Fraction of episodes that completed the task.
    pub success_rate: f64,
    /// Fraction of episodes that ended (terminated) before the step limit.
    pub ended_early: f64,
}

/// Run `episodes` greedy episodes of `policy` on `env`'s true reward.
/// Episode `e` is seeded with `seed::derive(seed, e)`, so an evaluation
/// depends only on `(policy, seed)`. Returns `(mean return, success rate)`;
/// [`evaluate_episodes`] also counts the episodes that ended early.
pub fn evaluate(
    env: &mut dyn Env,
    policy: &mut dyn Policy,
    episodes: usize,
    seed: u64,
) -> (f64, f64) {
    let e = evaluate_episodes(env, policy, episodes, seed);
    (e.mean_return, e.success_rate)
}

/// [`evaluate`], with every figure of the evaluation.
pub fn evaluate_episodes(
    env: &mut dyn Env,
    policy: &mut dyn Policy,
    episodes: usize,
    seed: u64,
) -> Evaluation {
    let mut total = 0.0;
    let mut wins = 0usize;
    let mut early = 0usize;
    for e in 0..episodes {
        env.reset(Some(seed::derive(seed, e as u64)));
        policy.reset();
        let mut ret = 0.0;
        loop {
            let a = policy.act(env.observation());
            let out = env.step(a);
            ret += out.reward;
            if out.terminated || out.truncated {
                early += out.terminated as usize;
                break;
            }
        }
        total += ret;
        wins += env.success() as usize;
    }
    let n = episodes.max(1) as f64;
    Evaluation {
        mean_return: total / n,
        success_rate: wins as f64 / n,
        ended_early: early as f64 / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn metrics_of_a_known_curve() {
        let c = LearningCurve {
            points: [0.0, 0.5, 1.0, 0.75]
                .iter()
                .enumerate()
                .map(|(i, &r)| CurvePoint {
                    step: i as u64 * 10,
                    mean_return: r,
                    success_rate: r,
                    ended_early: r,
                })
                .collect(),
            ..LearningCurve::default()
        };
        assert_eq!(c.auc(), 2.25);
        assert_eq!(c.max(), 1.0);
        assert_eq!(c.final_success(), 0.75);
        assert_eq!(c.steps_to_success(0.6), Some(20));
        assert!(
            c.to_csv()
                .starts_with("step,mean_return,success_rate\n0,0,0\n")
        );
    }
    #[test]
    fn budget_validation() {
        assert!(TrainBudget::paper(0).validate().is_err());
        assert_eq!(TrainBudget::paper(250_000).eval_every, 12_500);
    }
}

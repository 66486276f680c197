//! Acceptance on the paper's GridWorld (RLPy map `10x7-ACC2011`): goal
//! "0" at (7, 5) then goal "1" at (1, 2), 150k learning steps.
mod common;

use std::sync::Arc;

use common::GoalSeq;
use swirl_core::{LearningCurve, PolicyTask, RewardSeq, TrainBudget};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QParams, RewardMode};

/// The paper's budget for GridWorld.
const BUDGET: u64 = 150_000;
/// More greedy episodes per point than the paper's 10, for a tighter estimate.
const EVAL_EPISODES: usize = 50;

fn learn(rewards: Option<Arc<dyn RewardSeq>>, mode: RewardMode, seed: u64) -> LearningCurve {
    let mut env = DomainConfig::from_name("gridworld")
        .unwrap()
        .build_env()
        .unwrap();
    let task = PolicyTask {
        demos: &[],
        rewards,
        budget: TrainBudget {
            steps: BUDGET,
            eval_every: BUDGET / 20,
            eval_episodes: EVAL_EPISODES,
        },
        seed,
    };
    let params = QParams {
        reward_mode: mode,
        ..QParams::grid()
    };
    QLearner::new(params)
        .learn_q(env.as_mut(), &task)
        .unwrap()
        .1
}

/// SWIRL's augmented learner, with a reward sequence built from the two
/// goal cells (regions: the goal cells; local reward of segment j: +1 on
/// goal j, −1 in a pit, −0.001 × Euclidean distance to goal j), reaches
/// both goals in order in ≥ 90% of greedy episodes within 150k steps.
///
/// Plain Q-learning on the true reward cannot: the way from the start to
/// goal 0 and the way from goal 0 back to goal 1 share cells (the left
/// columns, and rows 7–8, the only crossings between the left and right
/// halves since row 6 is cut by the pit at (6, 2)), where the first leg
/// needs "down/right" and the second "up/left". A stationary policy over
/// cells fixes one action per cell, so after goal 0 it keeps pointing back
/// towards goal 0 and only the 10% action noise can carry it on: it
/// collects goal 0 and stalls.
#[test]
fn augmented_learner_solves_gridworld_plain_q_does_not() {
    let env = DomainConfig::from_name("gridworld")
        .unwrap()
        .build_env()
        .unwrap();
    assert_eq!(env.n_discrete_states(), Some(70));
    // Replace mode learns from the local rewards alone, so their signs
    // decide what a termination is worth: a dense negative reward (say
    // −0.1 × distance) makes the terminal pits a way out of a stream of
    // costs, and the learner jumps in (measured: 0% success). A local reward
    // that pays at the sub-goal, as MaxEnt-IRL's tends to, has no such trap.
    let pit = -1.0;
    let rewards: Arc<dyn RewardSeq> = Arc::new(GoalSeq {
        bonus: 1.0,
        penalties: vec![(vec![2.0, 0.0], pit), (vec![6.0, 2.0], pit)],
        ..GoalSeq::new(&[&[7.0, 5.0], &[1.0, 2.0]], 0.1, 0.001)
    });
    let mut pooled = Vec::new();
    for seed in [1u64, 2, 3] {
        let swirl = learn(Some(rewards.clone()), RewardMode::Replace, seed);
        let shaped = learn(Some(rewards.clone()), RewardMode::Shaping, seed);
        let plain = learn(None, RewardMode::Replace, seed);
        eprintln!(
            "seed {seed}: final success replace {} shaping {} plain {} (plain max {})",
            swirl.final_success(),
            shaped.final_success(),
            plain.final_success(),
            plain
                .points
                .iter()
                .map(|p| p.success_rate)
                .fold(0.0, f64::max)
        );
        // With 0.1 action noise some episodes slip into a pit whatever the
        // policy; the 90% bar is checked on the evaluation episodes pooled
        // over the three seeds (below), and no seed may fall under 80%.
        pooled.push(swirl.final_success());
        assert!(
            swirl.final_success() >= 0.8,
            "seed {seed}: augmented learner reached both goals in only {} of greedy episodes: {:?}",
            swirl.final_success(),
            swirl.points
        );
        // Shaping mode solves the task too, but at this budget its greedy
        // policy still oscillates between evaluation points (measured on
        // seed 1: 0.84 at 67.5k steps, 0.06 at 127.5k, 0.5 at the end), so
        // the claim checked is that it reaches a solving policy, not that
        // the last point is one.
        let shaped_best = shaped
            .points
            .iter()
            .map(|p| p.success_rate)
            .fold(0.0, f64::max);
        assert!(
            shaped_best >= 0.7,
            "seed {seed}: shaping mode never solved the task: {:?}",
            shaped.points
        );
        let plain_best = plain
            .points
            .iter()
            .map(|p| p.success_rate)
            .fold(0.0, f64::max);
        assert!(
            plain_best < 0.5,
            "seed {seed}: plain Q-learning should not solve the sequential task: {:?}",
            plain.points
        );
    }
    let mean = pooled.iter().sum::<f64>() / pooled.len() as f64;
    assert!(
        mean >= 0.9,
        "augmented learner reached both goals in {mean} of the pooled greedy episodes ({pooled:?})"
    );
}

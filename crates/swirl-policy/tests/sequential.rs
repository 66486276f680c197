//! The augmented learner solves a task whose goals must be reached in order;
//! plain Q-learning on the true reward cannot.
mod common;

use std::sync::Arc;

use common::{GoalSeq, SeqGrid};
use swirl_core::{Env, LearningCurve, PolicyTask, RewardSeq, TrainBudget};
use swirl_policy::{QLearner, QParams, RewardMode};

const BUDGET: u64 = 150_000;
const EVAL_EPISODES: usize = 50;

fn run(env: &mut dyn Env, rewards: Option<Arc<dyn RewardSeq>>, mode: RewardMode) -> LearningCurve {
    let task = PolicyTask {
        demos: &[],
        rewards,
        budget: TrainBudget {
            steps: BUDGET,
            eval_every: BUDGET / 20,
            eval_episodes: EVAL_EPISODES,
        },
        seed: 11,
    };
    let params = QParams {
        reward_mode: mode,
        ..QParams::grid()
    };
    QLearner::new(params).learn_q(env, &task).unwrap().1
}

/// On a corridor with goal 0 at the left end and goal 1 at the right end
/// (start in the middle), reaching both in order needs different actions in
/// the same cell: left before goal 0, right after. A stationary policy over
/// cells fixes one action per cell, so it cannot both leave the start
/// leftwards and later cross it rightwards; only the noise (10% random
/// actions) can carry it, which over the 30 cells of a corridor almost never
/// happens. The augmented state (cell, stage) separates the two situations.
#[test]
fn augmented_learner_reaches_goals_in_order_plain_q_cannot() {
    let mut env = SeqGrid::corridor();
    let g0 = env.goal_obs(0);
    let g1 = env.goal_obs(1);
    // Distance rewards alone make the sub-goal a place to avoid in the
    // paper's Replace mode (arriving at goal 0 switches to the far goal's
    // larger distances, so hovering next to goal 0 is worth more); a cost
    // per segment still ahead removes that. Shaping mode needs no such care.
    let rewards: Arc<dyn RewardSeq> = Arc::new(GoalSeq {
        stage_cost: 0.5,
        ..GoalSeq::new(&[&g0, &g1], 0.1, 0.1)
    });
    let bare: Arc<dyn RewardSeq> = Arc::new(GoalSeq::new(&[&g0, &g1], 0.1, 0.1));
    let swirl = run(&mut env, Some(rewards), RewardMode::Replace);
    let shaped = run(&mut env, Some(bare.clone()), RewardMode::Shaping);
    let bare_replace = run(&mut env, Some(bare), RewardMode::Replace);
    let plain = run(&mut env, None, RewardMode::Replace);
    eprintln!(
        "final success: replace {} shaping {} replace-without-stage-cost {} plain {}",
        swirl.final_success(),
        shaped.final_success(),
        bare_replace.final_success(),
        plain.final_success()
    );
    assert!(
        swirl.final_success() >= 0.9,
        "augmented: final success {} ({:?})",
        swirl.final_success(),
        swirl.points
    );
    assert!(
        shaped.final_success() >= 0.9,
        "shaping: final success {}",
        shaped.final_success()
    );
    assert!(
        plain.max() < 0.5 && plain.final_success() < 0.5,
        "plain Q-learning should fail: {:?}",
        plain.points
    );
}

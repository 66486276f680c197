//! The whole model-free SWIRL pipeline on PP-PO's demonstrations, as
//! `swirl experiment pp-po` runs one `swirl-mf` unit:
//!
//! - Phase I: transition state clustering (default `SegmentParams`) of the
//!   5 RRT demonstrations of PP-FO (seed 1), in (x, y, heading, speed);
//! - the projection onto PP-PO's observation (x, y, heading) is done
//!   once in the setup, as the runner does it once per experiment;
//! - Phase II: the quadratic (model-free) local rewards;
//! - Phase III: 250,000 steps of Q-learning with 1000 Gaussian RBFs
//!   (the authors' car settings) on the augmented state, evaluated every
//!   12,500 steps with 10 greedy episodes (the paper's schedule).
//!
//! Also each phase alone, so the total can be split.
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use swirl_core::{
    Demonstration, PolicyLearner, PolicyTask, RewardLearner, Segmenter, Swirl, TrainBudget,
    Trajectory, as_dyn,
};
use swirl_envs::DomainConfig;
use swirl_policy::{QLearner, QParams};
use swirl_reward::{QuadraticLearner, QuadraticParams};
use swirl_segment::{SegmentParams, TscSegmenter};

const STEPS: u64 = 250_000;

/// PP-FO's demonstrations without the speed column (PP-PO's observation).
fn pp_po_demos() -> Vec<Trajectory> {
    let fo = DomainConfig::from_name("pp-fo")
        .unwrap()
        .demonstrate(5, 1)
        .unwrap();
    fo.iter()
        .map(|d| {
            let mut data = vec![];
            for t in 0..d.len() {
                data.extend_from_slice(&d.state(t)[..3]);
            }
            Trajectory::new(
                d.column_names()[..3].to_vec(),
                data,
                d.actions().map(|a| a.to_vec()),
            )
            .unwrap()
        })
        .collect()
}

fn pipeline(c: &mut Criterion) {
    let demos = pp_po_demos();
    let dd: Vec<&dyn Demonstration> = as_dyn(&demos);
    let domain = DomainConfig::from_name("pp-po").unwrap();
    let segmenter = TscSegmenter::new(SegmentParams::default()).unwrap();
    let rewards = QuadraticLearner::new(QuadraticParams::default()).unwrap();
    let learner = QLearner {
        params: QParams::car(),
    };
    let swirl = Swirl::new(segmenter.clone(), rewards, learner.clone());
    let budget = TrainBudget::paper(STEPS);

    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10);
    g.bench_function("pp-po/swirl-mf/phase1-tsc", |b| {
        b.iter(|| black_box(segmenter.segment(&dd).unwrap().len()))
    });
    let seg = segmenter.segment(&dd).unwrap();
    g.bench_function("pp-po/swirl-mf/phase2-quadratic", |b| {
        b.iter(|| black_box(rewards.learn(&dd, &seg, None).unwrap().map(|r| r.len())))
    });
    let learned: Option<std::sync::Arc<dyn swirl_core::RewardSeq>> =
        rewards.learn(&dd, &seg, None).unwrap().map(Into::into);
    g.bench_function("pp-po/swirl-mf/phase3-250k-steps", |b| {
        b.iter(|| {
            let mut env = domain.build_env().unwrap();
            let task = PolicyTask {
                demos: &dd,
                rewards: learned.clone(),
                budget,
                seed: 7,
            };
            black_box(learner.learn(env.as_mut(), &task).unwrap().curve.auc())
        })
    });
    g.bench_function("pp-po/swirl-mf/whole-250k-steps", |b| {
        b.iter(|| {
            let mut env = domain.build_env().unwrap();
            let run = swirl.run(&dd, None, env.as_mut(), budget, 7).unwrap();
            black_box(run.trained.curve.auc())
        })
    });
    g.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);

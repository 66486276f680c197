//! The shaping potential's within-segment term on the committed GridWorld
//! demonstrations (docs/POLICY.md, "The potential's scale"): with the
//! rewards' recorded scale it varies along every segment's demonstration
//! states, for both Phase II learners.
use std::path::PathBuf;

use swirl_core::io::read_demos;
use swirl_core::{Demonstration, RewardSeq, Segmenter, Stage};
use swirl_envs::DomainConfig;
use swirl_lab::preset::Preset;
use swirl_policy::QParams;
use swirl_policy::qlearn::potential;
use swirl_reward::{LearnedRewards, MaxEntLearner, QuadraticLearner};
use swirl_segment::TscSegmenter;

fn gridworld_demos() -> Vec<swirl_core::Trajectory> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/demos/gridworld");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    paths.sort();
    read_demos(&paths).unwrap()
}

/// The within-segment term `σ(z/T)` of the potential at stage `j`, on the
/// demonstration states of segment `j`: its smallest and largest value.
fn term_range(
    r: &LearnedRewards,
    demos: &[&dyn Demonstration],
    seg: &swirl_core::Segmentation,
    j: usize,
    normalize: bool,
) -> (f64, f64) {
    let p = QParams::default();
    let k = r.len();
    let mut stage = Stage::new();
    for _ in 0..j {
        stage.observe(r, r.region(stage.reached()).center());
    }
    assert_eq!(stage.reached(), j);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, d) in demos.iter().enumerate() {
        for t in seg.segment_ranges(i)[j].clone() {
            let phi = potential(
                r,
                d.state(t),
                stage,
                4,
                p.shaping_scale,
                p.shaping_temperature,
                normalize,
            );
            // Φ = c·(j + σ)/(k + 1), so σ = Φ·(k + 1)/c − j.
            let s = phi * (k + 1) as f64 / p.shaping_scale - j as f64;
            lo = lo.min(s);
            hi = hi.max(s);
        }
    }
    (lo, hi)
}

#[test]
fn the_within_segment_term_varies_along_every_segment() {
    let demos = gridworld_demos();
    let dd: Vec<&dyn Demonstration> = demos.iter().map(|d| d as &dyn Demonstration).collect();
    let preset = Preset::for_domain("gridworld").unwrap();
    let seg = TscSegmenter::new(preset.segment.clone())
        .unwrap()
        .segment(&dd)
        .unwrap();
    assert!(seg.len() >= 2, "{} regions", seg.len());
    let model = DomainConfig::from_name("gridworld")
        .unwrap()
        .build_model()
        .unwrap()
        .unwrap();
    let learned = [
        MaxEntLearner::new(preset.maxent.clone())
            .unwrap()
            .learn_rewards(&dd, &seg, Some(&*model))
            .unwrap(),
        QuadraticLearner::new(preset.quadratic)
            .unwrap()
            .learn_rewards(&dd, &seg)
            .unwrap(),
    ];
    // The defect the scale removes is present in this data: unscaled, the
    // term of some segment of a MaxEnt reward on the per-dimension
    // quadratic features is constant (saturated) along it.
    let quadratic = MaxEntLearner::new(swirl_reward::MaxEntParams {
        features: swirl_reward::FeatureKind::Quadratic,
        angles: false,
        ..preset.maxent.clone()
    })
    .unwrap()
    .learn_rewards(&dd, &seg, Some(&*model))
    .unwrap();
    let saturated = (0..seg.len())
        .filter(|&j| {
            let (lo, hi) = term_range(&quadratic, &dd, &seg, j, false);
            hi - lo < 1e-3
        })
        .count();
    assert!(saturated >= 1, "no saturated MaxEnt segment unscaled");
    for r in &learned {
        for j in 0..seg.len() {
            assert!(r.potential_scale(j).is_some(), "{} segment {j}", r.method());
            let (lo, hi) = term_range(r, &dd, &seg, j, true);
            // Standardized, the demonstrated states of a segment span
            // about σ(−2)..σ(2); a spread of 0.1 is far from saturation.
            assert!(
                hi - lo > 0.1 && lo > 1e-3 && hi < 1.0 - 1e-3,
                "{} segment {j}: the term spans {lo:.4}..{hi:.4}",
                r.method()
            );
        }
    }
}

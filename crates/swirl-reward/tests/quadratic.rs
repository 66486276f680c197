//! The model-free quadratic learner and the reward file checks.
use swirl_core::{EllipsoidRegion, RewardLearner, RewardSeq, Segmentation, Trajectory, as_dyn};
use swirl_reward::{LearnedRewards, LocalReward, QuadraticLearner, QuadraticParams};

fn demos() -> Vec<Trajectory> {
    // Two demonstrations: x goes 0 → 2 (segment 0, target (2, 0)), then y goes 0 → 3 (segment 1).
    let mk = |jitter: f64, name: &str| {
        let mut d = Vec::new();
        for t in 0..5 {
            d.extend_from_slice(&[0.5 * t as f64 + jitter, 0.1 * jitter * t as f64]);
        }
        for t in 1..=6 {
            d.extend_from_slice(&[2.0 + 0.05 * jitter * t as f64, 0.5 * t as f64]);
        }
        Trajectory::new(vec!["x".into(), "y".into()], d, None)
            .unwrap()
            .with_source(name)
    };
    vec![mk(0.0, "a.csv"), mk(0.1, "b.csv")]
}

fn segmentation() -> Segmentation {
    let r = |m: [f64; 2], t: f64| {
        EllipsoidRegion::new(m.to_vec(), vec![0.1, 0.0, 0.0, 0.1], [t, t], None).unwrap()
    };
    Segmentation {
        regions: vec![r([2.0, 0.0], 4.0), r([2.0, 3.0], 10.0)],
        transitions: vec![vec![4, 10], vec![4, 10]],
        columns: vec!["x".into(), "y".into()],
        lengths: vec![11, 11],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    }
}

#[test]
fn each_segment_rewards_its_own_target() {
    let d = demos();
    let learner = QuadraticLearner::new(QuadraticParams::default()).unwrap();
    let r = learner.learn_rewards(&as_dyn(&d), &segmentation()).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r.method(), "quadratic");
    assert_eq!(r.reward(0, &[2.0, 0.0], 0), 0.0);
    assert!(r.reward(0, &[1.0, 0.0], 0) < 0.0);
    assert!(r.reward(1, &[2.0, 3.0], 0) == 0.0 && r.reward(1, &[2.0, 0.0], 0) < 0.0);
    // Precision = (Q + λI)⁻¹ with Q the covariance of segment 0's states.
    let LocalReward::Quadratic { precision, mean } = &r.segments()[0].reward else {
        panic!()
    };
    assert_eq!(mean, &vec![2.0, 0.0]);
    let mut states = Vec::new();
    for demo in &d {
        for t in 0..5 {
            states.extend_from_slice(&demo.data()[2 * t..2 * t + 2]);
        }
    }
    let mut q = swirl_core::stats::covariance(&states, 2);
    q[0] += 1e-3;
    q[3] += 1e-3;
    let prod = swirl_core::linalg::matmul(&q, &precision.concat(), 2, 2, 2);
    for i in 0..2 {
        for j in 0..2 {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((prod[i * 2 + j] - want).abs() < 1e-9, "{prod:?}");
        }
    }
    // Low variance along y in segment 0 is penalized more than along x.
    assert!(r.reward(0, &[2.0, 0.3], 0) < r.reward(0, &[1.7, 0.0], 0));
    // Through the trait, and through JSON/RON.
    let boxed = learner
        .learn(&as_dyn(&d), &segmentation(), None)
        .unwrap()
        .unwrap();
    assert_eq!(boxed.reward(1, &[1.0, 1.0], 0), r.reward(1, &[1.0, 1.0], 0));
    let back: LearnedRewards = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);
    let ron = swirl_core::io::to_string(&r, swirl_core::io::Format::Ron).unwrap();
    let back: LearnedRewards =
        swirl_core::io::from_str(&ron, swirl_core::io::Format::Ron, "r.ron").unwrap();
    assert_eq!(back, r);
}

#[test]
fn bad_inputs_are_one_line_errors() {
    let d = demos();
    let learner = QuadraticLearner::default();
    // A segmentation of other demonstrations.
    let e = learner
        .learn_rewards(&as_dyn(&d[..1]), &segmentation())
        .unwrap_err()
        .to_string();
    assert!(e.contains("describes 2 demonstrations but 1"), "{e}");
    let mut s = segmentation();
    s.lengths = vec![11, 12];
    let e = learner
        .learn_rewards(&as_dyn(&d), &s)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("b.csv: has 11 steps but the segmentation expects 12"),
        "{e}"
    );
    // A segment with fewer states than features: 1 state in 2 dimensions.
    let one = vec![Trajectory::from_rows(2, vec![0.0, 0.0, 1.0, 1.0], None).unwrap()];
    let r =
        EllipsoidRegion::new(vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0], [0.0, 0.0], None).unwrap();
    let s = Segmentation {
        regions: vec![r.clone(), r],
        transitions: vec![vec![0, 1]],
        columns: vec![],
        lengths: vec![2],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    let e = learner
        .learn_rewards(&as_dyn(&one), &s)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segment 0: 1 states, fewer than its 2 features"),
        "{e}"
    );
    // A singular covariance (y is constant in segment 1 of `flat`) without ridge.
    let flat = vec![
        Trajectory::from_rows(2, (0..8).flat_map(|t| [t as f64, 1.0]).collect(), None).unwrap(),
    ];
    let r =
        EllipsoidRegion::new(vec![7.0, 1.0], vec![1.0, 0.0, 0.0, 1.0], [7.0, 7.0], None).unwrap();
    let s = Segmentation {
        regions: vec![r],
        transitions: vec![vec![7]],
        columns: vec![],
        lengths: vec![8],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    let no_ridge = QuadraticLearner::new(QuadraticParams { ridge: 0.0 }).unwrap();
    let e = no_ridge
        .learn_rewards(&as_dyn(&flat), &s)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segment 0: the covariance of its states is singular"),
        "{e}"
    );
    // ... and the default ridge handles it with a finite reward.
    let ok = learner.learn_rewards(&as_dyn(&flat), &s).unwrap();
    assert!(ok.reward(0, &[3.0, 1.5], 0).is_finite());
    assert!(QuadraticLearner::new(QuadraticParams { ridge: -1.0 }).is_err());
    assert!(QuadraticLearner::new(QuadraticParams { ridge: f64::NAN }).is_err());
    // A segmentation without regions.
    let s = Segmentation {
        regions: vec![],
        transitions: vec![vec![]],
        columns: vec![],
        lengths: vec![8],
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    assert!(
        learner
            .learn_rewards(&as_dyn(&flat), &s)
            .unwrap_err()
            .to_string()
            .contains("no regions")
    );
}

#[test]
fn reward_files_are_checked_when_read() {
    let region = r#"{"mean":[0.0],"covariance":[[1.0]],"time":[0.0,1.0]}"#;
    let good = format!(
        r#"{{"method":"quadratic","segments":[{{"region":{region},"reward":{{"Quadratic":{{"mean":[0.0],"precision":[[2.0]]}}}}}}]}}"#
    );
    let r: LearnedRewards = serde_json::from_str(&good).unwrap();
    assert_eq!(r.reward(0, &[1.0], 0), -2.0);
    for bad in [
        good.replace("[[2.0]]", "[[-2.0]]"),
        good.replace("[[2.0]]", "[[2.0, 1.0]]"),
        good.replace(
            r#""mean":[0.0],"precision""#,
            r#""mean":[0.0, 1.0],"precision""#,
        ),
        good.replace("\"method\"", "\"methd\""),
        r#"{"method":"maxent","segments":[]}"#.to_string(),
    ] {
        let e = serde_json::from_str::<LearnedRewards>(&bad);
        assert!(e.is_err(), "{bad}");
    }
    let lin = format!(
        r#"{{"method":"maxent","segments":[{{"region":{region},"reward":{{"Linear":{{"theta":[1.0,2.0],"features":{{"Quadratic":{{"center":[0.0],"scale":[0.0]}}}}}}}}}}]}}"#
    );
    assert!(
        serde_json::from_str::<LearnedRewards>(&lin).is_err(),
        "zero scale"
    );
    let lin = lin.replace("\"scale\":[0.0]", "\"scale\":[2.0]");
    let r: LearnedRewards = serde_json::from_str(&lin).unwrap();
    assert_eq!(r.reward(0, &[2.0], 0), 1.0 + 2.0);
}

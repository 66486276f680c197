//! Discretization of a continuous model, MaxEnt-IRL on it with rewards
//! evaluated on continuous observations, and the choice of feature map.
use rand::RngExt;
use swirl_core::{
    Demonstration, EllipsoidRegion, Model, RewardSeq, Segmentation, Trajectory, as_dyn, seed,
};
use swirl_reward::{
    FeatureKind, GridParams, MaxEntLearner, MaxEntParams, RewardError, StateLocator, discretize,
};

/// A point on the square [0, 3]² with a hidden speed factor `s ∈ [0.5, 1.5]`
/// (constant along an episode) that the observation `(x, y)` omits, as
/// PP-PO hides the car's speed. Actions: stay, +x, −x, +y, −y; a move is
/// `0.25·s` long and with probability 0.2 only half as long. The corner
/// `x > 2.7, y < 0.3` is a terminal pit.
struct Point {
    broken: bool,
}

const MOVES: [(f64, f64); 5] = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];

impl Model for Point {
    fn state_dim(&self) -> usize {
        3
    }
    fn n_actions(&self) -> usize {
        5
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 3.0), (0.0, 3.0), (0.5, 1.5)]
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(&state[..2]);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let (dx, dy) = MOVES[action];
        for (f, p) in [(1.0, 0.8), (0.5, if self.broken { 0.1 } else { 0.2 })] {
            let step = 0.25 * state[2] * f;
            out.push((
                vec![
                    (state[0] + dx * step).clamp(0.0, 3.0),
                    (state[1] + dy * step).clamp(0.0, 3.0),
                    state[2],
                ],
                p,
            ));
        }
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        state[0] > 2.7 && state[1] < 0.3
    }
}

#[test]
fn discretized_model_is_a_valid_mdp_with_absorbing_terminals() {
    let params = GridParams {
        resolution: vec![6, 6, 2],
        samples_per_cell: 16,
        terminal_share: None,
        ..GridParams::default()
    };
    let d = discretize(&Point { broken: false }, &params).unwrap();
    assert_eq!(d.mdp.n_states, 72);
    d.mdp.validate().unwrap();
    // The cell holding the pit corner is absorbing by its centre's rule
    // (its centre (2.75, 0.25) is in the pit)...
    let pit = d.grid.cell_of(&[2.9, 0.1, 1.0]);
    assert!(d.mdp.terminal[pit]);
    // ...but not by the default share rule: the pit covers 0.3² / 0.5² =
    // 36% of the cell, below the share 0.5.
    let by_share = GridParams {
        terminal_share: Some(0.5),
        ..params.clone()
    };
    assert!(
        !discretize(&Point { broken: false }, &by_share)
            .unwrap()
            .mdp
            .terminal[pit]
    );
    for a in 0..5 {
        assert_eq!(d.mdp.transitions[pit * 5 + a], vec![(pit, 1.0)]);
    }
    // A move shorter than a cell leaves it with a fractional probability
    // when several points per cell are sampled, and never from the centre alone.
    let cell = d.grid.cell_of(&[1.25, 1.25, 0.75]);
    let leave = |mdp: &swirl_core::TabularMdp| -> f64 {
        mdp.transitions[cell * 5 + 1]
            .iter()
            .filter(|e| e.0 != cell)
            .map(|e| e.1)
            .sum()
    };
    let p16 = leave(&d.mdp);
    assert!(p16 > 0.1 && p16 < 0.6, "leaving probability {p16}");
    let centre_only = GridParams {
        samples_per_cell: 1,
        ..params.clone()
    };
    let d1 = discretize(&Point { broken: false }, &centre_only).unwrap();
    assert_eq!(leave(&d1.mdp), 0.0);
    // Same seed, same model.
    assert_eq!(discretize(&Point { broken: false }, &params).unwrap(), d);
}

#[test]
fn hidden_state_components_tie_and_share_the_weight() {
    let params = GridParams {
        resolution: vec![4, 4, 3],
        samples_per_cell: 2,
        ..GridParams::default()
    };
    let d = discretize(&Point { broken: false }, &params).unwrap();
    let loc = StateLocator::new(&d.mdp).unwrap();
    let hits = loc.locate(&[0.4, 2.6]);
    assert_eq!(hits.len(), 3, "{hits:?}");
    for &(s, w) in &hits {
        assert!((w - 1.0 / 3.0).abs() < 1e-12);
        let o = d.mdp.observation(s);
        assert!((o[0] - 0.375).abs() < 1e-12 && (o[1] - 2.625).abs() < 1e-12);
    }
}

#[test]
fn models_whose_outcomes_do_not_sum_to_one_are_rejected() {
    let e = discretize(&Point { broken: true }, &GridParams::default()).unwrap_err();
    assert!(e.to_string().contains("sum to 0.9"), "{e}");
    let bad = GridParams {
        resolution: vec![2, 2],
        ..GridParams::default()
    };
    assert!(matches!(
        discretize(&Point { broken: false }, &bad),
        Err(RewardError::Param { .. })
    ));
    let huge = GridParams {
        cells: 1000,
        ..GridParams::default()
    };
    assert!(discretize(&Point { broken: false }, &huge).is_err());
}

/// Demonstrations on the continuous model: a controller that steps toward
/// `goal` along the axis with the larger gap, then stays.
fn demos_to(goal: [f64; 2], n: usize, len: usize, s: u64) -> Vec<Trajectory> {
    let model = Point { broken: false };
    let mut rng = seed::rng(s);
    let mut out = Vec::new();
    let mut succ = Vec::new();
    for i in 0..n {
        let mut x = vec![
            rng.random_range(0.0..1.2),
            rng.random_range(1.8..3.0),
            rng.random_range(0.5..1.5),
        ];
        let mut data = Vec::new();
        let mut actions = Vec::new();
        for _ in 0..len {
            data.extend_from_slice(&x[..2]);
            let (gx, gy) = (goal[0] - x[0], goal[1] - x[1]);
            let a = if gx.abs().max(gy.abs()) < 0.15 {
                0
            } else if gx.abs() > gy.abs() {
                if gx > 0.0 { 1 } else { 2 }
            } else if gy > 0.0 {
                3
            } else {
                4
            };
            actions.push(a);
            model.outcomes(&x, a, &mut succ);
            x = if rng.random::<f64>() < succ[0].1 {
                succ[0].0.clone()
            } else {
                succ[1].0.clone()
            };
        }
        out.push(
            Trajectory::new(vec!["x".into(), "y".into()], data, Some(actions))
                .unwrap()
                .with_source(format!("demo{i}")),
        );
    }
    out
}

fn one_segment(demos: &[Trajectory], goal: [f64; 2]) -> Segmentation {
    let t = (demos[0].len() - 1) as f64;
    Segmentation {
        regions: vec![
            EllipsoidRegion::new(goal.to_vec(), vec![0.05, 0.0, 0.0, 0.05], [t, t], None).unwrap(),
        ],
        transitions: demos.iter().map(|d| vec![d.len() - 1]).collect(),
        columns: vec!["x".into(), "y".into()],
        lengths: demos.iter().map(|d| d.len()).collect(),
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    }
}

/// Peak of segment 0's reward over a fine grid of continuous observations.
fn peak(rewards: &dyn RewardSeq) -> [f64; 2] {
    let mut best = (f64::NEG_INFINITY, [0.0, 0.0]);
    for i in 0..=60 {
        for j in 0..=60 {
            let x = [i as f64 * 0.05, j as f64 * 0.05];
            let r = rewards.reward(0, &x, 0);
            assert!(r.is_finite());
            if r > best.0 {
                best = (r, x);
            }
        }
    }
    best.1
}

#[test]
fn feature_maps_and_subgoal_recovery_on_a_continuous_model() {
    let goal = [2.1, 0.9];
    let demos = demos_to(goal, 8, 24, 5);
    let segmentation = one_segment(&demos, goal);
    let grid = GridParams {
        resolution: vec![10, 10, 2],
        samples_per_cell: 8,
        ..GridParams::default()
    };
    let mut report = Vec::new();
    for kind in [
        FeatureKind::Linear,
        FeatureKind::Quadratic,
        FeatureKind::Rbf { per_dim: 5 },
    ] {
        let params = MaxEntParams {
            features: kind,
            grid: grid.clone(),
            ..MaxEntParams::default()
        };
        let learner = MaxEntLearner::new(params).unwrap();
        let t0 = std::time::Instant::now();
        let rewards = learner
            .learn_rewards(
                &as_dyn(&demos),
                &segmentation,
                Some(&Point { broken: false }),
            )
            .unwrap();
        let secs = t0.elapsed().as_secs_f64();
        let p = peak(&rewards);
        let dist = ((p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2)).sqrt();
        let fit = rewards.segments()[0].fit.clone().unwrap();
        report.push((kind, dist));
        eprintln!(
            "features {kind:?}: reward peak {p:?}, {dist:.3} from the sub-goal; {} iterations, converged {}, gap {:.1e}, {:.0} ms",
            fit.iterations,
            fit.converged,
            fit.gap,
            secs * 1e3
        );
    }
    // The quadratic map can say "go to this point": its peak is within one
    // grid cell (0.3) of the sub-goal. A linear map cannot: its peak is on
    // the border of the box.
    assert!(
        report[1].1 <= 0.3,
        "quadratic peak {:.3} from the sub-goal",
        report[1].1
    );
    assert!(report[0].1 > report[1].1);
    let _ = demos[0].len();
}

#[test]
fn maxent_input_errors_are_one_line() {
    let goal = [2.1, 0.9];
    let demos = demos_to(goal, 3, 10, 1);
    let seg = one_segment(&demos, goal);
    let learner = MaxEntLearner::default();
    let d = as_dyn(&demos);
    let e = learner
        .learn_rewards(&d, &seg, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs a dynamics model"), "{e}");
    // Segmentation of other demonstrations.
    let e = learner
        .learn_rewards(&d[..2], &seg, Some(&Point { broken: false }))
        .unwrap_err()
        .to_string();
    assert!(e.contains("describes 3 demonstrations but 2"), "{e}");
    // Fewer states than features: 1-state segments, 4 quadratic features... use RBFs.
    let short = demos_to(goal, 1, 3, 2);
    let seg_short = one_segment(&short, goal);
    let rbf = MaxEntLearner::new(MaxEntParams {
        features: FeatureKind::Rbf { per_dim: 3 },
        grid: GridParams {
            resolution: vec![4, 4, 1],
            ..GridParams::default()
        },
        ..MaxEntParams::default()
    })
    .unwrap();
    let e = rbf
        .learn_rewards(&as_dyn(&short), &seg_short, Some(&Point { broken: false }))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segment 0: 3 states, fewer than the 9 reward features"),
        "{e}"
    );
    assert!(!e.contains('\n'));
    // Bad parameters are refused before any work.
    assert!(
        MaxEntLearner::new(MaxEntParams {
            tolerance: -1.0,
            ..MaxEntParams::default()
        })
        .is_err()
    );
    let parsed: Result<MaxEntParams, _> = serde_json::from_str(r#"{"tolerence": 1e-3}"#);
    assert!(parsed.is_err());
    let parsed: MaxEntParams =
        serde_json::from_str(r#"{"l2": 0.5, "grid": {"cells": 4}}"#).unwrap();
    assert_eq!(parsed.grid.cells, 4);
    assert_eq!(parsed.max_iters, MaxEntParams::default().max_iters);
}

//! The reward-quality check (`swirl_reward::quality`) and the grid fitted
//! to the demonstrations (`fitted_grid`): closed forms, a brute-force
//! chain, and property tests of their invariants.
use proptest::prelude::*;
use swirl_core::{Demonstration, EllipsoidRegion, Env, Model, StepOutcome, TabularMdp, Trajectory};
use swirl_reward::{
    FeatureKind, GridFit, GridParams, LocalReward, Locate, QualityParams, SegmentStart,
    discretize_for, fitted_grid, greedy_values, reach_quality,
};

/// Tolerance of the closed-form checks (sums of a dozen doubles of order 10).
const TOL: f64 = 1e-12;

/// A line of `n` cells; actions: 0 = left, 1 = right; with probability
/// `slip` the move is not made (seeded). Observation = state = the cell.
#[derive(Clone)]
struct Line {
    n: usize,
    slip: f64,
    pos: usize,
    t: usize,
    rng: u64,
    obs: [f64; 1],
}

impl Line {
    fn new(n: usize, slip: f64) -> Self {
        Line {
            n,
            slip,
            pos: 0,
            t: 0,
            rng: 1,
            obs: [0.0],
        }
    }
    fn mdp(&self) -> TabularMdp {
        let n = self.n;
        let mut transitions = Vec::new();
        for s in 0..n {
            for a in 0..2 {
                let to = if a == 0 {
                    s.saturating_sub(1)
                } else {
                    (s + 1).min(n - 1)
                };
                if to == s || self.slip == 0.0 {
                    transitions.push(vec![(to, 1.0)]);
                } else {
                    let mut row = vec![(s, self.slip), (to, 1.0 - self.slip)];
                    row.sort_by_key(|e| e.0);
                    transitions.push(row);
                }
            }
        }
        TabularMdp {
            n_states: n,
            n_actions: 2,
            transitions,
            obs_dim: 1,
            observations: (0..n).map(|s| s as f64).collect(),
            terminal: vec![false; n],
        }
    }
}

impl Env for Line {
    fn name(&self) -> &str {
        "line"
    }
    fn obs_dim(&self) -> usize {
        1
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn obs_bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, (self.n - 1) as f64)]
    }
    fn obs_names(&self) -> Vec<String> {
        vec!["x".into()]
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into()]
    }
    fn reset(&mut self, seed: Option<u64>) -> &[f64] {
        if let Some(s) = seed {
            self.rng = swirl_core::seed::splitmix64(s) | 1;
        }
        self.pos = 0;
        self.t = 0;
        self.obs = [0.0];
        &self.obs
    }
    fn step(&mut self, action: usize) -> StepOutcome {
        self.rng = swirl_core::seed::splitmix64(self.rng);
        let u = (self.rng >> 11) as f64 / (1u64 << 53) as f64;
        if u >= self.slip {
            self.pos = if action == 0 {
                self.pos.saturating_sub(1)
            } else {
                (self.pos + 1).min(self.n - 1)
            };
        }
        self.t += 1;
        self.obs = [self.pos as f64];
        StepOutcome {
            reward: 0.0,
            terminated: false,
            truncated: self.t >= 1000,
        }
    }
    fn observation(&self) -> &[f64] {
        &self.obs
    }
    fn state(&self) -> &[f64] {
        &self.obs
    }
    fn set_state(&mut self, state: &[f64]) -> swirl_core::Result<()> {
        if state.len() != 1 || !(state[0] >= 0.0) || state[0] > (self.n - 1) as f64 {
            return Err(swirl_core::Error::Invalid(format!(
                "bad line state {state:?}"
            )));
        }
        self.pos = state[0] as usize;
        self.obs = [self.pos as f64];
        Ok(())
    }
    fn success(&self) -> bool {
        false
    }
    fn max_steps(&self) -> usize {
        1000
    }
    fn clone_box(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

fn region_at(x: f64) -> EllipsoidRegion {
    EllipsoidRegion::new(vec![x], vec![0.01], [0.0, 100.0], Some(1.0)).unwrap()
}

fn bowl_at(x: f64) -> LocalReward {
    LocalReward::Quadratic {
        mean: vec![x],
        precision: vec![vec![1.0]],
    }
}

/// Value iteration against its closed form on a two-state chain: the
/// absorbing state 1 earns 1 per step, so after `n` sweeps
/// `V_n(1) = (1 − γⁿ)/(1 − γ)` and `Q(0, right) = γ V_{n−1}(1)`.
#[test]
fn greedy_values_match_the_geometric_series() {
    let mdp = TabularMdp {
        n_states: 2,
        n_actions: 2,
        transitions: vec![
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
        ],
        obs_dim: 1,
        observations: vec![0.0, 1.0],
        terminal: vec![false, true],
    };
    let g: f64 = 0.9;
    for n in [1usize, 2, 5, 40] {
        let q = greedy_values(&mdp, &[0.0, 1.0], &[false, true], g, n);
        let v1 = (1.0 - g.powi(n as i32)) / (1.0 - g);
        let v1_prev = (1.0 - g.powi(n as i32 - 1)) / (1.0 - g);
        assert!(
            (q[2] - v1).abs() < TOL && (q[3] - v1).abs() < TOL,
            "{n}: {q:?}"
        );
        assert!((q[1] - g * v1_prev).abs() < TOL, "{n}: {q:?}");
        // Staying at 0 is worth γ·V(0), one step further from state 1: less
        // (equal, 0, after one sweep).
        assert!(q[0] < q[1] || (n == 1 && q[0] == q[1]), "{n}: {q:?}");
    }
}

#[test]
fn a_reward_peaking_at_the_sub_goal_reaches_it_and_one_peaking_elsewhere_does_not() {
    let mut env = Line::new(8, 0.2);
    let mdp = env.mdp();
    let starts = vec![
        SegmentStart {
            state: vec![1.0],
            actions: Some(vec![1; 20]),
        },
        SegmentStart {
            state: vec![3.0],
            actions: Some(vec![0; 20]),
        },
    ];
    let params = QualityParams {
        rollouts: 7,
        ..QualityParams::default()
    };
    let region = region_at(6.0);
    let good = reach_quality(
        &mdp,
        Locate::Observation,
        &bowl_at(6.0),
        &region,
        &starts,
        8,
        &mut env,
        &params,
    )
    .unwrap();
    assert_eq!((good.learned, good.task), (1.0, 1.0), "{good:?}");
    // Replay: the first start walks right (reaches), the second left (never).
    assert_eq!(good.replay, Some(0.5));
    assert_eq!((good.rollouts, good.horizon), (14, 16));
    let bad = reach_quality(
        &mdp,
        Locate::Observation,
        &bowl_at(0.0),
        &region,
        &starts,
        8,
        &mut env,
        &params,
    )
    .unwrap();
    assert_eq!(bad.learned, 0.0);
    assert_eq!(bad.task, 1.0);
    // A horizon too short to walk there: nobody reaches it.
    let short = reach_quality(
        &mdp,
        Locate::Observation,
        &bowl_at(6.0),
        &region,
        &starts[..1],
        1,
        &mut env,
        &QualityParams {
            horizon_factor: 1.0,
            ..params
        },
    )
    .unwrap();
    assert_eq!(
        (short.learned, short.task, short.replay),
        (0.0, 0.0, Some(0.0))
    );
}

#[test]
fn bad_inputs_to_the_reach_check_are_one_line_errors() {
    let mut env = Line::new(5, 0.0);
    let mdp = env.mdp();
    let region = region_at(4.0);
    let start = |x: f64, a: usize| SegmentStart {
        state: vec![x],
        actions: Some(vec![a; 3]),
    };
    let p = QualityParams::default();
    let run = |env: &mut Line, starts: &[SegmentStart], p: &QualityParams| {
        reach_quality(
            &mdp,
            Locate::Observation,
            &bowl_at(4.0),
            &region,
            starts,
            3,
            env,
            p,
        )
        .unwrap_err()
        .to_string()
    };
    for (starts, params, want) in [
        (vec![], p, "at least one start"),
        (vec![start(9.0, 1)], p, "start state"),
        (vec![start(0.0, 5)], p, "action 5"),
        (
            vec![start(0.0, 1)],
            QualityParams { rollouts: 0, ..p },
            "quality.rollouts",
        ),
        (
            vec![start(0.0, 1)],
            QualityParams { discount: 1.0, ..p },
            "quality.discount",
        ),
    ] {
        let e = run(&mut env, &starts, &params);
        assert!(e.contains(want) && !e.contains('\n'), "{e}");
    }
}

/// A box model with the identity observation (an angle in the last
/// dimension when `angle`), moving by the action's unit vector × 0.1.
struct BoxModel {
    bounds: Vec<(f64, f64)>,
}

impl Model for BoxModel {
    fn state_dim(&self) -> usize {
        self.bounds.len()
    }
    fn n_actions(&self) -> usize {
        2 * self.bounds.len()
    }
    fn state_bounds(&self) -> Vec<(f64, f64)> {
        self.bounds.clone()
    }
    fn observe(&self, state: &[f64], obs: &mut Vec<f64>) {
        obs.clear();
        obs.extend_from_slice(state);
    }
    fn outcomes(&self, state: &[f64], action: usize, out: &mut Vec<(Vec<f64>, f64)>) {
        out.clear();
        let mut n = state.to_vec();
        let j = action / 2;
        n[j] = (n[j] + if action.is_multiple_of(2) { 0.1 } else { -0.1 })
            .clamp(self.bounds[j].0, self.bounds[j].1);
        out.push((n, 1.0));
    }
    fn is_terminal(&self, state: &[f64]) -> bool {
        state[0] > self.bounds[0].1 - 0.5
    }
}

fn demo(rows: &[Vec<f64>]) -> Trajectory {
    let d = rows[0].len();
    Trajectory::new(
        (0..d).map(|j| format!("c{j}")).collect(),
        rows.concat(),
        None,
    )
    .unwrap()
}

#[test]
fn the_fitted_grid_follows_the_steps_and_its_closed_form() {
    use std::f64::consts::PI;
    let model = BoxModel {
        bounds: vec![(-10.0, 10.0), (-PI, PI)],
    };
    // x from 0 to 1 in steps of 0.1; the angle crosses ±π in steps of 0.1.
    let rows: Vec<Vec<f64>> = (0..=10)
        .map(|t| {
            let a = PI - 0.3 + 0.1 * t as f64;
            vec![0.1 * t as f64, (a + PI).rem_euclid(2.0 * PI) - PI]
        })
        .collect();
    let d = demo(&rows);
    let (bounds, res) = fitted_grid(&model, &GridParams::default(), &[&d as &dyn Demonstration])
        .unwrap()
        .unwrap();
    // x: [0, 1] ± 10% → [-0.1, 1.1], 1.2 / (1.0 × 0.1) = 12 cells.
    assert!((bounds[0].0 + 0.1).abs() < 1e-9 && (bounds[0].1 - 1.1).abs() < 1e-9);
    assert_eq!(res[0], 12);
    // The angle's values span nearly the circle (they wrap), its wrapped
    // steps are 0.1: the whole box, 2π / 0.1 → 63 cells.
    assert_eq!(bounds[1], (-PI, PI));
    assert_eq!(res[1], 63);
    // A grid given by hand is not fitted.
    let given = GridParams {
        resolution: vec![4, 4],
        ..GridParams::default()
    };
    assert!(
        fitted_grid(&model, &given, &[&d as &dyn Demonstration])
            .unwrap()
            .is_none()
    );
}

#[test]
fn a_cell_is_terminal_by_the_share_of_its_terminal_points() {
    // Terminal for x > 0.5 on [-1, 1]: the cell [0, 1] has its centre 0.5
    // on the boundary (not terminal, `>`), but about half its points are.
    let model = BoxModel {
        bounds: vec![(-1.0, 1.0)],
    };
    let centre_rule = GridParams {
        resolution: vec![2],
        fit: None,
        terminal_share: None,
        samples_per_cell: 64,
        ..GridParams::default()
    };
    let d = discretize_for(&model, &centre_rule, &[]).unwrap();
    assert_eq!(d.mdp.terminal, vec![false, false]);
    let share = GridParams {
        terminal_share: Some(0.3),
        ..centre_rule.clone()
    };
    let d = discretize_for(&model, &share, &[]).unwrap();
    assert_eq!(d.mdp.terminal, vec![false, true]);
    let strict = GridParams {
        terminal_share: Some(0.9),
        ..centre_rule
    };
    let d = discretize_for(&model, &strict, &[]).unwrap();
    assert_eq!(d.mdp.terminal, vec![false, false]);
}

#[test]
fn angles_enter_the_quadratic_map_as_sine_and_cosine() {
    use std::f64::consts::PI;
    let rows = [0.0, 3.0, 1.0, -3.0, 2.0, 3.1];
    let m = FeatureKind::Quadratic.build_with(&rows, 2, &[1]).unwrap();
    let f = m.eval(&[1.0, 0.7]);
    assert!((f[1] - 0.7f64.sin()).abs() < TOL && (f[3] - 0.7f64.cos()).abs() < TOL);
    // Continuous across ±π.
    let (a, b) = (m.eval(&[1.0, PI - 1e-9]), m.eval(&[1.0, -PI + 1e-9]));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-8));
    // The map round-trips through JSON with its angles.
    let back: swirl_reward::FeatureMap =
        serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(back, m);
    // RBF: wrapped differences, so ±π are one point.
    let r = FeatureKind::Rbf { per_dim: 3 }
        .build_with(&rows, 2, &[1])
        .unwrap();
    let (a, b) = (r.eval(&[1.0, PI - 1e-9]), r.eval(&[1.0, -PI + 1e-9]));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The fitted box holds every demonstration state, lies in the model's
    /// box, and the grid respects its cell limits.
    #[test]
    fn fitted_bounds_contain_every_demo_state(
        d in 1usize..4,
        seedv in 0u64..1000,
        n in 2usize..30,
        step in 0.001f64..2.0,
        max_cells in 10usize..5000,
    ) {
        let mut rng = swirl_core::seed::rng(seedv);
        use rand::RngExt;
        let model = BoxModel { bounds: vec![(-5.0, 5.0); d] };
        let mut x: Vec<f64> = (0..d).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
        let mut rows = Vec::new();
        for _ in 0..n {
            rows.push(x.clone());
            for v in x.iter_mut() {
                *v = (*v + step * (rng.random::<f64>() - 0.5)).clamp(-5.0, 5.0);
            }
        }
        let dm = demo(&rows);
        let fit = GridFit { max_cells, ..GridFit::default() };
        let params = GridParams { fit: Some(fit), ..GridParams::default() };
        let (bounds, res) = fitted_grid(&model, &params, &[&dm as &dyn Demonstration])
            .unwrap()
            .unwrap();
        for row in &rows {
            for j in 0..d {
                prop_assert!(bounds[j].0 <= row[j] && row[j] <= bounds[j].1);
            }
        }
        for j in 0..d {
            prop_assert!(bounds[j].0 >= -5.0 && bounds[j].1 <= 5.0 && bounds[j].0 < bounds[j].1);
            prop_assert!(res[j] >= fit.min_cells);
        }
        let total: usize = res.iter().product();
        prop_assert!(total <= max_cells.max(fit.min_cells.pow(d as u32)));
    }

    /// Reach shares lie in [0, 1], and the task reward solved on the exact
    /// model of a slip-free line always reaches a region within the horizon.
    #[test]
    fn reach_shares_are_in_the_unit_interval(
        n in 3usize..9,
        goal in 0usize..9,
        peak in 0usize..9,
        slip in 0.0f64..0.5,
        s0 in 0usize..9,
    ) {
        let (goal, peak, s0) = (goal % n, peak % n, s0 % n);
        let mut env = Line::new(n, slip);
        let mdp = env.mdp();
        let starts = vec![SegmentStart { state: vec![s0 as f64], actions: Some(vec![1; n]) }];
        let q = reach_quality(
            &mdp, Locate::Observation, &bowl_at(peak as f64), &region_at(goal as f64),
            &starts, n, &mut env, &QualityParams { rollouts: 3, ..QualityParams::default() },
        ).unwrap();
        for v in [q.learned, q.task, q.replay.unwrap()] {
            prop_assert!((0.0..=1.0).contains(&v));
        }
        if slip == 0.0 {
            prop_assert_eq!(q.task, 1.0);
        }
        if peak == goal && slip == 0.0 {
            prop_assert_eq!(q.learned, 1.0);
        }
    }
}

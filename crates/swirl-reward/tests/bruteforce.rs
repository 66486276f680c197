//! MaxEnt-IRL against brute-force enumeration of every trajectory on tiny MDPs.
mod common;

use common::{random_mdp, random_vec};
use swirl_reward::maxent::*;

/// Tolerance of the enumerations (probabilities and feature counts).
const TOL: f64 = 1e-9;

/// Every action sequence of a deterministic MDP from `s0`: (states, actions).
fn enumerate_det(
    mdp: &swirl_core::TabularMdp,
    s0: usize,
    horizon: usize,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let na = mdp.n_actions;
    let mut out = Vec::new();
    for code in 0..na.pow(horizon as u32) {
        let mut c = code;
        let mut s = s0;
        let (mut states, mut actions) = (Vec::new(), Vec::new());
        for _ in 0..horizon {
            let a = c % na;
            c /= na;
            states.push(s);
            actions.push(a);
            s = mdp.transitions[s * na + a][0].0;
        }
        out.push((states, actions));
    }
    out
}

fn features_of(f: &FeatureMatrix, na: usize, states: &[usize], actions: &[usize]) -> Vec<f64> {
    let mut c = vec![0.0; f.n_features()];
    for (&s, &a) in states.iter().zip(actions) {
        let row = match f.layout() {
            FeatureLayout::State => f.row(s),
            FeatureLayout::StateAction => f.row(s * na + a),
        };
        for (ci, fi) in c.iter_mut().zip(row) {
            *ci += fi;
        }
    }
    c
}

fn feature_matrix(
    layout: FeatureLayout,
    ns: usize,
    na: usize,
    k: usize,
    seed: u64,
) -> FeatureMatrix {
    match layout {
        FeatureLayout::State => {
            FeatureMatrix::state(ns, na, k, random_vec(ns * k, -1.0, 1.0, seed))
        }
        FeatureLayout::StateAction => {
            FeatureMatrix::state_action(ns, na, k, random_vec(ns * na * k, -1.0, 1.0, seed))
        }
    }
    .unwrap()
}

#[test]
fn deterministic_trajectory_distribution_is_exp_return_over_z() {
    for (case, &(ns, horizon, layout)) in [
        (3, 3, FeatureLayout::State),
        (4, 4, FeatureLayout::State),
        (5, 4, FeatureLayout::State),
        (4, 3, FeatureLayout::StateAction),
        (5, 4, FeatureLayout::StateAction),
    ]
    .iter()
    .enumerate()
    {
        let na = 2;
        let mdp = random_mdp(ns, na, 1, 100 + case as u64);
        let dynamics = Dynamics::new(&mdp).unwrap();
        let f = feature_matrix(layout, ns, na, 3, 200 + case as u64);
        let theta = random_vec(3, -2.0, 2.0, 300 + case as u64);
        let mut r = Vec::new();
        f.reward(&theta, &mut r);
        let pol = soft_backward(&dynamics, &r, horizon);
        // start distribution over all states
        let p0 = random_vec(ns, 0.1, 1.0, 400 + case as u64);
        let z0: f64 = p0.iter().sum();
        let p0: Vec<f64> = p0.iter().map(|p| p / z0).collect();
        let mut want_counts = [0.0; 3];
        for s0 in 0..ns {
            let trajs = enumerate_det(&mdp, s0, horizon);
            let returns: Vec<f64> = trajs
                .iter()
                .map(|(s, a)| {
                    features_of(&f, na, s, a)
                        .iter()
                        .zip(&theta)
                        .map(|(x, y)| x * y)
                        .sum()
                })
                .collect();
            let log_z = swirl_core::stats::log_sum_exp(&returns);
            // V_T(s0) is the log partition function of the trajectories from s0.
            assert!((pol.value(horizon, s0) - log_z).abs() < TOL, "case {case}");
            for ((states, actions), ret) in trajs.iter().zip(&returns) {
                let p_bf = (ret - log_z).exp();
                let p_pol: f64 = (0..horizon)
                    .map(|t| pol.probs(horizon - t, states[t])[actions[t]])
                    .product();
                assert!(
                    (p_bf - p_pol).abs() < TOL,
                    "case {case}: brute force {p_bf} vs backward pass {p_pol}"
                );
                let fc = features_of(&f, na, states, actions);
                for i in 0..3 {
                    want_counts[i] += p0[s0] * p_bf * fc[i];
                }
            }
        }
        let starts = vec![StartMass {
            length: horizon,
            mass: p0.iter().cloned().enumerate().collect(),
        }];
        let occ = occupancy(
            &dynamics,
            &pol,
            &starts,
            layout == FeatureLayout::StateAction,
        );
        let got = f.counts(&occ);
        for i in 0..3 {
            assert!(
                (got[i] - want_counts[i]).abs() < TOL,
                "case {case}: feature {i}: forward pass {} vs enumeration {}",
                got[i],
                want_counts[i]
            );
        }
    }
}

/// Enumerate the tree of a stochastic MDP under the soft policy:
/// accumulates (probability, return, Σ log π, feature counts) per leaf.
#[allow(clippy::too_many_arguments)]
fn walk(
    mdp: &swirl_core::TabularMdp,
    pol: &SoftPolicy,
    f: &FeatureMatrix,
    theta: &[f64],
    s: usize,
    to_go: usize,
    prob: f64,
    ret: f64,
    logpi: f64,
    counts: &mut Vec<f64>,
    acc: &mut (f64, f64, Vec<f64>, Vec<f64>),
) {
    let na = mdp.n_actions;
    for a in 0..na {
        let pa = pol.probs(to_go, s)[a];
        let row = match f.layout() {
            FeatureLayout::State => f.row(s),
            FeatureLayout::StateAction => f.row(s * na + a),
        };
        let r: f64 = row.iter().zip(theta).map(|(x, y)| x * y).sum();
        let k = counts.len();
        for i in 0..k {
            counts[i] += row[i];
        }
        if to_go == 1 {
            let p = prob * pa;
            acc.0 += p; // total probability
            acc.1 += p * (ret + r - (logpi + pa.ln())); // return + causal entropy
            for i in 0..k {
                acc.2[i] += p * counts[i];
            }
            // state marginal at the last step
            acc.3[s] += prob * pa;
        } else {
            for &(n, q) in &mdp.transitions[s * na + a] {
                walk(
                    mdp,
                    pol,
                    f,
                    theta,
                    n,
                    to_go - 1,
                    prob * pa * q,
                    ret + r,
                    logpi + pa.ln(),
                    counts,
                    acc,
                );
            }
        }
        for i in 0..k {
            counts[i] -= row[i];
        }
    }
}

#[test]
fn stochastic_soft_value_and_feature_counts_match_enumeration() {
    for (case, &(ns, horizon, layout)) in [
        (3, 3, FeatureLayout::State),
        (4, 4, FeatureLayout::State),
        (5, 3, FeatureLayout::StateAction),
        (4, 4, FeatureLayout::StateAction),
    ]
    .iter()
    .enumerate()
    {
        let na = 2;
        let mdp = random_mdp(ns, na, 3, 500 + case as u64);
        let dynamics = Dynamics::new(&mdp).unwrap();
        let k = 3;
        let f = feature_matrix(layout, ns, na, k, 600 + case as u64);
        let theta = random_vec(k, -2.0, 2.0, 700 + case as u64);
        let mut r = Vec::new();
        f.reward(&theta, &mut r);
        let pol = soft_backward(&dynamics, &r, horizon);
        for s0 in 0..ns {
            let mut acc = (0.0, 0.0, vec![0.0; k], vec![0.0; ns]);
            walk(
                &mdp,
                &pol,
                &f,
                &theta,
                s0,
                horizon,
                1.0,
                0.0,
                0.0,
                &mut vec![0.0; k],
                &mut acc,
            );
            assert!((acc.0 - 1.0).abs() < TOL, "probabilities sum to {}", acc.0);
            // The soft value is the expected return plus the causal entropy
            // of the soft policy (the maximum causal entropy identity).
            assert!(
                (acc.1 - pol.value(horizon, s0)).abs() < TOL,
                "case {case} s0 {s0}: enumeration {} vs V {}",
                acc.1,
                pol.value(horizon, s0)
            );
            let starts = vec![StartMass {
                length: horizon,
                mass: vec![(s0, 1.0)],
            }];
            let occ = occupancy(
                &dynamics,
                &pol,
                &starts,
                layout == FeatureLayout::StateAction,
            );
            let got = f.counts(&occ);
            for i in 0..k {
                assert!((got[i] - acc.2[i]).abs() < TOL, "case {case}: feature {i}");
            }
            // per-time visitation: last-step marginal matches the enumeration
            let mut start = vec![0.0; ns];
            start[s0] = 1.0;
            let d = visitation(&dynamics, &pol, &start, horizon);
            for s in 0..ns {
                assert!((d[(horizon - 1) * ns + s] - acc.3[s]).abs() < TOL);
            }
        }
    }
}

#[test]
fn gradient_is_the_derivative_of_the_objective() {
    // The gradient f̄ − E[f] − λθ from the forward pass against central
    // finite differences of the objective computed by the backward pass only.
    let (ns, na, k) = (5, 3, 4);
    let mdp = random_mdp(ns, na, 3, 42);
    let dynamics = Dynamics::new(&mdp).unwrap();
    let f = FeatureMatrix::state(ns, na, k, random_vec(ns * k, -1.0, 1.0, 43)).unwrap();
    let paths = vec![
        StatePath {
            states: vec![0, 1, 2, 3],
            actions: None,
        },
        StatePath {
            states: vec![4, 4],
            actions: None,
        },
        StatePath {
            states: vec![2, 0, 1, 1, 3, 4],
            actions: None,
        },
    ];
    let problem = MaxEntProblem::from_paths(&dynamics, &f, &paths).unwrap();
    let theta = random_vec(k, -1.0, 1.0, 44);
    let l2 = 0.1;
    let g = problem.gradient(&theta, l2);
    let h = 1e-5;
    for i in 0..k {
        let mut tp = theta.clone();
        tp[i] += h;
        let mut tm = theta.clone();
        tm[i] -= h;
        let fd = (problem.objective(&tp, l2) - problem.objective(&tm, l2)) / (2.0 * h);
        assert!((fd - g[i]).abs() < 1e-7, "∂L/∂θ{i}: {fd} vs {}", g[i]);
    }
}

#[test]
fn fit_matches_feature_counts_on_a_small_problem() {
    let (ns, na, k) = (5, 2, 3);
    let mdp = random_mdp(ns, na, 2, 7);
    let dynamics = Dynamics::new(&mdp).unwrap();
    let f = FeatureMatrix::state(ns, na, k, random_vec(ns * k, -1.0, 1.0, 8)).unwrap();
    // Demonstration statistics produced by a known θ: the fit must find
    // weights whose expected counts match them.
    let truth = vec![1.0, -0.5, 0.8];
    let starts = vec![
        StartMass {
            length: 4,
            mass: vec![(0, 0.5)],
        },
        StartMass {
            length: 3,
            mass: vec![(3, 0.25), (1, 0.25)],
        },
    ];
    let base = MaxEntProblem::new(&dynamics, &f, vec![0.0; k], starts.clone()).unwrap();
    let emp = base.expected_counts(&truth);
    let problem = MaxEntProblem::new(&dynamics, &f, emp.clone(), starts).unwrap();
    for optimizer in [
        Optimizer::Lbfgs { memory: 5 },
        Optimizer::GradientAscent { step: 0.3 },
    ] {
        let opts = FitOptions {
            optimizer,
            tolerance: 1e-8,
            max_iters: 20_000,
            l2: 0.0,
        };
        let fit = problem.fit(&opts, None).unwrap();
        assert!(fit.converged, "{optimizer:?}: gap {}", fit.gap);
        let e = problem.expected_counts(&fit.theta);
        let mean_len = 0.5 * 4.0 + 0.5 * 3.0;
        for i in 0..k {
            assert!(
                (e[i] - emp[i]).abs() <= 1e-8 * mean_len + 1e-12,
                "{optimizer:?}"
            );
        }
    }
}

#[test]
fn bad_models_and_inputs_are_errors() {
    let mut mdp = random_mdp(3, 2, 2, 1);
    mdp.transitions[1] = vec![(0, 0.5), (1, 0.3)];
    let e = Dynamics::new(&mdp).unwrap_err().to_string();
    assert!(e.contains("sums to 0.8"), "{e}");
    let mdp = random_mdp(3, 2, 2, 1);
    let d = Dynamics::new(&mdp).unwrap();
    let f = FeatureMatrix::state(3, 2, 1, vec![0.0, 1.0, 2.0]).unwrap();
    assert!(FeatureMatrix::state(3, 2, 1, vec![0.0, f64::NAN, 2.0]).is_err());
    assert!(MaxEntProblem::from_paths(&d, &f, &[]).is_err());
    assert!(
        MaxEntProblem::from_paths(
            &d,
            &f,
            &[StatePath {
                states: vec![5],
                actions: None
            }]
        )
        .is_err()
    );
    let sa = FeatureMatrix::state_action(3, 2, 1, vec![0.0; 6]).unwrap();
    let e = MaxEntProblem::from_paths(
        &d,
        &sa,
        &[StatePath {
            states: vec![0, 1],
            actions: None,
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no action"), "{e}");
    let p = MaxEntProblem::from_paths(
        &d,
        &f,
        &[StatePath {
            states: vec![0, 1],
            actions: None,
        }],
    )
    .unwrap();
    let bad = FitOptions {
        tolerance: f64::NAN,
        ..FitOptions::default()
    };
    assert!(p.fit(&bad, None).is_err());
}

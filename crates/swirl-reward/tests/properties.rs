//! Property tests of the MaxEnt passes and the quadratic reward.
mod common;

use common::{random_mdp, random_vec};
use proptest::prelude::*;
use swirl_reward::maxent::*;
use swirl_reward::{LocalReward, quadratic_reward};

fn setup(ns: usize, na: usize, succ: usize, seed: u64, scale: f64) -> (Dynamics, Vec<f64>) {
    let mdp = random_mdp(ns, na, succ, seed);
    let d = Dynamics::new(&mdp).unwrap();
    let r = random_vec(ns * na, -scale, scale, seed ^ 0xABCD);
    (d, r)
}

/// Finite-horizon hard-max value iteration with the same conventions.
fn hard_values(
    d: &Dynamics,
    mdp: &swirl_core::TabularMdp,
    r: &[f64],
    horizon: usize,
) -> Vec<Vec<f64>> {
    let (ns, na) = (d.n_states(), d.n_actions());
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut prev = vec![0.0; ns];
    for _ in 0..horizon {
        let cur: Vec<f64> = (0..ns)
            .map(|s| {
                (0..na)
                    .map(|a| {
                        r[s * na + a]
                            + mdp.transitions[s * na + a]
                                .iter()
                                .map(|&(n, p)| p * prev[n])
                                .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        out.push(cur.clone());
        prev = cur;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn visitation_sums_to_the_horizon(ns in 2usize..9, na in 1usize..5, succ in 1usize..4,
                                      horizon in 1usize..30, seed in any::<u64>(), scale in 0.0f64..20.0) {
        let (d, r) = setup(ns, na, succ, seed, scale);
        let pol = soft_backward(&d, &r, horizon);
        let start = random_vec(ns, 0.0, 1.0, seed ^ 1);
        let z: f64 = start.iter().sum();
        let start: Vec<f64> = start.iter().map(|v| v / z).collect();
        let v = visitation(&d, &pol, &start, horizon);
        let total: f64 = v.iter().sum();
        prop_assert!((total - horizon as f64).abs() < 1e-9 * horizon as f64, "total {}", total);
        for t in 0..horizon {
            let s: f64 = v[t * ns..(t + 1) * ns].iter().sum();
            prop_assert!((s - 1.0).abs() < 1e-9);
        }
        // The summed occupancy of several lengths sums to the weighted lengths.
        let starts = vec![
            StartMass { length: horizon, mass: start.iter().map(|p| p * 0.5).enumerate().collect() },
            StartMass { length: horizon.div_ceil(2), mass: vec![(0, 0.5)] },
        ];
        let occ = occupancy(&d, &pol, &starts, true);
        let want = 0.5 * horizon as f64 + 0.5 * horizon.div_ceil(2) as f64;
        prop_assert!((occ.states.iter().sum::<f64>() - want).abs() < 1e-9 * want);
        prop_assert!((occ.state_actions.iter().sum::<f64>() - want).abs() < 1e-9 * want);
        // The per-time visitation and the summed occupancy agree.
        let single = vec![StartMass { length: horizon, mass: start.iter().cloned().enumerate().collect() }];
        let occ = occupancy(&d, &pol, &single, false);
        for s in 0..ns {
            let sum: f64 = (0..horizon).map(|t| v[t * ns + s]).sum();
            prop_assert!((sum - occ.states[s]).abs() < 1e-9 * horizon as f64);
        }
    }

    #[test]
    fn soft_value_is_bounded_by_the_hard_value(ns in 2usize..8, na in 1usize..5, succ in 1usize..4,
                                               horizon in 1usize..25, seed in any::<u64>(), scale in 0.0f64..50.0) {
        let mdp = random_mdp(ns, na, succ, seed);
        let (d, r) = setup(ns, na, succ, seed, scale);
        let pol = soft_backward(&d, &r, horizon);
        let hard = hard_values(&d, &mdp, &r, horizon);
        for k in 1..=horizon {
            for s in 0..ns {
                let soft = pol.value(k, s);
                let h = hard[k - 1][s];
                let slack = 1e-9 * (1.0 + h.abs());
                prop_assert!(soft >= h - slack, "k {} s {}: soft {} < hard {}", k, s, soft, h);
                prop_assert!(soft <= h + k as f64 * (na as f64).ln() + slack,
                    "k {} s {}: soft {} > hard {} + k ln|A|", k, s, soft, h);
            }
        }
    }

    #[test]
    fn a_constant_reward_shift_changes_no_policy(ns in 2usize..8, na in 2usize..5, succ in 1usize..4,
                                                 horizon in 1usize..20, seed in any::<u64>(), c in -1e3f64..1e3) {
        let (d, r) = setup(ns, na, succ, seed, 5.0);
        let shifted: Vec<f64> = r.iter().map(|v| v + c).collect();
        let a = soft_backward(&d, &r, horizon);
        let b = soft_backward(&d, &shifted, horizon);
        for k in 1..=horizon {
            for s in 0..ns {
                for (x, y) in a.probs(k, s).iter().zip(b.probs(k, s)) {
                    prop_assert!((x - y).abs() < 1e-9, "π differs: {} vs {}", x, y);
                }
                let dv = b.value(k, s) - a.value(k, s) - c * k as f64;
                prop_assert!(dv.abs() < 1e-9 * (1.0 + (c * k as f64).abs()));
            }
        }
    }

    #[test]
    fn quadratic_reward_is_nonpositive_and_largest_at_its_target(
        d in 1usize..5, n in 6usize..40, seed in any::<u64>(), ridge in 1e-6f64..1.0,
        probe in proptest::collection::vec(-10.0f64..10.0, 4),
    ) {
        let states = random_vec(n * d, -3.0, 3.0, seed);
        let mean = random_vec(d, -2.0, 2.0, seed ^ 7);
        let r = quadratic_reward(&states, d, &mean, ridge).unwrap();
        let at_mean = r.eval(&mean);
        prop_assert_eq!(at_mean, 0.0);
        let x = &probe[..d];
        let v = r.eval(x);
        prop_assert!(v <= 0.0 && v.is_finite());
        prop_assert!(v <= at_mean);
        // Order invariance: reversing and rotating the states gives the same reward.
        let rows: Vec<&[f64]> = states.chunks_exact(d).collect();
        let mut perm: Vec<f64> = rows.iter().rev().flat_map(|r| r.iter().copied()).collect();
        perm.rotate_left(d * (seed as usize % n));
        let r2 = quadratic_reward(&perm, d, &mean, ridge).unwrap();
        let v2 = r2.eval(x);
        prop_assert!((v - v2).abs() <= 1e-9 * (1.0 + v.abs()), "{} vs {}", v, v2);
        if let (LocalReward::Quadratic { precision: p1, .. }, LocalReward::Quadratic { precision: p2, .. }) = (&r, &r2) {
            for (a, b) in p1.iter().flatten().zip(p2.iter().flatten()) {
                prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()));
            }
        }
    }
}

fn learned_rewards() -> impl Strategy<Value = swirl_reward::LearnedRewards> {
    (1usize..4, 1usize..4).prop_flat_map(|(dim, k)| {
        prop::collection::vec(
            (
                prop::collection::vec(-1e3f64..1e3, dim),
                prop::collection::vec(1e-3f64..1e2, dim),
            ),
            k,
        )
        .prop_map(move |segs| {
            let segments = segs
                .into_iter()
                .map(|(mean, var)| {
                    let mut cov = vec![0.0; dim * dim];
                    let mut precision = vec![vec![0.0; dim]; dim];
                    for i in 0..dim {
                        cov[i * dim + i] = var[i];
                        precision[i][i] = 1.0 / var[i];
                    }
                    swirl_reward::SegmentReward {
                        region: swirl_core::EllipsoidRegion::new(
                            mean.clone(),
                            cov,
                            [0.0, 10.0],
                            Some(0.9),
                        )
                        .unwrap(),
                        scale: (var[0] > 1.0).then_some(swirl_reward::RewardScale {
                            mean: -mean[0],
                            sd: var[0],
                        }),
                        reward: LocalReward::Quadratic { mean, precision },
                        fit: None,
                        quality: None,
                    }
                })
                .collect();
            swirl_reward::LearnedRewards::new(
                "quadratic",
                (0..dim).map(|i| format!("x{i}")).collect(),
                segments,
            )
            .unwrap()
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Learned rewards written to a JSON or RON file read back equal.
    #[test]
    fn reward_files_round_trip(r in learned_rewards()) {
        let dir = std::env::temp_dir().join(format!("swirl-reward-rt-{}", std::process::id()));
        for ext in ["json", "ron"] {
            let path = dir.join(format!("rewards.{ext}"));
            r.write(&path, None).unwrap();
            let back = swirl_reward::LearnedRewards::read(&path).unwrap();
            prop_assert_eq!(&back, &r, "{}", ext);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

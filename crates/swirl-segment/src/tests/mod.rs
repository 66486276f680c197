//! Unit tests of the pipeline's helpers, by stage.
mod dwell;
mod laws;
mod merge;
mod timing;

use proptest::prelude::*;

/// Cost of a set of picks, or `None` when their times do not increase.
fn picks_cost(
    cands: &[Vec<(usize, usize, f64)>],
    picks: &[Option<usize>],
    miss: f64,
) -> Option<f64> {
    let mut last: Option<usize> = None;
    let mut cost = 0.0;
    for (cand, p) in cands.iter().zip(picks) {
        match p {
            None => cost += miss,
            Some(id) => {
                let &(_, t, c) = cand.iter().find(|x| x.0 == *id)?;
                if last.is_some_and(|l| t <= l) {
                    return None;
                }
                last = Some(t);
                cost += c;
            }
        }
    }
    Some(cost)
}

/// Least cost over every assignment, by enumeration.
fn brute_force(cands: &[Vec<(usize, usize, f64)>], miss: f64) -> f64 {
    fn go(cands: &[Vec<(usize, usize, f64)>], j: usize, last: Option<usize>, miss: f64) -> f64 {
        if j == cands.len() {
            return 0.0;
        }
        let mut best = miss + go(cands, j + 1, last, miss);
        for &(_, t, c) in &cands[j] {
            if last.is_none_or(|l| t > l) {
                best = best.min(c + go(cands, j + 1, Some(t), miss));
            }
        }
        best
    }
    go(cands, 0, None, miss)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// The ordered picks have increasing times and the least total cost
    /// (against enumeration; tolerance 1e-9 absolute on sums of at most
    /// 20 terms below 10).
    #[test]
    fn ordered_picks_are_increasing_and_optimal(
        raw in prop::collection::vec(prop::collection::vec((0usize..30, 0.0f64..5.0), 0..4), 1..6),
        miss in 0.1f64..6.0,
    ) {
        let mut id = 0;
        let cands: Vec<Vec<(usize, usize, f64)>> = raw
            .iter()
            .map(|v| {
                let mut c: Vec<(usize, usize, f64)> = v
                    .iter()
                    .map(|&(t, c)| {
                        id += 1;
                        (id, t, c)
                    })
                    .collect();
                c.sort_by_key(|x| x.1);
                c
            })
            .collect();
        let picks = ordered_picks(&cands, miss);
        prop_assert_eq!(picks.len(), cands.len());
        let cost = picks_cost(&cands, &picks, miss);
        prop_assert!(cost.is_some(), "picks out of order: {:?}", picks);
        let best = brute_force(&cands, miss);
        prop_assert!((cost.unwrap() - best).abs() < 1e-9, "{} against {}", cost.unwrap(), best);
    }
}

#[allow(unused_imports)]
pub(crate) use crate::{
    cluster::*, columns::*, dwell::still::*, dwell::*, ensemble::*, geometry::*, input::*,
    labels::*, laws::*, merge::union::*, merge::*, noise::*, params::*, pipeline::*,
    regions::representatives::*, regions::*, timing::pause::*, timing::ramp::*, timing::two_law::*,
    timing::*, transitions::*, windows::*,
};

/// Brute force over every sequence of region counts: whenever the first
/// `n/2 + 1` runs decide the vote, every way the remaining runs could
/// come out keeps the same count and the same first run finding it.
#[test]
fn an_ensemble_decided_early_votes_as_the_whole_ensemble() {
    for n in [2usize, 3, 4, 5] {
        let first = n / 2 + 1;
        let all = 4usize.pow(n as u32);
        let mut decided = 0;
        for code in 0..all {
            let counts: Vec<usize> = (0..n)
                .map(|i| 1 + (code / 4usize.pow(i as u32)) % 4)
                .collect();
            let prefix = &counts[..first];
            if !ensemble_decided(prefix, n) {
                continue;
            }
            decided += 1;
            let (early, full) = (ensemble_vote(prefix), ensemble_vote(&counts));
            assert_eq!(early, full, "{counts:?}");
            let pos = |c: &[usize], k| c.iter().position(|&x| x == k);
            assert_eq!(pos(prefix, early), pos(&counts, full), "{counts:?}");
        }
        // Runs that all agree decide it: 4 counts for the first runs.
        assert!(
            decided >= 4 * 4usize.pow((n - first) as u32),
            "n {n}: {decided}"
        );
    }
    assert!(ensemble_decided(&[3, 3], 3));
    assert!(!ensemble_decided(&[3, 4], 3));
    assert!(ensemble_decided(&[3, 4, 3], 3));
    assert!(!ensemble_decided(&[2, 2, 3], 5));
    assert!(ensemble_decided(&[2, 2, 2], 5));
}

pub(crate) fn approach_then_hold(approach: usize, hold: usize, k: f64, eps: f64) -> Vec<f64> {
    let mut z = Vec::new();
    let mut x = [0.0f64, 0.0];
    for _ in 0..approach {
        z.extend_from_slice(&x);
        x[0] += k * (1.0 - x[0]);
        x[1] += k * (1.0 - x[1]);
    }
    let mut rng = swirl_core::seed::rng(7);
    for _ in 0..hold {
        let a: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
        let b: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
        z.extend_from_slice(&[1.0 + eps * a, 1.0 + eps * b]);
    }
    z
}

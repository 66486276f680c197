//! The thirty-eighth round's seed ensemble (`seed_ensemble: 3`, not on
//! lattice states) on development cases of the minimum-jerk suite where
//! one run at the default seed gets the number of regions wrong
//! (`d020`: one region too few; `d024`: one too many), and its contract:
//! the result is one of its runs, the one the vote chose, reported in
//! `diagnostics.seed_ensemble`.
mod common;

use swirl_core::{Demonstration, as_dyn};
use swirl_segment::synthetic::{
    DEVELOPMENT_SUITE_SEED, MINJERK_SUITE_SEED, generate, minjerk_suite,
};
use swirl_segment::{SegmentParams, TscSegmenter};

/// The seed of the ensemble's run `r` (`r ≥ 1`) for the user's `seed`.
fn member_seed(seed: u64, r: u64) -> u64 {
    swirl_core::seed::derive(seed, 7_000 + r)
}

#[test]
fn the_ensemble_keeps_the_number_of_regions_most_runs_find() {
    let suite = minjerk_suite(80, MINJERK_SUITE_SEED);
    for (index, single_k) in [(20usize, 4usize), (24, 5)] {
        let case = &suite[index];
        assert!(!case.held_out);
        let truth = case.spec.subgoals;
        let (one, _) = common::segment_case(case, SegmentParams::default());
        assert_eq!(one.len(), single_k, "one run of d{index:03}");
        assert_ne!(one.len(), truth);

        let g = generate(&case.spec).unwrap();
        let demos = as_dyn(&g.demos);
        let params = SegmentParams::default();
        assert_eq!(
            (params.seed_ensemble, params.seed_ensemble_lattice),
            (3, false)
        );
        let s = TscSegmenter::new(params.clone())
            .unwrap()
            .run(&demos)
            .unwrap();
        s.check_against(&demos).unwrap();
        assert_eq!(s.len(), truth, "the ensemble on d{index:03}");

        // The vote: the counts of the three runs, the chosen one a majority.
        let e = &s.diagnostics["seed_ensemble"];
        let counts: Vec<usize> = e["region_counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let chosen = e["chosen"].as_u64().unwrap() as usize;
        assert_eq!(counts.len(), 3);
        assert_eq!(counts[0], single_k);
        assert_eq!(counts[chosen], s.len());
        assert!(counts.iter().filter(|&&c| c == s.len()).count() >= 2);
        assert_eq!(counts.iter().position(|&c| c == s.len()), Some(chosen));

        // The result is that run, bit for bit, but for the diagnostics the
        // ensemble adds (its own `params` and the vote).
        let member = TscSegmenter::new(SegmentParams {
            seed: member_seed(params.seed, chosen as u64),
            seed_ensemble: 1,
            ..params.clone()
        })
        .unwrap()
        .run(&demos)
        .unwrap();
        assert_eq!(member.transitions, s.transitions);
        assert_eq!(member.regions, s.regions);
        let strip = |v: &serde_json::Value| {
            let mut v = v.clone();
            let o = v.as_object_mut().unwrap();
            o.remove("params");
            o.remove("seed_ensemble");
            v
        };
        assert_eq!(strip(&member.diagnostics), strip(&s.diagnostics));
        assert_eq!(
            s.diagnostics["params"]["seed_ensemble"].as_u64(),
            Some(3),
            "the ensemble's own parameters are reported"
        );
    }
}

/// On lattice states (grid cells) the ensemble is left out: the result is
/// the one run at the user's seed, with no vote in its diagnostics.
#[test]
fn lattice_states_get_one_run() {
    let rows: Vec<f64> = [
        (0, 0),
        (0, 1),
        (0, 2),
        (0, 3),
        (1, 3),
        (2, 3),
        (3, 3),
        (3, 2),
        (3, 1),
        (3, 0),
    ]
    .iter()
    .flat_map(|&(r, c)| [r as f64, c as f64])
    .collect();
    let demos: Vec<swirl_core::Trajectory> = (0..3)
        .map(|i| {
            let mut v = rows.clone();
            // A demonstration that lingers one step at a corner.
            v.splice(6 + 2 * i..6 + 2 * i, [v[6 + 2 * i], v[7 + 2 * i]]);
            swirl_core::Trajectory::from_rows(2, v, None).unwrap()
        })
        .collect();
    let demos = as_dyn(&demos);
    assert!(demos.iter().all(|d| d.len() == 11));
    let params = SegmentParams::default();
    let s = TscSegmenter::new(params.clone())
        .unwrap()
        .run(&demos)
        .unwrap();
    let one = TscSegmenter::new(common::single(params))
        .unwrap()
        .run(&demos)
        .unwrap();
    assert!(s.diagnostics.get("seed_ensemble").is_none());
    assert_eq!(s.transitions, one.transitions);
    assert_eq!(s.regions, one.regions);
}

/// When the first two runs agree on the number of regions the third is not
/// made (it could change neither the count nor the run returned): the vote
/// lists two counts, and the result is the run at the user's seed.
#[test]
fn two_agreeing_runs_decide_the_vote() {
    let suite = swirl_segment::synthetic::development_suite(120, DEVELOPMENT_SUITE_SEED);
    let case = &suite[0];
    assert!(!case.held_out);
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let params = SegmentParams::default();
    let s = TscSegmenter::new(params.clone())
        .unwrap()
        .run(&demos)
        .unwrap();
    let e = &s.diagnostics["seed_ensemble"];
    let counts: Vec<u64> = e["region_counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(counts.len(), 2, "{counts:?}");
    assert_eq!(counts[0], counts[1]);
    assert_eq!(e["chosen"].as_u64(), Some(0));
    let one = TscSegmenter::new(common::single(params))
        .unwrap()
        .run(&demos)
        .unwrap();
    assert_eq!(s.transitions, one.transitions);
    assert_eq!(s.regions, one.regions);
    assert_eq!(s.len() as u64, counts[0]);
}

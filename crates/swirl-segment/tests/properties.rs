//! Property tests of Phase I invariants on seeded synthetic demonstrations.
use proptest::prelude::*;
use swirl_core::{Demonstration, Trajectory, TransitionRegion, as_dyn};
use swirl_segment::synthetic::{Dynamics, SyntheticSpec, generate};
use swirl_segment::{SegmentParams, TscSegmenter};

/// A seeded case; `family` 0 is linear feedback, 1 arcs, 2 minimum-jerk
/// reaches.
fn case(seed: u64, demos: usize, subgoals: usize, family: usize, extra: bool) -> Vec<Trajectory> {
    generate(&SyntheticSpec {
        demos,
        subgoals,
        dynamics: [Dynamics::Linear, Dynamics::Arc, Dynamics::MinJerk][family % 3],
        noise_columns: extra as usize,
        constant_columns: extra as usize,
        time_warp: 0.3,
        seed,
        ..Default::default()
    })
    .unwrap()
    .demos
}

fn seg(seed: u64) -> TscSegmenter {
    TscSegmenter::new(SegmentParams {
        seed,
        ..Default::default()
    })
    .unwrap()
}

const REGION_TOL: f64 = 1e-9;

/// `d` with its first state repeated `before` times in front and its last
/// state repeated `after` times at the end (holding still).
fn with_dwell(d: &Trajectory, before: usize, after: usize) -> Trajectory {
    let mut data = Vec::new();
    for _ in 0..before {
        data.extend_from_slice(d.state(0));
    }
    for t in 0..d.len() {
        data.extend_from_slice(d.state(t));
    }
    for _ in 0..after {
        data.extend_from_slice(d.state(d.len() - 1));
    }
    Trajectory::new(d.column_names().to_vec(), data, None)
        .unwrap()
        .with_source(d.source().to_string())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn same_seed_same_output(seed in 0u64..1000, n in 2usize..6, k in 2usize..4, family in 0usize..3, extra in any::<bool>()) {
        let demos = case(seed, n, k, family, extra);
        let a = seg(seed).run(&as_dyn(&demos)).unwrap();
        let b = seg(seed).run(&as_dyn(&demos)).unwrap();
        prop_assert_eq!(a, b);
    }

    #[test]
    fn transitions_inside_ordered_and_regions_ordered(seed in 0u64..1000, n in 1usize..6, k in 1usize..5, family in 0usize..3, extra in any::<bool>()) {
        let demos = case(seed, n, k, family, extra);
        let s = seg(seed).run(&as_dyn(&demos)).unwrap();
        s.check_against(&as_dyn(&demos)).unwrap();
        prop_assert!(!s.regions.is_empty());
        for (tr, d) in s.transitions.iter().zip(&demos) {
            prop_assert_eq!(tr.len(), s.regions.len());
            prop_assert!(tr.iter().all(|&t| t < d.len()));
            prop_assert!(tr.windows(2).all(|w| w[0] <= w[1]));
        }
        // Regions are ordered by (median) time: their intervals' midpoints
        // relative to the demonstrations never go backwards by much, and the
        // per-demonstration times are ordered (checked above).
        for w in s.regions.windows(2) {
            let (a, b) = (w[0].time(), w[1].time());
            prop_assert!(a[0] <= b[1], "region intervals out of order: {:?} then {:?}", a, b);
        }
    }

    /// The time between two laws (`two_law_time`, on by default) moves
    /// intermediate times only: the regions and every demonstration's last
    /// time are those without it, and the times stay ordered and inside.
    /// With a margin (`two_law_margin`) the first intermediate time is
    /// either the one without the two-law time or the one the split
    /// without a margin gives: the margin only keeps or lets a move go.
    #[test]
    fn the_two_law_time_moves_only_intermediate_times(seed in 0u64..1000, n in 2usize..6, k in 2usize..5, family in 0usize..3, extra in any::<bool>(), m in 1usize..20, still in any::<bool>(), margin in proptest::option::of(0.5f64..0.999)) {
        let demos = case(seed, n, k, family, extra);
        let base = TscSegmenter::new(SegmentParams {
            seed,
            two_law_time: None,
            ..Default::default()
        })
        .unwrap()
        .run(&as_dyn(&demos))
        .unwrap();
        let run = |margin: Option<f64>| {
            TscSegmenter::new(SegmentParams {
                seed,
                two_law_time: Some(m),
                two_law_quiet: false,
                two_law_guard: true,
                two_law_still: still,
                two_law_margin: margin,
                ..Default::default()
            })
            .unwrap()
            .run(&as_dyn(&demos))
            .unwrap()
        };
        let two = run(margin);
        two.check_against(&as_dyn(&demos)).unwrap();
        prop_assert_eq!(&base.regions, &two.regions);
        for ((a, b), d) in base.transitions.iter().zip(&two.transitions).zip(&demos) {
            prop_assert_eq!(a.len(), b.len());
            prop_assert_eq!(a.last(), b.last());
            prop_assert!(b.iter().all(|&t| t < d.len()));
            prop_assert!(b.windows(2).all(|w| w[0] <= w[1]), "{:?}", b);
        }
        if margin.is_some() {
            let free = run(None);
            for ((a, b), f) in base.transitions.iter().zip(&two.transitions).zip(&free.transitions) {
                if a.len() >= 2 {
                    prop_assert!(b[0] == a[0] || b[0] == f[0], "{} not {} or {}", b[0], a[0], f[0]);
                }
            }
        }
    }

    #[test]
    fn permuting_demos_permutes_transitions(seed in 0u64..1000, n in 2usize..6, k in 2usize..4, family in 0usize..3, rot in 1usize..5) {
        let demos = case(seed, n, k, family, false);
        let a = seg(seed).run(&as_dyn(&demos)).unwrap();
        let r = rot % n;
        let mut perm: Vec<usize> = (0..n).collect();
        perm.rotate_left(r);
        perm.swap(0, n - 1);
        let shuffled: Vec<Trajectory> = perm.iter().map(|&i| demos[i].clone()).collect();
        let b = seg(seed).run(&as_dyn(&shuffled)).unwrap();
        prop_assert_eq!(&a.regions, &b.regions);
        for (j, &i) in perm.iter().enumerate() {
            prop_assert_eq!(&b.transitions[j], &a.transitions[i]);
        }
    }

    #[test]
    fn scaling_a_feature_changes_nothing_but_its_units(seed in 0u64..1000, n in 2usize..6, k in 2usize..4, col in 0usize..3, exp in -6i32..7) {
        let demos = case(seed, n, k, 0, true);
        let factor = 2f64.powi(exp);
        let p = demos[0].dim();
        let col = col % p;
        let scaled: Vec<Trajectory> = demos
            .iter()
            .map(|d| {
                let data: Vec<f64> = d
                    .data()
                    .iter()
                    .enumerate()
                    .map(|(i, v)| if i % p == col { v * factor } else { *v })
                    .collect();
                Trajectory::new(d.column_names().to_vec(), data, None).unwrap()
            })
            .collect();
        let a = seg(seed).run(&as_dyn(&demos)).unwrap();
        let b = seg(seed).run(&as_dyn(&scaled)).unwrap();
        prop_assert_eq!(&a.transitions, &b.transitions);
        prop_assert_eq!(a.regions.len(), b.regions.len());
        for (ra, rb) in a.regions.iter().zip(&b.regions) {
            for j in 0..p {
                let f = if j == col { factor } else { 1.0 };
                let (ma, mb) = (ra.center()[j], rb.center()[j]);
                prop_assert!((ma * f - mb).abs() <= REGION_TOL * (1.0 + mb.abs()), "mean {} {} {}", j, ma, mb);
            }
            prop_assert_eq!(ra.time(), rb.time());
        }
    }
}

#[test]
fn single_demo_and_very_different_lengths_work() {
    let one = case(3, 1, 3, 0, false);
    let s = seg(0).run(&as_dyn(&one)).unwrap();
    assert_eq!(s.len(), 3, "{:?}", s.transitions);
    let demos = generate(&SyntheticSpec {
        demos: 3,
        subgoals: 3,
        speeds: Some(vec![0.4, 1.0, 2.5]),
        seed: 9,
        ..Default::default()
    })
    .unwrap();
    let lens: Vec<usize> = demos.demos.iter().map(|d| d.len()).collect();
    assert!(
        lens.iter().max().unwrap() > &(3 * lens.iter().min().unwrap()),
        "{lens:?}"
    );
    let s = seg(0).run(&as_dyn(&demos.demos)).unwrap();
    s.check_against(&as_dyn(&demos.demos)).unwrap();
    // Every true sub-goal is found (a speed ratio of 6 may add a region:
    // see docs/SEGMENTATION.md, "Limits").
    let sc = swirl_segment::score::score(&s.transitions, &demos.switches, &lens);
    assert!(s.len() >= 3, "{:?}", s.transitions);
    assert!(sc.recall >= 0.75, "{sc:?}");
}

#[test]
fn constant_columns_are_left_out_with_a_warning() {
    let demos = case(5, 4, 3, 0, true);
    let s = seg(0).run(&as_dyn(&demos)).unwrap();
    let w = s.diagnostics["warnings"].as_array().unwrap();
    assert!(
        w.iter()
            .any(|m| m.as_str().unwrap().contains("`c0` is constant")),
        "{w:?}"
    );
    assert_eq!(s.regions[0].dim(), demos[0].dim());
}

#[test]
fn window_longer_than_a_demo_is_an_error_naming_it() {
    let d = Trajectory::from_rows(1, vec![0.0, 1.0, 2.0], None)
        .unwrap()
        .with_source("short.csv");
    let e = TscSegmenter::new(SegmentParams {
        window: 5,
        ..Default::default()
    })
    .unwrap()
    .run(&as_dyn(&[d]))
    .unwrap_err();
    let msg = swirl_core::Error::from(e).to_string();
    assert!(
        msg.starts_with("short.csv: ") && msg.contains("window"),
        "{msg}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The contract: a demonstration's time for a region is its arrival, so
    /// holding still for 0–30 steps at the end of every demonstration
    /// changes no time, and holding still at the start shifts every time of
    /// that demonstration by exactly the added steps.
    #[test]
    fn dwell_at_the_ends_does_not_move_times(
        seed in 0u64..1000,
        n in 2usize..6,
        k in 2usize..5,
        family in 0usize..3,
        extra in any::<bool>(),
        dwell in proptest::collection::vec((0usize..=30, 0usize..=30), 6),
    ) {
        let demos = case(seed, n, k, family, extra);
        let base = seg(seed).run(&as_dyn(&demos)).unwrap();
        let at_end: Vec<Trajectory> = demos
            .iter()
            .zip(&dwell)
            .map(|(d, &(_, e))| with_dwell(d, 0, e))
            .collect();
        let s = seg(seed).run(&as_dyn(&at_end)).unwrap();
        s.check_against(&as_dyn(&at_end)).unwrap();
        prop_assert_eq!(&s.transitions, &base.transitions);
        let both: Vec<Trajectory> = demos
            .iter()
            .zip(&dwell)
            .map(|(d, &(b, e))| with_dwell(d, b, e))
            .collect();
        let s = seg(seed).run(&as_dyn(&both)).unwrap();
        s.check_against(&as_dyn(&both)).unwrap();
        prop_assert_eq!(s.len(), base.len());
        for ((got, want), &(b, _)) in s.transitions.iter().zip(&base.transitions).zip(&dwell) {
            let shifted: Vec<usize> = want.iter().map(|t| t + b).collect();
            prop_assert_eq!(got, &shifted);
        }
    }
}

//! The ninth round's noise-gated smoothing on a development case of the
//! noisy suite it was chosen on (`d050` of `noisy_suite`: five
//! demonstrations, four sub-goals, two position columns, noise 0.047 per
//! step), with the smoothing on (the default) and off.
mod common;

use swirl_core::{Demonstration, as_dyn};
use swirl_segment::synthetic::{NOISY_SUITE_SEED, generate, noisy_suite};
use swirl_segment::{SegmentParams, TscSegmenter, score};

fn run(params: SegmentParams) -> (usize, f64, bool) {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[50];
    assert!(case.spec.noise > 0.04);
    let (s, f1) = common::segment_case(case, params);
    (s.len(), f1, s.diagnostics.get("denoised").is_some())
}

#[test]
fn noisy_demonstrations_are_smoothed_and_keep_their_sub_goals() {
    let (k, f1, denoised) = run(SegmentParams::default());
    assert!(denoised);
    assert_eq!(k, 4);
    assert!(f1 > 0.85, "F1 {f1}");
    // Without the smoothing, and without the per-demonstration union test
    // that now applies from the noise ratio 0.7 without it (thirty-ninth
    // round), as when the smoothing was chosen.
    let (k_off, f1_off, denoised) = run(SegmentParams {
        denoise_ratio: None,
        merge_union_each_ratio: None,
        ..SegmentParams::default()
    });
    assert!(!denoised);
    assert!(k_off < 4, "{k_off} regions");
    assert!(f1_off < f1);
}

/// The noisy suite's `d058` (ten demonstrations, two sub-goals, noise 0.029,
/// an end dwell): with the noise-scaled spread bound (`denoise_dwell`, the
/// default) the end dwell is left out and the last times are arrivals;
/// with the fixed bound every demonstration is kept whole and the last
/// time is its last row.
#[test]
fn a_noisy_end_dwell_is_left_out() {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[58];
    assert!(!case.held_out);
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let kept_whole = |params: SegmentParams| -> (usize, f64) {
        let s = TscSegmenter::new(common::single(params))
            .unwrap()
            .run(&demos)
            .unwrap();
        let whole = s.diagnostics["kept_steps"]
            .as_array()
            .unwrap()
            .iter()
            .zip(&lens)
            .filter(|(k, len)| k[1].as_u64() == Some(**len as u64 - 1))
            .count();
        (whole, score::score(&s.transitions, &g.switches, &lens).f1)
    };
    let (whole, f1) = kept_whole(SegmentParams::default());
    let (whole_off, f1_off) = kept_whole(SegmentParams {
        denoise_dwell: None,
        ..SegmentParams::default()
    });
    assert_eq!(
        whole_off,
        lens.len(),
        "the fixed bound keeps every demonstration whole"
    );
    assert!(
        whole < lens.len() / 2,
        "{whole} of {} kept whole",
        lens.len()
    );
    assert!(f1 > f1_off + 0.2, "F1 {f1} against {f1_off}");
}

/// The eleventh round's per-demonstration union test on the noisy suite's
/// `d032` (twenty demonstrations along S-curve arcs, three sub-goals, noise
/// 0.036): with it (the default) the three regions are found at their
/// times; without it two arcs merge into one region.
#[test]
fn noisy_s_curves_keep_their_sub_goals_with_the_union_test_per_demonstration() {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[32];
    assert!(!case.held_out);
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let run = |params: SegmentParams| -> (usize, f64) {
        let s = TscSegmenter::new(common::single(params))
            .unwrap()
            .run(&demos)
            .unwrap();
        s.check_against(&demos).unwrap();
        assert!(s.diagnostics.get("denoised").is_some());
        (s.len(), score::score(&s.transitions, &g.switches, &lens).f1)
    };
    let (k, f1) = run(SegmentParams::default());
    assert_eq!(k, 3);
    assert!(f1 > 0.95, "F1 {f1}");
    let (k_off, f1_off) = run(SegmentParams {
        merge_union_each: None,
        ..SegmentParams::default()
    });
    assert!(k_off < 3, "{k_off} regions");
    assert!(f1_off < f1);
}

/// The eighteenth round's smoothed end arrival on the last time alone
/// (`end_arrival_smooth_time_only`, off by default) on the noisy suite's
/// `d008`: the regions and every time but the last are the default's, and
/// the last times move where a slow approach hides in the noise (its
/// demonstration 1 ends its kept span at 150 for the truth 217).
#[test]
fn the_smoothed_end_arrival_moves_the_last_times_only() {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[8];
    assert!(!case.held_out);
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let seg = |p: SegmentParams| {
        TscSegmenter::new(common::single(p))
            .unwrap()
            .run(&demos)
            .unwrap()
    };
    let base = seg(SegmentParams::default());
    let moved = seg(SegmentParams {
        end_arrival_smooth: Some(5),
        end_arrival_smooth_time_only: true,
        ..SegmentParams::default()
    });
    moved.check_against(&demos).unwrap();
    assert_eq!(moved.regions, base.regions);
    let k = base.len();
    assert_eq!(moved.len(), k);
    let mut changed = 0;
    for (a, b) in base.transitions.iter().zip(&moved.transitions) {
        assert_eq!(a[..k - 1], b[..k - 1]);
        assert!(b[k - 1] >= b[k - 2]);
        changed += usize::from(a[k - 1] != b[k - 1]);
    }
    assert!(changed > 0);
    // Demonstration 1's last time moves towards its truth.
    assert!(moved.transitions[1][k - 1] > base.transitions[1][k - 1]);
    assert!(moved.transitions[1][k - 1] <= g.switches[1][k - 1]);
}

/// The twenty-fourth round's `denoise_min_segment` on the noisy suite's
/// `d012` (eight demonstrations, five sub-goals on S-curve arcs, noise
/// 0.037), a development case it was chosen on: with short window-cluster
/// runs absorbed at high noise (the default, 5) the five sub-goals are
/// found and every time matches; without it a run of a few windows adds a
/// region. At low noise the setting changes nothing (the first suite's
/// `d000`, bit for bit).
#[test]
fn short_runs_are_absorbed_at_high_noise_only() {
    let segment = common::segment_case;
    let off = SegmentParams {
        denoise_min_segment: None,
        ..SegmentParams::default()
    };
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[12];
    assert_eq!(case.spec.subgoals, 5);
    let (on, f1_on) = segment(case, SegmentParams::default());
    assert!(on.diagnostics.get("denoised").is_some());
    assert_eq!(on.len(), 5);
    assert!(f1_on > 0.99, "F1 {f1_on}");
    let (without, f1_off) = segment(case, off.clone());
    assert_ne!(without.len(), 5);
    assert!(f1_off < f1_on);

    let low = &swirl_segment::synthetic::development_suite(
        120,
        swirl_segment::synthetic::DEVELOPMENT_SUITE_SEED,
    )[0];
    let (a, _) = segment(low, SegmentParams::default());
    let (b, _) = segment(low, off);
    assert!(a.diagnostics.get("denoised").is_none());
    assert_eq!(a.transitions, b.transitions);
    assert_eq!(a.regions, b.regions);
}

/// The thirty-ninth round's `merge_union_each_ratio` on the noisy suite's
/// `d042` (fifteen demonstrations, two sub-goals, noise 0.051, a noise
/// ratio between 0.7 and the smoothing's gate): the smoothing stays off,
/// and only with the per-demonstration union test applied from the noise
/// ratio 0.7 (the default) are the two sub-goals kept apart.
#[test]
fn the_union_test_per_demonstration_applies_below_the_smoothing_gate() {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[42];
    assert_eq!(case.spec.subgoals, 2);
    let (on, f1_on) = common::segment_case(case, SegmentParams::default());
    assert!(on.diagnostics.get("denoised").is_none());
    assert_eq!(on.len(), 2);
    let (off, f1_off) = common::segment_case(
        case,
        SegmentParams {
            merge_union_each_ratio: None,
            ..SegmentParams::default()
        },
    );
    assert_eq!(off.len(), 1);
    assert!(f1_on > f1_off, "F1 {f1_on} against {f1_off}");
}

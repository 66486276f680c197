//! The twentieth round's absolute drift bound of a still end
//! (`dwell_max_drift`), on the development cases it was read from: the
//! second draw's `d068` (fifteen demonstrations, noise 0.002, dwell at both
//! ends) and the minimum-jerk suite's `d000` (noise 0.005, dwell at both
//! ends). At so low a noise a hold's own settling towards the sub-goal is
//! larger than the noise, and the scale-free drift test alone takes it for
//! motion: the last times are then the last rows (`d068`) or late (`d000`).
use swirl_core::{Demonstration, as_dyn};
use swirl_segment::synthetic::{
    MINJERK_SUITE_SEED, SECOND_SUITE_SEED, SuiteCase, development_suite, generate, minjerk_suite,
};
use swirl_segment::{SegmentParams, TscSegmenter, score};

/// Per demonstration: the reported last time, the true one and the last row.
fn last_times(case: &SuiteCase, params: SegmentParams) -> (f64, Vec<(usize, usize, usize)>) {
    assert!(!case.held_out);
    assert!(case.spec.hold > 0, "the case dwells at the end");
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let s = TscSegmenter::new(params).unwrap().run(&demos).unwrap();
    s.check_against(&demos).unwrap();
    assert_eq!(s.len(), case.spec.subgoals);
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let f1 = score::score(&s.transitions, &g.switches, &lens).f1;
    let last = s
        .transitions
        .iter()
        .zip(&g.switches)
        .zip(&lens)
        .map(|((found, truth), &n)| (*found.last().unwrap(), *truth.last().unwrap(), n - 1))
        .collect();
    (f1, last)
}

fn drift_off() -> SegmentParams {
    SegmentParams {
        dwell_max_drift: None,
        ..SegmentParams::default()
    }
}

#[test]
fn a_settling_hold_at_a_tiny_noise_is_a_dwell() {
    let suite = development_suite(120, SECOND_SUITE_SEED);
    let case = &suite[68];
    let (f1, last) = last_times(case, SegmentParams::default());
    assert!(f1 > 0.99, "F1 {f1}");
    for (i, &(found, truth, end)) in last.iter().enumerate() {
        let tol = score::tolerance(end + 1);
        assert!(
            found.abs_diff(truth) <= tol,
            "demo {i}: {found} for {truth}"
        );
        assert!(found < end, "demo {i}: the last row");
    }
    // Without the bound, every last time is the last row.
    let (f1_off, last_off) = last_times(case, drift_off());
    assert!(f1_off < 0.51, "F1 {f1_off} without the bound");
    assert!(last_off.iter().all(|&(found, _, end)| found == end));
}

#[test]
fn a_settling_hold_after_minimum_jerk_reaches_is_a_dwell() {
    let suite = minjerk_suite(80, MINJERK_SUITE_SEED);
    let case = &suite[0];
    let (_, last) = last_times(case, SegmentParams::default());
    let (_, last_off) = last_times(case, drift_off());
    // The bound's effect on F1 alone: the two-law time (forty-ninth
    // round), which moves this case's intermediate times, off in both runs.
    let no_two_law = SegmentParams {
        two_law_time: None,
        ..SegmentParams::default()
    };
    let (f1, _) = last_times(case, no_two_law.clone());
    let (f1_off, _) = last_times(
        case,
        SegmentParams {
            dwell_max_drift: None,
            ..no_two_law
        },
    );
    assert!(
        f1 > f1_off + 0.1,
        "F1 {f1} against {f1_off} without the bound"
    );
    assert!(
        last_off
            .iter()
            .any(|&(found, truth, end)| found.abs_diff(truth) > score::tolerance(end + 1)),
        "a last time misses without the bound"
    );
    for (i, &(found, truth, end)) in last.iter().enumerate() {
        assert!(
            found.abs_diff(truth) <= score::tolerance(end + 1),
            "demo {i}: {found} for {truth}"
        );
    }
}

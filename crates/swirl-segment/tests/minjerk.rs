//! The twelfth round's smooth-pass merge on development cases it was
//! chosen on: a case of the minimum-jerk suite (`d070`: twelve
//! demonstrations of two rest-to-rest reaches, noise 0.003) and the first
//! suite's `d078` (a speed change inside an arc), with the test on (the
//! default) and off; and the sixteenth round's pause test after a start
//! from rest on the minimum-jerk cases `d022` and `d054`.
mod common;

use swirl_segment::SegmentParams;
use swirl_segment::synthetic::{
    DEVELOPMENT_SUITE_SEED, Dynamics, MINJERK_SUITE_SEED, SuiteCase, development_suite,
    minjerk_suite,
};

fn run(case: &SuiteCase, params: SegmentParams) -> (usize, f64) {
    let (s, f1) = common::segment_case(case, params);
    (s.len(), f1)
}

fn off() -> SegmentParams {
    SegmentParams {
        merge_smooth_pass: None,
        ..SegmentParams::default()
    }
}

#[test]
fn a_reach_that_speeds_up_and_slows_down_is_one_segment() {
    let suite = minjerk_suite(80, MINJERK_SUITE_SEED);
    let case = &suite[70];
    assert_eq!(case.spec.dynamics, Dynamics::MinJerk);
    assert_eq!(case.spec.subgoals, 2);
    let (k, f1) = run(case, SegmentParams::default());
    assert_eq!(k, 2);
    assert!(f1 > 0.95, "F1 {f1}");
    let (k_off, f1_off) = run(case, off());
    assert!(k_off > 3, "{k_off} regions");
    assert!(f1_off < 0.5, "F1 {f1_off}");
}

#[test]
fn a_speed_change_inside_an_arc_is_one_segment() {
    let suite = development_suite(120, DEVELOPMENT_SUITE_SEED);
    let case = &suite[78];
    assert_eq!(case.spec.dynamics, Dynamics::Arc);
    assert!(case.spec.speed_change > 0.0);
    let (k, f1) = run(case, SegmentParams::default());
    assert_eq!(k, case.spec.subgoals);
    assert!(f1 > 0.99, "F1 {f1}");
    let (k_off, _) = run(case, off());
    assert_eq!(k_off, case.spec.subgoals + 1);
}

#[test]
fn a_pause_before_a_start_from_rest_is_the_arrival() {
    let suite = minjerk_suite(80, MINJERK_SUITE_SEED);
    // The ramp test on its own: the two-law time (forty-ninth round), which
    // also moves some of these times, off in both runs.
    let no_two_law = SegmentParams {
        two_law_time: None,
        ..SegmentParams::default()
    };
    let no_ramp = SegmentParams {
        pause_after_ramp: None,
        ..no_two_law.clone()
    };
    for (index, before, after) in [(22, 0.80, 0.86), (54, 0.50, 0.62)] {
        let case = &suite[index];
        assert!(case.spec.pause_probability > 0.0);
        let (k_default, f1_default) = run(case, SegmentParams::default());
        assert_eq!(k_default, case.spec.subgoals);
        assert!(
            f1_default > after,
            "d{index:03}: F1 {f1_default} with the defaults"
        );
        let (k, f1) = run(case, no_two_law.clone());
        let (k_off, f1_off) = run(case, no_ramp.clone());
        assert_eq!(k, case.spec.subgoals);
        assert_eq!(k_off, k);
        assert!(f1 > after, "d{index:03}: F1 {f1}");
        assert!(
            f1_off < before + 0.01,
            "d{index:03}: F1 {f1_off} without the test"
        );
    }
}

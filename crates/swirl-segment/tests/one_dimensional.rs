//! The seventh round's one-dimensional changes on the development case they
//! were made for (`d012` of `development_suite`: three demonstrations of a
//! one-dimensional position through five sub-goals, with pauses, a noise and
//! a constant column). Each change is switched off in turn to show what it
//! does; the case is from the development half, never the held-out one.
mod common;

use swirl_segment::SegmentParams;
use swirl_segment::synthetic::{DEVELOPMENT_SUITE_SEED, development_suite};

fn run(params: SegmentParams) -> (usize, f64) {
    let suite = development_suite(120, DEVELOPMENT_SUITE_SEED);
    let case = &suite[12];
    assert_eq!(case.spec.position_dims, 1);
    let (s, f1) = common::segment_case(case, params);
    (s.len(), f1)
}

#[test]
fn one_dimensional_sub_goals_on_one_line_are_told_apart() {
    let (k, f1) = run(SegmentParams::default());
    assert_eq!(k, 5);
    assert!(f1 > 0.9, "F1 {f1}");
    // With the planar prior one state cluster takes in three sub-goals.
    let (k, _) = run(SegmentParams {
        transition_prior_sd_1d: None,
        ..SegmentParams::default()
    });
    assert!(k < 5, "{k} regions");
    // Without the slowest-member representative a pass through a sub-goal's
    // value stands for two of the arrivals.
    let (k, f1_centre) = run(SegmentParams {
        slow_representative_1d: false,
        ..SegmentParams::default()
    });
    assert_eq!(k, 5);
    assert!(f1_centre < f1, "F1 {f1_centre} against {f1}");
}

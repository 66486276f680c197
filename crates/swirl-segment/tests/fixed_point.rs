//! The thirty-first round's damped fixed point on the development case it
//! was chosen for (`d094` of the second draw: ten demonstrations, five
//! sub-goals, two position columns, noise 0.003 per step, a dwell at both
//! ends). The two window clusters of the first, straight reach meet below
//! the merge threshold, but the first one's law has no exact fixed point;
//! with the damped one they lead to one point and merge.
mod common;

use swirl_segment::SegmentParams;
use swirl_segment::synthetic::{SECOND_SUITE_SEED, development_suite};

fn run(params: SegmentParams) -> (usize, f64) {
    let suite = development_suite(120, SECOND_SUITE_SEED);
    let case = &suite[94];
    assert_eq!(case.spec.subgoals, 5);
    let (s, f1) = common::segment_case(case, params);
    (s.len(), f1)
}

#[test]
fn a_straight_reach_is_one_segment_with_the_damped_fixed_point() {
    let (k_on, f1_on) = run(SegmentParams::default());
    assert_eq!(k_on, 5);
    assert!(f1_on > 0.99, "F1 {f1_on}");
    let (k_off, f1_off) = run(SegmentParams {
        merge_fixed_point_damping: None,
        ..SegmentParams::default()
    });
    assert_eq!(k_off, 6, "the cut inside the first reach is back");
    assert!(f1_off < f1_on);
}

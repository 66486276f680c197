//! Shared by the integration tests that run a development case of a
//! synthetic suite.
use swirl_core::{Demonstration, Segmentation, as_dyn};
use swirl_segment::synthetic::{SuiteCase, generate};
use swirl_segment::{SegmentParams, TscSegmenter, score};

/// `params` with one run of the pipeline (no seed ensemble): the rounds
/// these tests pin were decided on single runs at the default seed.
pub fn single(params: SegmentParams) -> SegmentParams {
    SegmentParams {
        seed_ensemble: 1,
        ..params
    }
}

/// Segment a development case (never a held-out one) with `params`, one
/// run ([`single`]): the segmentation, checked against its demonstrations,
/// and its F1.
pub fn segment_case(case: &SuiteCase, params: SegmentParams) -> (Segmentation, f64) {
    assert!(!case.held_out, "{} is a held-out case", case.tag());
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let s = TscSegmenter::new(single(params))
        .unwrap()
        .run(&demos)
        .unwrap();
    s.check_against(&demos).unwrap();
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let f1 = score::score(&s.transitions, &g.switches, &lens).f1;
    (s, f1)
}

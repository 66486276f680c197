//! The ninth round's noise-gated smoothing on a development case of the
//! noisy suite it was chosen on (`d050` of `noisy_suite`: five
//! demonstrations, four sub-goals, two position columns, noise 0.047 per
//! step), with the smoothing on (the default) and off.
use swirl_core::{Demonstration, as_dyn};
use swirl_segment::synthetic::{NOISY_SUITE_SEED, generate, noisy_suite};
use swirl_segment::{SegmentParams, TscSegmenter, score};

fn run(params: SegmentParams) -> (usize, f64, bool) {
    let suite = noisy_suite(80, NOISY_SUITE_SEED);
    let case = &suite[50];
    assert!(!case.held_out);
    assert!(case.spec.noise > 0.04);
    let g = generate(&case.spec).unwrap();
    let demos = as_dyn(&g.demos);
    let s = TscSegmenter::new(params).unwrap().run(&demos).unwrap();
    s.check_against(&demos).unwrap();
    let lens: Vec<usize> = g.demos.iter().map(|d| d.len()).collect();
    let f1 = score::score(&s.transitions, &g.switches, &lens).f1;
    (s.len(), f1, s.diagnostics.get("denoised").is_some())
}

#[test]
fn noisy_demonstrations_are_smoothed_and_keep_their_sub_goals() {
    let (k, f1, denoised) = run(SegmentParams::default());
    assert!(denoised);
    assert_eq!(k, 4);
    assert!(f1 > 0.85, "F1 {f1}");
    let (k_off, f1_off, denoised) = run(SegmentParams {
        denoise_ratio: None,
        ..SegmentParams::default()
    });
    assert!(!denoised);
    assert!(k_off < 4, "{k_off} regions");
    assert!(f1_off < f1);
}

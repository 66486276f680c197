use super::*;

#[test]
fn smoothing_removes_single_flips_only() {
    let mut l = vec![0, 1, 0, 0, 2, 2, 0, 3, 3];
    smooth(&mut l);
    assert_eq!(l, vec![0, 0, 0, 0, 2, 2, 0, 3, 3]);
}

#[test]
fn short_runs_are_absorbed() {
    let mut l = vec![0, 0, 0, 1, 1, 0, 0, 0, 2, 2, 2];
    absorb_short(&mut l, 3);
    assert_eq!(l, vec![0, 0, 0, 0, 0, 0, 0, 0, 2, 2, 2]);
}

#[test]
fn affine_fit_recovers_a_known_law() {
    // y = 2 x0 − x1 + 0.5
    let x: Vec<f64> = (0..20)
        .flat_map(|i| [i as f64 * 0.1, (i * i) as f64 * 0.01])
        .collect();
    let y: Vec<f64> = x.chunks(2).map(|r| 2.0 * r[0] - r[1] + 0.5).collect();
    let (b, sse, _) = affine_fit(&x, &y, 2, 1, 1e-12);
    assert!((b[0] - 2.0).abs() < 1e-6 && (b[1] + 1.0).abs() < 1e-6 && (b[2] - 0.5).abs() < 1e-6);
    assert!(sse < 1e-10);
}

/// A 2-D approach toward (1, 1) at gain `k`, `approach` steps, then
/// `hold` steps at (1, 1) with seeded normal noise of deviation `eps`.

#[test]
fn a_still_run_holds_still_and_a_drift_does_not() {
    let z = approach_then_hold(30, 20, 0.15, 0.01);
    // The last 8 states hold still; 8 states of the approach drift.
    assert!(still_stats(&z, 2, 42, 49).unwrap().0 < 1.5);
    assert!(still_stats(&z, 2, 5, 12).unwrap().0 > 2.0);
    // A steady drift (no noise): for 9 states the thirds' means are 1
    // and 7, the deviation √7.5.
    let line: Vec<f64> = (0..9).map(|u| u as f64).collect();
    let (r, sd) = still_stats(&line, 1, 0, 8).unwrap();
    assert!((sd - 7.5f64.sqrt()).abs() < 1e-12);
    assert!((r - 6.0 / 7.5f64.sqrt()).abs() < 1e-12);
    assert!(still_stats(&[2.0; 10], 1, 0, 9).is_none());
}

#[test]
fn dwell_bounds_find_the_arrival_and_the_departure() {
    // Start: 12 still states, then the approach; end: 25 still states.
    let mut z = approach_then_hold(0, 12, 0.0, 0.01)
        .chunks(2)
        .flat_map(|r| [r[0] - 1.0, r[1] - 1.0])
        .collect::<Vec<_>>();
    // The approach ends 0.8¹² ≈ 0.07 from (1, 1) per coordinate, several
    // noise deviations away, and the hold starts at step 24.
    z.extend(approach_then_hold(12, 25, 0.2, 0.01));
    let start = end_stats(&z, 2, 8, 3, false).unwrap();
    let end = end_stats(&z, 2, 8, 3, true).unwrap();
    assert!(start.0 < 1.5 && end.0 < 1.5, "{start:?} {end:?}");
    let (a, b) = dwell_bounds(&z, 2, 3, 3.0, Some(start.1), Some(end.1), None);
    assert!((10..=12).contains(&a), "departure {a}");
    assert!((23..=24).contains(&b), "arrival {b}");
    // Without dwell the end drifts, and nothing is trimmed.
    let z = approach_then_hold(40, 0, 0.12, 0.0);
    assert!(end_stats(&z, 2, 8, 3, true).unwrap().0 > 2.0);
    assert_eq!(dwell_bounds(&z, 2, 3, 3.0, None, None, None), (0, 39));
}

#[test]
fn a_noisy_hold_widens_the_end_arrival() {
    // The radius widens to f hold deviations, never below r.
    // Tolerance 1e-12: 1.5 × 0.1 is not exact in binary.
    assert!((arrival_within(0.12, Some(0.1), Some(1.5)) - 0.15).abs() < 1e-12);
    assert_eq!(arrival_within(0.12, Some(0.05), Some(1.5)), 0.12);
    assert_eq!(arrival_within(0.12, None, Some(1.5)), 0.12);
    assert_eq!(arrival_within(0.12, Some(0.1), None), 0.12);
    assert_eq!(arrival_within(0.12, Some(f64::INFINITY), Some(1.5)), 0.12);
    // An approach halving its distance to 0 from 1, then a hold whose
    // states alternate between ±0.14 around 0 (deviation 0.14): with
    // r = 0.12 the first state near the hold's centre is a hold state
    // (step 12, the approach's 2⁻³ = 0.125 is outside), with the radius
    // widened to 1.5 × 0.14 = 0.21 it is the approach's 2⁻³ (step 3).
    let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
    z.extend((0..16).map(|u| if u % 2 == 0 { 0.14 } else { -0.14 }));
    let r = arrival_within(0.12, Some(0.14), Some(1.5));
    assert!(end_arrival(&z, 1, 0.42, 0.12, 8) >= 4);
    assert_eq!(end_arrival(&z, 1, 0.42, r, 8), 3);
}

#[test]
fn the_end_arrival_is_the_first_step_near_the_hold() {
    // A 1-d approach halving its distance to 0 every step from 1, then
    // a hold at 0: the first state within 0.1 of the hold is 2⁻⁴ (step 4).
    let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
    z.extend([0.0; 10]);
    let z: Vec<f64> = z
        .iter()
        .enumerate()
        .map(|(u, v)| if u >= 12 { 1e-4 * (u % 3) as f64 } else { *v })
        .collect();
    assert_eq!(end_arrival(&z, 1, 3e-4, 0.1, 8), 4);
    // A noisy hold whose still run reaches back beyond the radius: the
    // walk back goes to 0.25 (step 2), the arrival is still step 4.
    assert_eq!(end_arrival(&z, 1, 0.3, 0.1, 8), 4);
    // The old rule (the still run's first state) stops late, at step 12.
    assert_eq!(still_run(&z, 1, 21, false, 3e-4), 12);
    // A radius below every state's distance keeps the walk back's end.
    let far: Vec<f64> = (0..10).map(|u| 1.0 + 1e-3 * u as f64).collect();
    assert_eq!(end_arrival(&far, 1, 0.5, 1e-9, 2), 0);
}

#[test]
fn a_noisier_hold_counts_when_the_median_hold_is_small() {
    assert!(within_spread(0.3, 0.1, 0.35, None));
    assert!(!within_spread(0.4, 0.1, 0.35, None));
    assert!(within_spread(0.4, 0.1, 0.35, Some(1.5)));
    assert!(!within_spread(0.6, 0.1, 0.35, Some(1.5)));
    assert!(!within_spread(0.3, 0.4, 0.35, Some(1.5)));
    assert!(!within_spread(f64::NAN, 0.1, 0.35, Some(1.5)));
}

#[test]
fn normalized_split_in_one_dimension_only() {
    let on = SegmentParams::default();
    assert!(on.time_split_normalized_1d);
    assert!(normalized_split(&on, 1));
    assert!(!normalized_split(&on, 2));
    assert!(!normalized_split(&on, 0));
    let off = SegmentParams {
        time_split_normalized_1d: false,
        ..Default::default()
    };
    assert!(!normalized_split(&off, 1));
    let all = SegmentParams {
        time_split_normalized: true,
        time_split_normalized_1d: false,
        ..Default::default()
    };
    assert!(normalized_split(&all, 1) && normalized_split(&all, 3));
}

#[test]
fn end_representative_in_one_dimension_only() {
    let on = SegmentParams::default();
    assert!(on.end_representative_1d && !on.end_representative);
    assert!(end_representative(&on, 1));
    assert!(!end_representative(&on, 2));
    let all = SegmentParams {
        end_representative: true,
        end_representative_1d: false,
        ..Default::default()
    };
    assert!(end_representative(&all, 1) && end_representative(&all, 4));
    assert!(!end_representative(&SegmentParams::plain(), 1));
}

#[test]
fn a_step_share_is_small_at_an_arrival_only() {
    // An approach whose steps halve, then a new segment from step 6,
    // its speed changed at step 10 (steps 0.6 → 0.4).
    let z = [
        0.0, 1.0, 1.5, 1.75, 1.875, 1.9375, 2.9375, 3.5375, 4.1375, 4.7375, 5.1375, 5.5375, 5.9375,
    ];
    assert!(step_share(&z, 1, 5, 2).unwrap() < 0.1);
    assert!(step_share(&z, 1, 10, 2).unwrap() > 0.3);
    assert_eq!(SegmentParams::default().arrival_slowdown_1d, Some(0.2));
    assert_eq!(SegmentParams::plain().arrival_slowdown_1d, None);
    assert_eq!(step_share(&z, 1, 0, 2), None);
    assert_eq!(step_share(&[1.0, 1.0, 1.0], 1, 2, 2), None);
}

#[test]
fn split_times_scale_with_the_length() {
    let lens = [51, 101, 1];
    let a = Transition { demo: 0, t: 20 };
    let b = Transition { demo: 1, t: 40 };
    assert_eq!(split_time(&a, &lens, false), 20.0);
    assert_eq!(split_time(&b, &lens, false), 40.0);
    assert_eq!(split_time(&a, &lens, true), 40.0);
    assert_eq!(split_time(&b, &lens, true), 40.0);
    // A one-step demonstration does not divide by zero.
    let c = Transition { demo: 2, t: 0 };
    assert_eq!(split_time(&c, &lens, true), 0.0);
}

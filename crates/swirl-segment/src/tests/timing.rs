use super::*;

#[test]
fn the_time_between_two_laws_is_where_the_law_changes() {
    // Two feedback laws in the plane: toward (1, 0) at gain 0.15 for 25
    // steps, then toward (1, 1) at gain 0.25 for 25 steps. State 25 is
    // the last one the first law produced: the split is there.
    let law =
        |x: [f64; 2], g: [f64; 2], k: f64| [x[0] + k * (g[0] - x[0]), x[1] + k * (g[1] - x[1])];
    let mut x = [0.0, 0.0];
    let mut z = vec![x[0], x[1]];
    // A deterministic wobble of 1e-3 (a linear congruential draw), so
    // that no fit is exact.
    let mut r: u64 = 12345;
    let mut wobble = || {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((r >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 2e-3
    };
    for t in 1..=50 {
        x = if t <= 25 {
            law(x, [1.0, 0.0], 0.15)
        } else {
            law(x, [1.0, 1.0], 0.25)
        };
        z.extend([x[0] + wobble(), x[1] + wobble()]);
    }
    // (previous and next time, t, m, guard) and the split found.
    type Case = ((usize, usize), usize, usize, bool, usize);
    let cases: &[Case] = &[
        // From either side within m = 10 steps.
        ((0, 50), 17, 10, false, 25),
        ((0, 50), 20, 10, false, 25),
        ((0, 50), 25, 10, false, 25),
        ((0, 50), 30, 10, false, 25),
        ((0, 50), 33, 10, false, 25),
        // From 22 with m = 3 the split is just within reach.
        ((0, 50), 22, 3, false, 25),
        // Without room for two pieces of 2 (q + 1) = 6 steps each, the
        // time stays.
        ((20, 31), 25, 10, false, 25),
        ((20, 31), 27, 10, false, 27),
        // With the guard, a time without room for its own two pieces
        // stays (26 is 5 steps from the next time 31: fewer than 6);
        // without it, it moves. A time with room moves either way.
        ((0, 31), 26, 10, false, 25),
        ((0, 31), 26, 10, true, 26),
        ((0, 50), 20, 10, true, 25),
    ];
    for &(range, t, m, guard, want) in cases {
        assert_eq!(
            two_law_split_within(&z, 2, range, t, m, guard, None),
            want,
            "{range:?} from {t}, m {m}, guard {guard}"
        );
    }
    // The pieces never reach past the previous or next time: from 40
    // with the next time at 45 the split stays within (lo + 6, 45 − 6).
    let u = two_law_split_within(&z, 2, (0, 45), 40, 15, false, None);
    assert!((6..=39).contains(&u), "{u}");
    // One law throughout: every candidate fits about as well, and the
    // result stays inside the reach of t.
    let line: Vec<f64> = (0..=50).flat_map(|t| [t as f64, 0.5 * t as f64]).collect();
    let u = two_law_split_within(&line, 2, (0, 50), 25, 5, false, None);
    assert!((20..=30).contains(&u), "{u}");
    // With a margin (`two_law_margin`): the real switch gains far more
    // than χ²₂(0.99) = 9.21 residual variances and still moves the
    // time, from either side and without or with the guard.
    for (t, guard) in [(17, false), (20, true), (33, false)] {
        let u = two_law_split_within(&z, 2, (0, 50), t, 10, guard, Some(0.99));
        assert_eq!(u, 25, "from {t}, guard {guard}");
    }
    // One law and the wobble only: without a margin the noise picks a
    // split away from the time; with it the time stays.
    let mut x = [0.0, 0.0];
    let mut one = vec![x[0], x[1]];
    for _ in 1..=50 {
        x = law(x, [1.0, 1.0], 0.05);
        one.extend([x[0] + wobble(), x[1] + wobble()]);
    }
    let free = two_law_split_within(&one, 2, (0, 50), 25, 10, false, None);
    assert_ne!(free, 25, "the noise alone should move it");
    for p in [0.95, 0.99] {
        let u = two_law_split_within(&one, 2, (0, 50), 25, 10, false, Some(p));
        assert_eq!(u, 25, "margin {p}");
    }
    // A time without room for its own pieces cannot be compared, so
    // with a margin it stays even without the guard.
    let u = two_law_split_within(&z, 2, (0, 31), 26, 10, false, Some(0.5));
    assert_eq!(u, 26);
}

#[test]
fn a_hold_is_seen_at_the_start_and_after_a_time() {
    // Still at 0 for 5 states (within 0.05), then unit steps along x.
    let mut z: Vec<f64> = Vec::new();
    for t in 0..5 {
        z.extend([0.01 * t as f64, 0.0]);
    }
    for t in 1..=10 {
        z.extend([t as f64, 0.0]);
    }
    assert_eq!(held_from_start(&z, 2, 0.1), 4);
    assert_eq!(held_from_start(&z, 2, 100.0), 14);
    // Held after 0 for 3 steps, not after 5 (the steps are 1 long), and
    // not when the series ends within the 3 steps.
    assert!(held_after(&z, 2, 0, 0.1, 3));
    assert!(!held_after(&z, 2, 5, 0.1, 3));
    assert!(!held_after(&z, 2, 13, 100.0, 3));
}

#[test]
fn a_pause_reports_the_arrival_and_an_approach_its_own_step() {
    // 1-d: approach 1 → 0 halving every step (steps 0..=11), a pause
    // at 0 for 12 steps (12..=23), then a departure upwards.
    let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
    z.extend((0..12).map(|u| 1e-3 * (u % 2) as f64));
    z.extend((1..6).map(|u| 0.2 * u as f64));
    // The first state within 0.12 of the pause is 2⁻⁴ (step 4).
    assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 10), 4);
    // Too short a run for the test: the time stays.
    assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 30), 23);
    // Never before `lo`.
    assert_eq!(pause_arrival(&z, 1, 23, 8, 0.12, 10), 8);
    // A steady approach (steps of 0.05) passes the 0.06 ball in two steps.
    let line: Vec<f64> = (0..30).map(|u| 0.05 * u as f64).collect();
    assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10), 29);
    // Bad input leaves the time alone.
    assert_eq!(pause_arrival(&line, 1, 40, 0, 0.12, 10), 40);
    assert_eq!(pause_arrival(&line, 0, 5, 0, 0.12, 10), 5);
}

#[test]
fn a_still_run_counts_back_with_one_state_outside_tolerated() {
    // 1-d: far, then states at 0 with one outlier (step 6) inside.
    let z = [5.0, 4.0, 0.0, 0.01, 0.0, 0.02, 0.5, 0.0, 0.01, 0.0];
    assert_eq!(still_run_len(&z, 1, 9, 0, 0.06), 8);
    // Two states outside in a row end the run.
    let z2 = [0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 0.0];
    assert_eq!(still_run_len(&z2, 1, 6, 0, 0.06), 3);
    // Never before `lo`, and the state itself always counts.
    assert_eq!(still_run_len(&z, 1, 9, 5, 0.06), 5);
    assert_eq!(still_run_len(&z, 1, 1, 0, 0.06), 1);
}

#[test]
fn a_pause_before_a_start_from_rest_reports_the_arrival() {
    // 1-d: approach 1 → 0 halving every step (steps 0..=11), a pause
    // at 0 for 12 steps (12..=23), then a start from rest whose steps
    // grow 0.002, 0.008, 0.03, 0.06, 0.1, 0.15, 0.2 (24..=30).
    let approach: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
    let pause: Vec<f64> = (0..12).map(|u| 1e-3 * (u % 2) as f64).collect();
    let ramp = [0.002, 0.01, 0.04, 0.1, 0.2, 0.35, 0.55];
    let z: Vec<f64> = [&approach[..], &pause, &ramp].concat();
    let test = |u: usize| pause_arrival(&z, 1, u, 0, 0.12, 10);
    let start = (3.0, Some(0.25), Some(0.3));
    // Seven steps up the ramp the pause test alone sees no pause.
    assert_eq!(test(30), 30);
    // From where the demonstration started, it finds the pause and its
    // arrival, the first state within 0.12 of it (2⁻⁴, step 4).
    assert_eq!(pause_before_start(&z, 1, 30, 0, test, start), 4);
    // Never before `lo`.
    let from8 = |u: usize| pause_arrival(&z, 1, u, 8, 0.12, 10);
    assert_eq!(pause_before_start(&z, 1, 30, 8, from8, start), 8);
    // A start from rest straight after the approach: no pause, no move.
    let z2: Vec<f64> = [&approach[..], &ramp].concat();
    let test2 = |u: usize| pause_arrival(&z2, 1, u, 0, 0.12, 10);
    assert_eq!(pause_before_start(&z2, 1, 18, 0, test2, start), 18);
    // A ramp that does not climb back to a real speed (its last step
    // 0.03 against the approach's 0.5): no move.
    let slow: Vec<f64> = [&approach[..], &pause, &[0.002, 0.01, 0.04][..]].concat();
    let test3 = |u: usize| pause_arrival(&slow, 1, u, 0, 0.12, 10);
    assert_eq!(pause_before_start(&slow, 1, 26, 0, test3, start), 26);
    // Without the climb condition the same ramp does lead back to it.
    assert_eq!(
        pause_before_start(&slow, 1, 26, 0, test3, (3.0, None, None)),
        4
    );
}

#[test]
fn a_step_share_in_several_dimensions_and_with_a_wider_neighbourhood() {
    // 2-d: steps of length 0.5 (0.3, 0.4), then one of length 0.05.
    let mut z = vec![0.0, 0.0];
    for u in 1..=6 {
        z.extend([0.3 * u as f64, 0.4 * u as f64]);
    }
    z.extend([1.8 + 0.03, 2.4 + 0.04]);
    assert!((step_share(&z, 2, 3, 0).unwrap() - 1.0).abs() < 1e-12);
    assert!((step_share(&z, 2, 7, 0).unwrap() - 0.1).abs() < 1e-12);
    // The smallest step within 4 steps of step 3 reaches step 7.
    assert!((step_share(&z, 2, 3, 4).unwrap() - 0.1).abs() < 1e-12);
    assert_eq!(SegmentParams::default().arrival_slowdown_nd, None);
    assert_eq!(SegmentParams::default().arrival_slowdown_near, 2);
    assert_eq!(SegmentParams::plain().arrival_slowdown_nd, None);
}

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
    // (previous and next time, t, m, guard, span) and the split found.
    type Case = ((usize, usize), usize, usize, bool, Option<usize>, usize);
    let cases: &[Case] = &[
        // From either side within m = 10 steps.
        ((0, 50), 17, 10, false, None, 25),
        ((0, 50), 20, 10, false, None, 25),
        ((0, 50), 25, 10, false, None, 25),
        ((0, 50), 30, 10, false, None, 25),
        ((0, 50), 33, 10, false, None, 25),
        // From 22 with m = 3 the split is just within reach.
        ((0, 50), 22, 3, false, None, 25),
        // Without room for two pieces of 2 (q + 1) = 6 steps each, the
        // time stays.
        ((20, 31), 25, 10, false, None, 25),
        ((20, 31), 27, 10, false, None, 27),
        // With the guard, a time without room for its own two pieces
        // stays (26 is 5 steps from the next time 31: fewer than 6);
        // without it, it moves. A time with room moves either way.
        ((0, 31), 26, 10, false, None, 25),
        ((0, 31), 26, 10, true, None, 26),
        ((0, 50), 20, 10, true, None, 25),
        // Pieces of at most 12 steps from the split find it when every
        // candidate is within 12 steps of it (a candidate 12 or more
        // steps away sees one law on each side, and fits as well).
        ((0, 50), 22, 5, false, Some(12), 25),
    ];
    for &(range, t, m, guard, span, want) in cases {
        assert_eq!(
            two_law_split_within(&z, 2, range, t, m, (guard, span), None),
            want,
            "{range:?} from {t}, m {m}, guard {guard}, span {span:?}"
        );
    }
    // The pieces never reach past the previous or next time: from 40
    // with the next time at 45 the split stays within (lo + 6, 45 − 6).
    let u = two_law_split_within(&z, 2, (0, 45), 40, 15, (false, None), None);
    assert!((6..=39).contains(&u), "{u}");
    // One law throughout: every candidate fits about as well, and the
    // result stays inside the reach of t.
    let line: Vec<f64> = (0..=50).flat_map(|t| [t as f64, 0.5 * t as f64]).collect();
    let u = two_law_split_within(&line, 2, (0, 50), 25, 5, (false, None), None);
    assert!((20..=30).contains(&u), "{u}");
    // With a margin (`two_law_margin`): the real switch gains far more
    // than χ²₂(0.99) = 9.21 residual variances and still moves the
    // time, from either side and without or with the guard.
    for (t, guard) in [(17, false), (20, true), (33, false)] {
        let u = two_law_split_within(&z, 2, (0, 50), t, 10, (guard, None), Some(0.99));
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
    let free = two_law_split_within(&one, 2, (0, 50), 25, 10, (false, None), None);
    assert_ne!(free, 25, "the noise alone should move it");
    for p in [0.95, 0.99] {
        let u = two_law_split_within(&one, 2, (0, 50), 25, 10, (false, None), Some(p));
        assert_eq!(u, 25, "margin {p}");
    }
    // A time without room for its own pieces cannot be compared, so
    // with a margin it stays even without the guard.
    let u = two_law_split_within(&z, 2, (0, 31), 26, 10, (false, None), Some(0.5));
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
fn a_corner_is_found_where_the_path_turns_most() {
    // An L: 20 unit steps along x, then 20 along y; the corner is step
    // 20, where the displacements before and after are orthogonal
    // (cosine 0), and a straight step has cosine 1.
    let mut z = Vec::new();
    for t in 0..=20 {
        z.extend([t as f64, 0.0]);
    }
    for t in 1..=20 {
        z.extend([20.0, t as f64]);
    }
    assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, 0.5), None, false), 20);
    assert_eq!(corner_near(&z, 2, 26, 0, (5, 10, 0.5), None, false), 20);
    // Out of reach (the smallest cosine within 10 steps of 8 is 0.55,
    // at 18), above the cosine bound, or the corner before `lo`:
    // unchanged.
    assert_eq!(corner_near(&z, 2, 8, 0, (5, 10, 0.5), None, false), 8);
    assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, -0.1), None, false), 14);
    assert_eq!(corner_near(&z, 2, 30, 26, (5, 10, 0.5), None, false), 30);
    // Within k steps of the corner the cosine is 1 − share of the
    // turn: steps 16–24 are all below 1, 20 is the smallest.
    assert_eq!(corner_near(&z, 2, 18, 0, (2, 3, 0.9), None, false), 20);
    // No motion on one side: no angle, the time stays.
    let still = vec![1.0; 2 * 30];
    assert_eq!(corner_near(&still, 2, 15, 0, (5, 10, 1.0), None, false), 15);
    // At speed through the corner, the steady gate admits it; where
    // the demonstration slows to a crawl into the corner (steps of
    // 0.1 over its last 6 steps, against 1 before) it does not.
    assert_eq!(
        corner_near(&z, 2, 14, 0, (5, 10, 0.5), Some(0.5), false),
        20
    );
    let mut slow = Vec::new();
    let mut x = 0.0;
    for t in 0..=20 {
        slow.extend([x, 0.0]);
        x += if t < 14 { 1.0 } else { 0.1 };
    }
    for t in 1..=20 {
        slow.extend([x - 0.1, t as f64 * 0.1]);
    }
    assert_eq!(corner_near(&slow, 2, 18, 0, (5, 10, 0.5), None, false), 20);
    assert_eq!(
        corner_near(&slow, 2, 18, 0, (5, 10, 0.5), Some(0.5), false),
        18
    );
    // With `at_speed`, a time on the fast leg of the L moves to the
    // corner; a time where the demonstration slows to a crawl (10 unit
    // steps after the corner, then steps of 0.1) stays, though the
    // corner 10 steps before it is taken without `at_speed`.
    assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, 0.5), Some(0.5), true), 20);
    let mut crawl = z[..2 * 31].to_vec();
    for t in 1..=10 {
        crawl.extend([20.0, 10.0 + t as f64 * 0.1]);
    }
    assert_eq!(
        corner_near(&crawl, 2, 30, 0, (5, 10, 0.5), Some(0.5), false),
        20
    );
    assert_eq!(
        corner_near(&crawl, 2, 30, 0, (5, 10, 0.5), Some(0.5), true),
        30
    );
}

#[test]
fn the_knee_of_a_steady_approach_is_its_arrival() {
    // 2-d: a straight approach to (0, 0) of 0.1 per step for 30 steps
    // (steps 0..=29, distance 3.0 down to 0.1), then a hold at (0, 0)
    // with a deterministic alternating wobble of ±0.05 for 25 steps.
    let mut z = Vec::new();
    for u in 0..30 {
        z.extend([0.1 * (30 - u) as f64, 0.0]);
    }
    for u in 0..25 {
        let w = if u % 2 == 0 { 0.05 } else { -0.05 };
        z.extend([0.0, w]);
    }
    // The hinge is exact but for the wobble: the knee is the first
    // step of the hold, whatever the present arrival it starts from.
    for b in [18, 30, 40] {
        assert_eq!(end_knee(&z, 2, b, 8), 30, "from {b}");
    }
    // An approach with no hold at all: the distances fall to the
    // end, every knee has s > 0 and the latest allowed one fits best.
    let ramp: Vec<f64> = (0..40).map(|u| 0.1 * (40 - u) as f64).collect();
    assert_eq!(end_knee(&ramp, 1, 30, 8), 32);
    // Nothing approaches (a flat series): no knee with s > 0, `b` stays.
    let flat = vec![1.0; 40];
    assert_eq!(end_knee(&flat, 1, 25, 8), 25);
}

#[test]
fn a_pause_reports_the_arrival_and_an_approach_its_own_step() {
    // 1-d: approach 1 → 0 halving every step (steps 0..=11), a pause
    // at 0 for 12 steps (12..=23), then a departure upwards.
    let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
    z.extend((0..12).map(|u| 1e-3 * (u % 2) as f64));
    z.extend((1..6).map(|u| 0.2 * u as f64));
    // The first state within 0.12 of the pause is 2⁻⁴ (step 4).
    assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 10, None, 0), 4);
    // Too short a run for the test: the time stays.
    assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 30, None, 0), 23);
    // Never before `lo`.
    assert_eq!(pause_arrival(&z, 1, 23, 8, 0.12, 10, None, 0), 8);
    // A steady approach (steps of 0.05) passes the 0.06 ball in two steps.
    let line: Vec<f64> = (0..30).map(|u| 0.05 * u as f64).collect();
    assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, None, 0), 29);
    // Bad input leaves the time alone.
    assert_eq!(pause_arrival(&line, 1, 40, 0, 0.12, 10, None, 0), 40);
    assert_eq!(pause_arrival(&line, 0, 5, 0, 0.12, 10, None, 0), 5);
}

#[test]
fn an_s_curve_reverses_its_bend_and_one_arc_does_not() {
    // Unit-speed steps turning by 0.1 rad a step, left for 20 steps;
    // then left again (one arc) or right (an S-curve).
    let path = |second: f64| -> Vec<f64> {
        let (mut x, mut y, mut th) = (0.0f64, 0.0f64, 0.0f64);
        let mut z = vec![x, y];
        for u in 0..40 {
            th += if u < 20 { 0.1 } else { second };
            x += th.cos();
            y += th.sin();
            z.extend([x, y]);
        }
        z
    };
    assert_eq!(bend_reversal(&path(-0.1), 2, 20, 8, 0.2), Some(true));
    assert_eq!(bend_reversal(&path(0.1), 2, 20, 8, 0.2), Some(false));
    // A straight line does not bend at all.
    let line: Vec<f64> = (0..41).flat_map(|u| [u as f64, 0.5 * u as f64]).collect();
    assert_eq!(bend_reversal(&line, 2, 20, 8, 0.2), Some(false));
    // Too near an end, or a bend below the sine asked for.
    assert_eq!(bend_reversal(&path(-0.1), 2, 10, 8, 0.2), None);
    assert_eq!(bend_reversal(&path(-0.1), 2, 20, 8, 0.95), Some(false));
    // In three columns the same S-curve, tilted out of the plane.
    let tilted: Vec<f64> = path(-0.1)
        .chunks(2)
        .flat_map(|p| [p[0], 0.6 * p[1], 0.8 * p[1]])
        .collect();
    assert_eq!(bend_reversal(&tilted, 3, 20, 8, 0.2), Some(true));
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
fn a_pause_stands_out_of_its_regions_other_runs() {
    // Four 1-d demonstrations with two regions: an approach 1 → 0 by
    // steps of 0.1 (steps 0..=10), then a departure. Demonstration 3
    // holds at 0 for 12 more steps before it departs.
    let approach: Vec<f64> = (0..=10).map(|u| 1.0 - 0.1 * u as f64).collect();
    let depart: Vec<f64> = (1..=10).map(|u| -0.2 * u as f64).collect();
    let plain: Vec<f64> = approach.iter().chain(&depart).cloned().collect();
    let mut paused = approach.clone();
    paused.extend(std::iter::repeat_n(0.0, 12));
    paused.extend(&depart);
    let z = vec![plain.clone(), plain.clone(), plain, paused];
    // Times: the departure (the last state at 0) and the last row.
    let mut times = vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![22, 32]];
    pause_by_excess(&mut times, &z, 1, 0.12, (5, 2.0), None);
    // The paused one moves to its arrival (the first step within 0.12
    // of the pause's centre, 0.1 at step 9); the others and the last
    // region stay.
    assert_eq!(
        times,
        vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![9, 32]]
    );
    // An excess the run does not reach: nothing moves.
    let mut same = vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![22, 32]];
    pause_by_excess(&mut same, &z, 1, 0.12, (20, 2.0), None);
    assert_eq!(same[3], vec![22, 32]);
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
    let test = |u: usize| pause_arrival(&z, 1, u, 0, 0.12, 10, None, 0);
    let start = (3.0, Some(0.25), Some(0.3));
    // Seven steps up the ramp the pause test alone sees no pause.
    assert_eq!(test(30), 30);
    // From where the demonstration started, it finds the pause and its
    // arrival, the first state within 0.12 of it (2⁻⁴, step 4).
    assert_eq!(pause_before_start(&z, 1, 30, 0, test, start), 4);
    // Never before `lo`.
    let from8 = |u: usize| pause_arrival(&z, 1, u, 8, 0.12, 10, None, 0);
    assert_eq!(pause_before_start(&z, 1, 30, 8, from8, start), 8);
    // A start from rest straight after the approach: no pause, no move.
    let z2: Vec<f64> = [&approach[..], &ramp].concat();
    let test2 = |u: usize| pause_arrival(&z2, 1, u, 0, 0.12, 10, None, 0);
    assert_eq!(pause_before_start(&z2, 1, 18, 0, test2, start), 18);
    // A ramp that does not climb back to a real speed (its last step
    // 0.03 against the approach's 0.5): no move.
    let slow: Vec<f64> = [&approach[..], &pause, &[0.002, 0.01, 0.04][..]].concat();
    let test3 = |u: usize| pause_arrival(&slow, 1, u, 0, 0.12, 10, None, 0);
    assert_eq!(pause_before_start(&slow, 1, 26, 0, test3, start), 26);
    // Without the climb condition the same ramp does lead back to it.
    assert_eq!(
        pause_before_start(&slow, 1, 26, 0, test3, (3.0, None, None)),
        4
    );
}

#[test]
fn a_full_stop_between_two_motions_is_found_and_a_steady_motion_has_none() {
    // 1-d: a bell-shaped reach 0 → 1 (steps 0..=20), then back to 0
    // (21..=40): the slowest step is the turn at 20.
    let bell = |s: f64| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let mut z: Vec<f64> = (0..=20).map(|u| bell(u as f64 / 20.0)).collect();
    z.extend((1..=20).map(|u| 1.0 - bell(u as f64 / 20.0)));
    assert_eq!(full_stop(&z, 1, 0, 40, 0.25, None), Some(20));
    // A reversal is a turn of cosine −1.
    assert_eq!(full_stop(&z, 1, 0, 40, 0.25, Some((0.5, 5))), Some(20));
    // One reach alone slows down at both ends, with no motion beyond:
    // none; nor in a run too short for the margins.
    assert_eq!(full_stop(&z, 1, 0, 20, 0.25, None), None);
    assert_eq!(full_stop(&z, 1, 0, 8, 0.25, None), None);
    // A steady motion: none.
    let line: Vec<f64> = (0..40).map(|u| 0.05 * u as f64).collect();
    assert_eq!(full_stop(&line, 1, 0, 39, 0.25, None), None);
    // Slowing down to 0.1 and speeding up along the same line (a
    // speed change, not a sub-goal): a stop at ρ = 0.25, none with the
    // turn condition.
    let mut v = 0.0;
    let mut slow = vec![0.0];
    for u in 1..40 {
        v += if u < 20 { 0.5f64.powi(u / 4) } else { 0.5 };
        slow.push(v);
    }
    assert!(full_stop(&slow, 1, 0, 39, 0.25, None).is_some());
    assert_eq!(full_stop(&slow, 1, 0, 39, 0.25, Some((0.5, 5))), None);
}

#[test]
fn a_noisy_pause_is_found_with_a_widened_or_a_smoothed_ball() {
    // 1-d: approach 1 → 0 halving every step (steps 0..=5), a pause at
    // 0 whose states go −0.05, +0.05, −0.05 over and over (steps
    // 6..=19, +0.05 at 19), then a departure.
    let mut z: Vec<f64> = (0..6).map(|u| 0.5f64.powi(u)).collect();
    z.extend((0..14).map(|u| if u % 3 == 1 { 0.05 } else { -0.05 }));
    z.extend((1..6).map(|u| 0.2 * u as f64));
    // The fixed ball (0.06 around the state at 19) holds one state in
    // three, and two in a row are outside.
    assert_eq!(pause_arrival(&z, 1, 19, 0, 0.12, 10, None, 0), 19);
    // Widened to 2 median steps (0.1): the radii become 0.4 and 0.2.
    let t = pause_arrival(&z, 1, 19, 0, 0.12, 10, Some(2.0), 0);
    assert!(t <= 6, "{t}");
    // Smoothed over 2 states the pause's states are 0: the fixed ball.
    let t = pause_arrival(&z, 1, 19, 0, 0.12, 10, None, 2);
    assert!(t <= 6, "{t}");
    // A steady approach stays a steady approach either way.
    let line: Vec<f64> = (0..30).map(|u| 0.05 * u as f64).collect();
    assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, Some(2.0), 0), 29);
    assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, None, 4), 29);
    assert_eq!(SegmentParams::default().pause_noise, None);
    assert_eq!(SegmentParams::default().pause_smooth, 0);
    assert_eq!(SegmentParams::plain().pause_noise, None);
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

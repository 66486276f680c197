use super::*;

#[test]
fn the_moving_average_is_centred_and_cut_at_the_ends() {
    // Two columns: t and t².
    let z: Vec<f64> = (0..6).flat_map(|t| [t as f64, (t * t) as f64]).collect();
    let m = moving_average(&z, 2, 3, DenoiseEdges::Cut);
    // Interior: the mean of t−1, t, t+1 (exact for a line; t² gains 2/3).
    for t in 1..5 {
        assert!((m[t * 2] - t as f64).abs() < 1e-12);
        assert!((m[t * 2 + 1] - ((t * t) as f64 + 2.0 / 3.0)).abs() < 1e-12);
    }
    // Ends: the two steps that exist.
    assert!((m[0] - 0.5).abs() < 1e-12 && (m[1] - 0.5).abs() < 1e-12);
    assert!((m[10] - 4.5).abs() < 1e-12 && (m[11] - 20.5).abs() < 1e-12);
    assert_eq!(
        moving_average(&[], 2, 3, DenoiseEdges::Cut),
        Vec::<f64>::new()
    );
}

#[test]
fn linear_ends_keep_a_steady_motion_and_fit_a_line_elsewhere() {
    // A line 1 + 2t and a parabola t², width 5 over 9 steps.
    let z: Vec<f64> = (0..9)
        .flat_map(|t| [1.0 + 2.0 * t as f64, (t * t) as f64])
        .collect();
    let m = moving_average(&z, 2, 5, DenoiseEdges::Linear);
    let cut = moving_average(&z, 2, 5, DenoiseEdges::Cut);
    for t in 0..9 {
        // The line is reproduced at every step, the ends included.
        assert!((m[t * 2] - (1.0 + 2.0 * t as f64)).abs() < 1e-12, "t {t}");
    }
    // The interior is the centred mean, as with the cut ends.
    for t in 2..7 {
        assert_eq!(m[t * 2 + 1], cut[t * 2 + 1]);
    }
    // At the first step the parabola's least-squares line over t = 0..4
    // (slope 4, mean 6 at t = 2) gives 6 − 8 = −2; the cut mean 5/3.
    assert!((m[1] + 2.0).abs() < 1e-12);
    assert!((cut[1] - 5.0 / 3.0).abs() < 1e-12);
    assert!((cut[0] - 3.0).abs() < 1e-12);
    // Fewer steps than the width: the cut mean.
    let short = &z[..6];
    assert_eq!(
        moving_average(short, 2, 5, DenoiseEdges::Linear),
        moving_average(short, 2, 5, DenoiseEdges::Cut)
    );
}

#[test]
fn the_noise_ratio_tells_noise_from_motion() {
    let mut rng = swirl_core::seed::rng(3);
    let mut e =
        || -> f64 { rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng) };
    // A steady drift of 0.1 per step with noise 0.001, and a pure random
    // walk: near 0, and σ / median|ε| = 1 / 0.674 = 1.48 in one column
    // (a random walk's steps are the noise).
    let (mut x, mut y) = (0.0, 0.0);
    let mut smooth = Vec::new();
    let mut walk = Vec::new();
    for _ in 0..2000 {
        x += 0.1 + 0.001 * e();
        y += e();
        smooth.push(x);
        walk.push(y);
    }
    let low = noise_ratio(&[smooth], 1);
    let high = noise_ratio(&[walk], 1);
    assert!(low < 0.05, "{low}");
    assert!((1.35..1.6).contains(&high), "{high}");
    assert_eq!(noise_ratio(&[vec![1.0; 10]], 1), 0.0);
}

#[test]
fn lattice_states_are_recognised() {
    let grid =
        swirl_core::Trajectory::from_rows(2, vec![0.0, 1.0, 1.0, 1.0, 2.0, 1.0], None).unwrap();
    let cont =
        swirl_core::Trajectory::from_rows(2, vec![0.0, 1.0, 1.5, 1.0, 2.0, 1.0], None).unwrap();
    assert!(on_lattice(&[&grid], &[0, 1]));
    assert!(!on_lattice(&[&grid, &cont], &[0, 1]));
    // Only the kept columns count.
    assert!(on_lattice(&[&cont], &[1]));
}

#[test]
fn the_step_noise_variance_is_recovered_from_second_differences() {
    // A random walk with a constant drift: Δ²z = ε_t − ε_{t−1}, so the
    // estimate is σ² up to sampling error (20,000 differences per column:
    // the median's relative error is about 2%; tolerance 8%).
    let sigma: f64 = 0.05;
    let mut rng = swirl_core::seed::rng(7);
    let q = 2;
    let z: Vec<Vec<f64>> = (0..2)
        .map(|_| {
            let mut x = [0.0, 0.0];
            let mut out = Vec::new();
            for _ in 0..10_000 {
                for (j, v) in x.iter_mut().enumerate() {
                    let e: f64 =
                        rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                    *v += 0.01 * (j as f64 + 1.0) + sigma * e;
                }
                out.extend_from_slice(&x);
            }
            out
        })
        .collect();
    let s2 = step_noise_variance(&z, q);
    assert!(
        (s2 / sigma.powi(2) - 1.0).abs() < 0.08,
        "{s2} against {}",
        sigma.powi(2)
    );
    // A noiseless straight line has none; too few steps give 0.
    let line: Vec<f64> = (0..20).flat_map(|t| [t as f64, -2.0 * t as f64]).collect();
    assert_eq!(step_noise_variance(&[line], 2), 0.0);
    assert_eq!(step_noise_variance(&[vec![1.0, 2.0, 3.0, 4.0]], 2), 0.0);
}

#[test]
fn a_smooth_pass_neither_turns_nor_slows_down() {
    // 2-D series of 20 states built from per-step displacements.
    let series = |steps: &dyn Fn(usize) -> [f64; 2]| -> Vec<f64> {
        let mut z = vec![0.0, 0.0];
        for t in 1..20 {
            let d = steps(t);
            let (x, y) = (z[2 * (t - 1)], z[2 * (t - 1) + 1]);
            z.extend([x + d[0], y + d[1]]);
        }
        z
    };
    let lim = (0.9, 0.4);
    // Straight at constant speed: a pass, but not with a speed change asked for.
    let line = series(&|_| [0.1, 0.0]);
    assert!(passes_smoothly(&line, 2, 10, 3, lim, None));
    assert!(!passes_smoothly(&line, 2, 10, 3, lim, Some(1.2)));
    // Speeding up ×2 at step 11 on the same line: a pass, with or without it.
    let faster = series(&|t| [if t > 10 { 0.2 } else { 0.1 }, 0.0]);
    assert!(passes_smoothly(&faster, 2, 10, 3, lim, None));
    assert!(passes_smoothly(&faster, 2, 10, 3, lim, Some(1.2)));
    // A right angle at step 10: a turn.
    let corner = series(&|t| if t > 10 { [0.0, 0.1] } else { [0.1, 0.0] });
    assert!(!passes_smoothly(&corner, 2, 10, 3, lim, None));
    // Nearly stopping at step 10 (step share 0.05): an arrival.
    let stop = series(&|t| [if t == 10 { 0.005 } else { 0.1 }, 0.0]);
    assert!(!passes_smoothly(&stop, 2, 10, 3, lim, None));
    // Within `m` steps of an end: no verdict.
    assert!(!passes_smoothly(&line, 2, 3, 3, lim, None));
    assert!(!passes_smoothly(&line, 2, 17, 3, lim, None));
}

#[test]
fn a_boundary_passed_without_slowing_or_turning_is_merged() {
    // Only the smooth-pass test may merge: the disagreement bound is
    // tiny, the fixed-point merge and the union test are off.
    let seg = TscSegmenter::new(SegmentParams {
        window: 2,
        merge_threshold: 1e-12,
        merge_fixed_point: None,
        merge_union: None,
        merge_union_each: None,
        ..SegmentParams::default()
    })
    .unwrap();
    // 50 states; the second leg from state 25 on. `turn`: the second
    // leg goes along y instead of x; the speed doubles either way.
    let path = |turn: bool, shift: f64| -> Vec<f64> {
        let mut z = vec![shift, 0.0];
        for t in 1..50 {
            let (x, y) = (z[2 * (t - 1)], z[2 * (t - 1) + 1]);
            let (dx, dy) = match (t <= 25, turn) {
                (true, _) => (0.02, 0.0),
                (false, false) => (0.04, 0.0),
                (false, true) => (0.0, 0.04),
            };
            z.extend([x + dx, y + dy]);
        }
        z
    };
    // Window k is the step pair (k, k + 1); the boundary at step 25.
    let labels0: Vec<usize> = (0..49).map(|k| usize::from(k >= 25)).collect();
    let merges = |turn: bool, demos: usize| {
        let z: Vec<Vec<f64>> = (0..demos).map(|d| path(turn, 0.1 * d as f64)).collect();
        let mut labels = vec![labels0.clone(); demos];
        seg.merge(&mut labels, &z, (&z, None, true), 2)
    };
    assert_eq!(
        merges(false, 3),
        1,
        "a speed change on one line is one segment"
    );
    assert_eq!(merges(true, 3), 0, "a turn is a boundary");
    // One place is one observation: not enough.
    assert_eq!(merges(false, 1), 0);
    // Off on lattice states (the caller says so).
    let z: Vec<Vec<f64>> = (0..3).map(|d| path(false, 0.1 * d as f64)).collect();
    let mut labels = vec![labels0.clone(); 3];
    assert_eq!(seg.merge(&mut labels, &z, (&z, None, false), 2), 0);
}

#[test]
fn a_boundary_moves_to_where_the_two_laws_fit_best() {
    // One column: a decay towards 0 (Δz = −0.5 z), then from step 12 a
    // constant climb (Δz = +0.3). Windows of 2 states ending at t.
    let mut z = vec![8.0];
    for t in 1..24 {
        let prev: f64 = z[t - 1];
        z.push(if t <= 12 {
            prev - 0.5 * prev
        } else {
            prev + 0.3
        });
    }
    let seg = TscSegmenter::new(SegmentParams {
        window: 2,
        ..SegmentParams::default()
    })
    .unwrap();
    // 23 windows (k = 0..22, window k is the step pair (k, k + 1)).
    // The true boundary is after window 11 (the last decay step 11 → 12).
    // Put it three windows early, then three late, but keep six of each
    // run on its own side so each law is fitted on its own steps.
    for (given, want) in [(8usize, 11usize), (14, 11), (11, 11)] {
        let mut labels = vec![
            (0..23)
                .map(|k| if k <= given { 0 } else { 1 })
                .collect::<Vec<_>>(),
        ];
        // The fitted laws see the mislabelled steps too; with m = 4 the
        // boundary reaches the true one.
        let moved = seg.refine_boundaries(&mut labels, std::slice::from_ref(&z), 1, 4);
        let b = labels[0].iter().position(|&c| c == 1).unwrap() - 1;
        assert_eq!(b, want, "from {given}: {:?}", labels[0]);
        assert_eq!(moved, usize::from(given != want));
    }
    // m = 1 moves it by one window at most.
    let mut labels = vec![
        (0..23)
            .map(|k| if k <= 8 { 0 } else { 1 })
            .collect::<Vec<_>>(),
    ];
    seg.refine_boundaries(&mut labels, std::slice::from_ref(&z), 1, 1);
    assert_eq!(labels[0].iter().position(|&c| c == 1).unwrap() - 1, 9);
    // One cluster only: nothing to move.
    let mut one = vec![vec![3; 23]];
    assert_eq!(
        seg.refine_boundaries(&mut one, std::slice::from_ref(&z), 1, 4),
        0
    );
}

#[test]
fn the_chi2_quantile_matches_tables() {
    // Tabulated χ² quantiles (ν, normal deviate of the level, value);
    // Wilson–Hilferty is within 1% from ν = 6 on.
    for (nu, z, want) in [
        (6.0, 3.090_232, 22.458),
        (10.0, 1.644_854, 18.307),
        (20.0, 2.326_348, 37.566),
        (60.0, 3.090_232, 99.607),
    ] {
        let got = super::chi2_quantile(nu, z);
        assert!((got / want - 1.0).abs() < 0.01, "ν {nu}: {got} vs {want}");
    }
    // Against the exact quantile of swirl-core, at the levels 0.99 and
    // 0.999, over the degrees of freedom the test meets.
    for k in [6usize, 12, 20, 60, 200, 1000] {
        for (z, p) in [(2.326_348, 0.99), (3.090_232, 0.999)] {
            let exact = swirl_core::stats::chi2_quantile(p, k);
            let got = super::chi2_quantile(k as f64, z);
            assert!(
                (got / exact - 1.0).abs() < 0.01,
                "k {k}, p {p}: {got} vs {exact}"
            );
        }
    }
}

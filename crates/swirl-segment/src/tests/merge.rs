use super::*;

#[test]
fn the_moving_average_is_centred_and_cut_at_the_ends() {
    // Two columns: t and t².
    let z: Vec<f64> = (0..6).flat_map(|t| [t as f64, (t * t) as f64]).collect();
    let m = moving_average(&z, 2, 3);
    // Interior: the mean of t−1, t, t+1 (exact for a line; t² gains 2/3).
    for t in 1..5 {
        assert!((m[t * 2] - t as f64).abs() < 1e-12);
        assert!((m[t * 2 + 1] - ((t * t) as f64 + 2.0 / 3.0)).abs() < 1e-12);
    }
    // Ends: the two steps that exist.
    assert!((m[0] - 0.5).abs() < 1e-12 && (m[1] - 0.5).abs() < 1e-12);
    assert!((m[10] - 4.5).abs() < 1e-12 && (m[11] - 20.5).abs() < 1e-12);
    assert_eq!(moving_average(&[], 2, 3), Vec::<f64>::new());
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
    // Straight at constant speed: a pass.
    let line = series(&|_| [0.1, 0.0]);
    assert!(passes_smoothly(&line, 2, 10, 3, lim));
    // Speeding up ×2 at step 11 on the same line: a pass.
    let faster = series(&|t| [if t > 10 { 0.2 } else { 0.1 }, 0.0]);
    assert!(passes_smoothly(&faster, 2, 10, 3, lim));
    // A right angle at step 10: a turn.
    let corner = series(&|t| if t > 10 { [0.0, 0.1] } else { [0.1, 0.0] });
    assert!(!passes_smoothly(&corner, 2, 10, 3, lim));
    // Nearly stopping at step 10 (step share 0.05): an arrival.
    let stop = series(&|t| [if t == 10 { 0.005 } else { 0.1 }, 0.0]);
    assert!(!passes_smoothly(&stop, 2, 10, 3, lim));
    // Within `m` steps of an end: no verdict.
    assert!(!passes_smoothly(&line, 2, 3, 3, lim));
    assert!(!passes_smoothly(&line, 2, 17, 3, lim));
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

use super::*;

#[test]
fn the_union_test_per_demonstration_tells_one_law_from_two() {
    // Five demonstrations in the plane, each turning about the origin
    // at its own rate (one law per demonstration, different across
    // them), labelled in two halves. With `two`, the second half turns
    // the other way: an S-curve, a second law in every demonstration.
    let run = |two: bool, seed: u64| {
        let mut rng = swirl_core::seed::rng(seed);
        let mut noise =
            || -> f64 { rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng) };
        let (mut zs, mut labels) = (Vec::new(), Vec::new());
        for d in 0..5 {
            let w0 = 0.08 + 0.02 * d as f64;
            let (mut x, mut y) = (1.0, 0.0);
            let mut z = vec![x, y];
            for t in 1..60 {
                let w = if two && t > 30 { -w0 } else { w0 };
                let (c, s) = (w.cos(), w.sin());
                (x, y) = (
                    c * x - s * y + 0.01 * noise(),
                    s * x + c * y + 0.01 * noise(),
                );
                z.extend([x, y]);
            }
            zs.push(z);
            // Window k (2 states) is the step pair (k, k + 1).
            labels.push((0..59).map(|k| usize::from(k >= 30)).collect::<Vec<_>>());
        }
        super::union_each_apart(&labels, &zs, 2, 1, (0, 1), 4.0, 1)
    };
    for seed in 0..10 {
        assert!(
            !run(false, seed),
            "one law per demonstration split (seed {seed})"
        );
        assert!(run(true, seed), "two laws merged (seed {seed})");
    }
    // Too few steps in a cluster: no verdict, the pair is judged as before.
    let z = vec![vec![0.0; 2 * 12]];
    let labels = vec![(0..11).map(|k| usize::from(k >= 8)).collect::<Vec<_>>()];
    assert!(!super::union_each_apart(&labels, &z, 2, 1, (0, 1), 4.0, 1));
}

#[test]
fn the_turning_part_of_a_law_is_its_antisymmetric_jacobian() {
    // β rows: inputs z0, z1, constant; columns: Δz0, Δz1 (J[j][i] = β[i][j]).
    // A pure rotation by ω: Δz0 = −ω z1, Δz1 = ω z0.
    let w = 0.1;
    let ccw = [0.0, w, -w, 0.0, 0.0, 0.0];
    let (s, share) = turning(&ccw, 2).unwrap();
    assert_eq!(s.len(), 1);
    assert!((s[0] - w).abs() < 1e-12, "S[1][0] = {}", s[0]);
    assert!((share - 1.0).abs() < 1e-12);
    // A straight approach, Δz = −g (z − c): symmetric, no turning part.
    let g = 0.3;
    let approach = [-g, 0.0, 0.0, -g, 0.5, -0.2];
    let (s, share) = turning(&approach, 2).unwrap();
    assert_eq!(s, vec![0.0]);
    assert_eq!(share, 0.0);
    // Half rotation, half contraction: ‖S‖ = √2 ω, ‖J‖ = 2 ω.
    let mixed = [-w, w, -w, -w, 0.0, 0.0];
    let (_, share) = turning(&mixed, 2).unwrap();
    assert!((share - 0.5f64.sqrt()).abs() < 1e-12);
    assert!(turning(&[0.0; 6], 2).is_none());
    assert!(turning(&[1.0], 2).is_none());
    // One dimension: no turning part at all.
    assert_eq!(turning(&[-0.2, 0.1], 1), Some((vec![], 0.0)));
    // Opposite senses: an S-curve; the same sense: not.
    let cw = [0.0, -w, w, 0.0, 1.0, 1.0];
    assert!(opposite_turns(&ccw, &cw, 2, 0.5));
    assert!(!opposite_turns(&ccw, &ccw, 2, 0.5));
    assert!(!opposite_turns(&ccw, &approach, 2, 0.0));
    // A turn below the share does not count.
    assert!(!opposite_turns(&mixed, &cw, 2, 0.8));
    assert!(opposite_turns(&mixed, &cw, 2, 0.7));
}

#[test]
fn the_one_dimensional_prior_applies_to_one_kept_column_only() {
    let prm = SegmentParams::default();
    assert_eq!(prm.transition_prior_sd_1d, Some(0.3));
    assert_eq!(transition_sd(&prm, 1), 0.3);
    assert_eq!(transition_sd(&prm, 2), prm.transition_prior_sd);
    assert_eq!(transition_sd(&prm, 0), prm.transition_prior_sd);
    let off = SegmentParams {
        transition_prior_sd_1d: None,
        ..prm
    };
    assert_eq!(transition_sd(&off, 1), off.transition_prior_sd);
    assert_eq!(SegmentParams::plain().transition_prior_sd_1d, None);
    for bad in [0.0, -0.1, f64::NAN] {
        let p = SegmentParams {
            transition_prior_sd_1d: Some(bad),
            ..SegmentParams::default()
        };
        assert!(TscSegmenter::new(p).is_err(), "{bad}");
    }
    for wide in [(0.0, 7), (1.0, 4), (1.0, 1)] {
        let p = SegmentParams {
            denoise_wide: Some(wide),
            ..SegmentParams::default()
        };
        assert!(TscSegmenter::new(p).is_err(), "{wide:?}");
    }
    for (ratio, width) in [(0.0, 3), (0.8, 1), (0.8, 4), (f64::NAN, 3)] {
        let p = SegmentParams {
            denoise_ratio: Some(ratio),
            denoise_width: width,
            ..SegmentParams::default()
        };
        assert!(TscSegmenter::new(p).is_err(), "{ratio}, {width}");
    }
    assert!(
        TscSegmenter::new(SegmentParams {
            denoise_ratio: None,
            denoise_width: 4,
            ..SegmentParams::default()
        })
        .is_ok(),
        "the width is checked only when the smoothing is on"
    );
}

#[test]
fn the_fixed_point_of_a_law_is_where_it_leads() {
    // Δz = A (z − g) with A = −0.2 I plus a rotation: b = −A g.
    let g = [0.4, -0.3];
    let a = [[-0.2, 0.05], [-0.05, -0.2]];
    // β rows: β[i][j] = A[j][i], last row b.
    let b: Vec<f64> = (0..2).map(|j| -(a[j][0] * g[0] + a[j][1] * g[1])).collect();
    let beta = vec![a[0][0], a[1][0], a[0][1], a[1][1], b[0], b[1]];
    let z = fixed_point(&beta, 2).unwrap();
    assert!(
        (z[0] - g[0]).abs() < 1e-12 && (z[1] - g[1]).abs() < 1e-12,
        "{z:?}"
    );
    // A constant drift (A = 0) has none; nor has a point far away.
    assert!(fixed_point(&[0.0, 0.0, 0.0, 0.0, 0.1, 0.0], 2).is_none());
    assert!(fixed_point(&[-1e-3, 0.0, 0.0, -1e-3, 1.0, 1.0], 2).is_none());
    // Bad input.
    assert!(fixed_point(&[1.0], 2).is_none());
    assert!(fixed_point(&[], 0).is_none());
    assert!(fixed_point(&[f64::NAN, 0.0], 1).is_none());
}

#[test]
fn the_damped_fixed_point_matches_its_closed_form() {
    let close = |u: &[f64], v: &[f64]| u.iter().zip(v).all(|(a, b)| (a - b).abs() < 1e-12);
    // A = −k I, b = k g: r = A μ + b = k (g − μ), AᵀA + λ k² I = k² (1 + λ) I,
    // so the damped point is μ + (g − μ) / (1 + λ).
    let (k, g, mu, lambda) = (0.2, [0.4, -0.3], [1.0, 0.5], 0.1);
    let beta = vec![-k, 0.0, 0.0, -k, k * g[0], k * g[1]];
    let want: Vec<f64> = (0..2)
        .map(|j| mu[j] + (g[j] - mu[j]) / (1.0 + lambda))
        .collect();
    let z = damped_fixed_point(&beta, 2, &mu, lambda).unwrap();
    assert!(close(&z, &want), "{z:?} vs {want:?}");
    // The exact fixed point is the limit as λ → 0.
    let z0 = damped_fixed_point(&beta, 2, &mu, 1e-14).unwrap();
    assert!(close(&z0, &fixed_point(&beta, 2).unwrap()), "{z0:?}");
    // A straight reach along the first axis: A = diag(−k, 0), b = (k g₀, 0).
    // No exact fixed point; the damped one leads along the reach and
    // stays at the states' mean across it.
    let beta = vec![-k, 0.0, 0.0, 0.0, k * g[0], 0.0];
    assert!(fixed_point(&beta, 2).is_none());
    let z = damped_fixed_point(&beta, 2, &mu, lambda).unwrap();
    let want = [mu[0] + (g[0] - mu[0]) / (1.0 + lambda), mu[1]];
    assert!(close(&z, &want), "{z:?} vs {want:?}");
    // A zero law, a point out of range, bad input.
    assert!(damped_fixed_point(&[0.0; 6], 2, &mu, lambda).is_none());
    let far = vec![-k, 0.0, 0.0, -k, k * 50.0, 0.0];
    assert!(damped_fixed_point(&far, 2, &[0.0, 0.0], 1e-6).is_none());
    assert!(damped_fixed_point(&beta, 2, &[0.0], lambda).is_none());
    assert!(damped_fixed_point(&[], 0, &[], lambda).is_none());
}

#[test]
fn exact_repeats_are_stripped_at_both_ends() {
    let rows = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0];
    let d = swirl_core::Trajectory::from_rows(1, rows.to_vec(), None).unwrap();
    assert_eq!(exact_hold(&d, 2), (2, 5));
    let flat = swirl_core::Trajectory::from_rows(1, vec![1.0; 5], None).unwrap();
    assert_eq!(exact_hold(&flat, 2), (0, 4));
}

//! Tests of the DP-GMM.
use super::*;
use rand_distr::{Distribution, StandardNormal};

fn mixture(centers: &[[f64; 2]], per: usize, sd: f64, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let mut rng = swirl_core::seed::rng(seed);
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (c, m) in centers.iter().enumerate() {
        for _ in 0..per {
            for j in 0..2 {
                let z: f64 = StandardNormal.sample(&mut rng);
                x.push(m[j] + sd * z);
            }
            y.push(c);
        }
    }
    (x, y)
}

const ELBO_TOL: f64 = 1e-8;

fn assert_monotone(elbo: &[f64]) {
    for w in elbo.windows(2) {
        assert!(
            w[1] >= w[0] - ELBO_TOL * w[0].abs().max(1.0),
            "ELBO decreased: {} -> {}",
            w[0],
            w[1]
        );
    }
}

#[test]
fn elbo_never_decreases_full_and_spherical() {
    for cov in [CovarianceType::Full, CovarianceType::Spherical] {
        for seed in 0..6 {
            let (x, _) = mixture(&[[0.0, 0.0], [3.0, 1.0], [-2.0, 4.0]], 40, 0.7, seed);
            let fit = DpGmm::new(DpGmmParams {
                covariance: cov,
                seed,
                tol: 1e-12,
                max_iter: 200,
                ..Default::default()
            })
            .unwrap()
            .fit(&x, 2)
            .unwrap();
            assert!(fit.elbo.len() > 3);
            assert_monotone(&fit.elbo);
        }
    }
}

#[test]
fn elbo_never_decreases_with_fixed_concentration_and_reference_dof() {
    let (x, _) = mixture(&[[0.0, 0.0], [2.0, 0.0]], 30, 1.0, 3);
    for dof in [None, Some(5.0)] {
        let fit = DpGmm::new(DpGmmParams {
            estimate_concentration: false,
            concentration: 0.3,
            dof,
            tol: 1e-12,
            ..Default::default()
        })
        .unwrap()
        .fit(&x, 2)
        .unwrap();
        assert_monotone(&fit.elbo);
    }
}

#[test]
fn separated_mixtures_are_recovered() {
    for seed in 0..5 {
        let (x, y) = mixture(
            &[[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]],
            50,
            1.0,
            seed,
        );
        let fit = DpGmm::new(DpGmmParams {
            seed,
            ..Default::default()
        })
        .unwrap()
        .fit(&x, 2)
        .unwrap();
        let ari = adjusted_rand_index(&fit.labels, &y);
        assert!(ari >= 0.95, "seed {seed}: ARI {ari}");
        assert_eq!(fit.effective_components, 4, "seed {seed}");
        let w: f64 = fit.weights.iter().sum();
        assert!((w - 1.0).abs() < 1e-9);
    }
}

#[test]
fn shift_moves_means_only() {
    let (x, _) = mixture(&[[0.0, 0.0], [5.0, 2.0]], 40, 0.8, 11);
    let shift = [123.0, -45.5];
    let xs: Vec<f64> = x
        .chunks_exact(2)
        .flat_map(|r| [r[0] + shift[0], r[1] + shift[1]])
        .collect();
    let gm = DpGmm::new(DpGmmParams::default()).unwrap();
    let a = gm.fit(&x, 2).unwrap();
    let b = gm.fit(&xs, 2).unwrap();
    const TOL: f64 = 1e-6;
    assert_eq!(a.labels, b.labels);
    for (c, (ma, mb)) in a.means.chunks(2).zip(b.means.chunks(2)).enumerate() {
        for j in 0..2 {
            assert!((mb[j] - ma[j] - shift[j]).abs() < TOL, "component {c}");
        }
    }
    for (ca, cb) in a.covariances.iter().zip(&b.covariances) {
        assert!((ca - cb).abs() < TOL);
    }
    for (wa, wb) in a.weights.iter().zip(&b.weights) {
        assert!((wa - wb).abs() < TOL);
    }
    assert_eq!(a.elbo.len(), b.elbo.len());
    let (la, lb) = (a.elbo.last().unwrap(), b.elbo.last().unwrap());
    assert!((la - lb).abs() < TOL * la.abs().max(1.0));
}

#[test]
fn one_cluster_gives_one_effective_component() {
    let (x, _) = mixture(&[[1.0, 1.0]], 200, 1.0, 2);
    let fit = DpGmm::new(DpGmmParams::default())
        .unwrap()
        .fit(&x, 2)
        .unwrap();
    assert_eq!(fit.effective_components, 1, "{:?}", fit.counts);
}

#[test]
fn tiny_inputs_work() {
    let fit = DpGmm::new(DpGmmParams::default())
        .unwrap()
        .fit(&[1.0], 1)
        .unwrap();
    assert_eq!(fit.labels, vec![0]);
    let fit = DpGmm::new(DpGmmParams::default())
        .unwrap()
        .fit(&[1.0, 1.0, 1.0], 1)
        .unwrap();
    assert_eq!(fit.effective_components, 1);
    assert!(
        DpGmm::new(DpGmmParams::default())
            .unwrap()
            .fit(&[f64::NAN], 1)
            .is_err()
    );
}

#[test]
fn lane_quadratic_form_is_bit_identical_to_the_scalar_form() {
    let mut rng = swirl_core::seed::rng(5);
    // Normal values, with signed zeros mixed in (the accumulators'
    // start differs from `0 + product` only in the sign of zeros).
    let draw = |rng: &mut swirl_core::seed::Rng| -> f64 {
        let z: f64 = StandardNormal.sample(rng);
        match rng.random_range(0..6) {
            0 => 0.0,
            1 => -0.0,
            _ => z,
        }
    };
    for d in 1..=13 {
        for _ in 0..20 {
            let linv: Vec<f64> = (0..d * d)
                .map(|i| if i % d <= i / d { draw(&mut rng) } else { 0.0 })
                .collect();
            let x: Vec<[f64; LANES]> = (0..d)
                .map(|_| std::array::from_fn(|_| draw(&mut rng)))
                .collect();
            let q = tri_norm_sq_lanes(&linv, &x, d);
            for l in 0..LANES {
                let xl: Vec<f64> = x.iter().map(|v| v[l]).collect();
                let mut want = 0.0;
                for a in 0..d {
                    let y = dot(&linv[a * d..a * d + a + 1], &xl[..=a]);
                    want += y * y;
                }
                assert_eq!(q[l].to_bits(), want.to_bits(), "d = {d}, lane {l}");
            }
        }
    }
}

#[test]
fn parallel_e_step_is_bit_identical_for_any_thread_count() {
    // Enough points for several chunks, with a last partial one.
    let centers = [[0.0, 0.0], [6.0, 0.0], [0.0, 6.0], [6.0, 6.0]];
    let (x, _) = mixture(&centers, 700, 1.0, 11);
    let gm = DpGmm::new(DpGmmParams {
        truncation: 8,
        ..Default::default()
    })
    .unwrap();
    let bits = |f: &DpGmmFit| -> Vec<u64> {
        f.responsibilities
            .iter()
            .chain(&f.means)
            .chain(&f.covariances)
            .chain(&f.weights)
            .chain(&f.elbo)
            .map(|v| v.to_bits())
            .collect()
    };
    let sequential = gm.fit_with(&x, 2, usize::MAX).unwrap();
    assert!(sequential.elbo.len() > 2);
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let par = pool.install(|| gm.fit_with(&x, 2, 0).unwrap());
        assert_eq!(bits(&par), bits(&sequential), "{threads} threads");
        assert_eq!(par.labels, sequential.labels);
    }
}

#[test]
fn exp_is_zero_below_the_normal_range_and_close_to_std_above() {
    for x in [
        EXP_UNDERFLOW - 1e-9,
        -745.0,
        -800.0,
        -1e300,
        f64::NEG_INFINITY,
    ] {
        assert_eq!(exp_or_zero(x), 0.0, "{x}");
    }
    // Relative tolerance 1e-14 (that of `exp_nonpositive`).
    for i in 0..=70_800 {
        let x = -(i as f64) * 1e-2;
        let (a, b) = (exp_or_zero(x), x.exp());
        assert!(((a - b) / b).abs() < 1e-14, "{x}: {a} vs {b}");
    }
    assert_eq!(exp_or_zero(0.0), 1.0);
}

#[test]
fn lane_blocks_transpose_and_pad() {
    let data: Vec<f64> = (0..10).map(|v| v as f64).collect(); // 5 points × 2
    let b = lane_blocks(&data, 2);
    assert_eq!(b.len(), 2 * 2 * LANES);
    // Block 0, coordinate 1, lane 2 is point 2's second coordinate.
    assert_eq!(b[LANES + 2], 5.0);
    // Block 1 holds point 4 and copies of it.
    assert_eq!(&b[2 * LANES..3 * LANES], &[8.0; LANES]);
    assert_eq!(&b[3 * LANES..4 * LANES], &[9.0; LANES]);
}

#[test]
fn ari_closed_forms() {
    assert_eq!(adjusted_rand_index(&[0, 0, 1, 1], &[1, 1, 0, 0]), 1.0);
    // Known value: sklearn adjusted_rand_score([0,0,1,1],[0,0,1,2]) = 0.5714285714
    let v = adjusted_rand_index(&[0, 0, 1, 1], &[0, 0, 1, 2]);
    assert!((v - 0.571_428_571_428_571_4).abs() < 1e-12);
}

#[test]
fn validation_rejects_bad_params() {
    assert!(
        DpGmm::new(DpGmmParams {
            truncation: 0,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        DpGmm::new(DpGmmParams {
            concentration: -1.0,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        DpGmm::new(DpGmmParams {
            tol: f64::NAN,
            ..Default::default()
        })
        .is_err()
    );
    let gm = DpGmm::new(DpGmmParams {
        dof: Some(0.5),
        ..Default::default()
    })
    .unwrap();
    assert!(gm.fit(&[0.0, 1.0, 2.0, 3.0], 2).is_err());
}

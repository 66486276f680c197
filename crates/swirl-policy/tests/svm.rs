//! The SVM baseline against closed forms, brute force and duality.
use rand::RngExt;
use swirl_core::{Trajectory, as_dyn, seed};
use swirl_policy::{Kernel, Multiclass, SvmLearner, SvmModel, SvmParams, fit_svm};

fn params(kernel: Kernel, multiclass: Multiclass, c: f64) -> SvmParams {
    SvmParams {
        kernel,
        multiclass,
        c,
        standardize: false,
        tol: 1e-8,
        max_epochs: 100_000,
        ..SvmParams::default()
    }
}

/// Linear weights `(w, b)` of class `m` of a 1-D model.
fn wb(model: &SvmModel, m: usize) -> (f64, f64) {
    match model {
        SvmModel::Linear { weights } => (weights[2 * m], weights[2 * m + 1]),
        _ => panic!("linear model expected"),
    }
}

/// Two points x = ±1 with labels ±1, bias regularized: by symmetry b = 0 and
/// the primal is ½w² + 2C·max(0, 1 − w), minimized at w = min(1, 2C).
#[test]
fn binary_closed_form_on_two_points() {
    const TOL: f64 = 1e-6;
    for c in [0.1, 0.25, 0.4, 1.0, 10.0] {
        let fit = fit_svm(
            &[1.0, -1.0],
            1,
            &[1, 0],
            &params(Kernel::Linear, Multiclass::OneVsRest, c),
            1,
        )
        .unwrap();
        // Class 1 ("+1" is action 1) is the second class.
        let (w, b) = wb(&fit.policy.model, 1);
        let want = (2.0 * c).min(1.0);
        assert!(
            (w - want).abs() < TOL && b.abs() < TOL,
            "C = {c}: w = {w}, b = {b}, want {want}"
        );
        assert!(
            (fit.primal - fit.dual).abs() < 1e-6,
            "gap {} vs {}",
            fit.primal,
            fit.dual
        );
    }
}

/// Brute force over a fine (w, b) grid of the one-vs-rest primal on tiny
/// non-separable 1-D sets: the solver's objective is within the grid's
/// resolution of the grid minimum, never below it by more than rounding.
#[test]
fn binary_matches_brute_force_on_non_separable_sets() {
    let sets: [(&[f64], &[usize]); 3] = [
        (&[-2.0, -1.0, 0.5, 1.0, 2.0, -0.3], &[0, 0, 0, 1, 1, 1]),
        (&[0.0, 1.0, 2.0, 3.0, 1.5], &[1, 0, 1, 0, 0]),
        (&[-1.0, 1.0, 1.0, -1.0], &[0, 1, 0, 1]),
    ];
    for (x, y) in sets {
        for c in [0.3, 1.0, 5.0] {
            let fit = fit_svm(
                x,
                1,
                y,
                &params(Kernel::Linear, Multiclass::OneVsRest, c),
                3,
            )
            .unwrap();
            let primal = |w: f64, b: f64| {
                0.5 * (w * w + b * b)
                    + c * x
                        .iter()
                        .zip(y)
                        .map(|(&xi, &yi)| {
                            let s = if yi == 1 { 1.0 } else { -1.0 };
                            (1.0 - s * (w * xi + b)).max(0.0)
                        })
                        .sum::<f64>()
            };
            let mut best = f64::INFINITY;
            let n = 1200;
            for i in 0..=n {
                for j in 0..=n {
                    let w = -6.0 + 12.0 * i as f64 / n as f64;
                    let b = -6.0 + 12.0 * j as f64 / n as f64;
                    best = best.min(primal(w, b));
                }
            }
            let (w, b) = wb(&fit.policy.model, 1);
            let got = primal(w, b);
            // Grid step 0.01: the grid minimum is within ~C·n·0.01 of the true one.
            let slack = c * x.len() as f64 * 0.01 + 1e-3;
            assert!(got <= best + 1e-9, "C {c}: solver {got} above grid {best}");
            assert!(
                got >= best - slack,
                "C {c}: solver {got} far below grid {best}"
            );
            // Class 0's binary problem is the mirror image: w₀ = −w₁, b₀ = −b₁.
            let (w0, b0) = wb(&fit.policy.model, 0);
            assert!((w0 + w).abs() < 1e-5 && (b0 + b).abs() < 1e-5);
        }
    }
}

/// Crammer–Singer (linear and Gaussian kernel): zero duality gap at the
/// solution certifies optimality (primal of the returned weights equals
/// the dual of the returned multipliers), on random non-separable 3-class
/// sets; and on 3 well-separated 1-D clusters every point is classified.
#[test]
fn crammer_singer_has_zero_duality_gap() {
    let mut rng = seed::rng(4);
    for kernel in [Kernel::Linear, Kernel::Rbf { gamma: Some(0.7) }] {
        for trial in 0..3 {
            let n = 30;
            let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let y: Vec<usize> = (0..n).map(|i| (i + trial) % 3).collect();
            let fit = fit_svm(
                &x,
                2,
                &y,
                &params(kernel, Multiclass::CrammerSinger, 0.5),
                trial as u64,
            )
            .unwrap();
            let gap = fit.primal - fit.dual;
            assert!(gap >= -1e-6, "{kernel:?}: negative gap {gap}");
            assert!(
                gap < 1e-4 * (1.0 + fit.primal.abs()),
                "{kernel:?}: gap {gap} (primal {})",
                fit.primal
            );
        }
    }
    let x = [-5.0, -4.5, -4.0, 0.0, 0.3, -0.3, 4.0, 4.5, 5.0];
    let y = [0, 0, 0, 1, 1, 1, 2, 2, 2];
    for kernel in [Kernel::Linear, Kernel::Rbf { gamma: None }] {
        for mc in [Multiclass::CrammerSinger, Multiclass::OneVsRest] {
            let fit = fit_svm(&x, 1, &y, &params(kernel, mc, 10.0), 0).unwrap();
            if !(kernel == Kernel::Linear && mc == Multiclass::OneVsRest) {
                // (A linear one-vs-rest cannot isolate the middle class.)
                assert_eq!(fit.train_accuracy, 1.0, "{kernel:?} {mc:?}");
            }
        }
    }
}

/// One-vs-rest with the Gaussian kernel: zero duality gap per binary problem.
#[test]
fn kernel_one_vs_rest_has_zero_duality_gap() {
    let mut rng = seed::rng(9);
    let n = 40;
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y: Vec<usize> = (0..n)
        .map(|i| usize::from(x[2 * i] * x[2 * i + 1] > 0.0) + 2 * usize::from(i % 7 == 0))
        .collect();
    let fit = fit_svm(
        &x,
        2,
        &y,
        &params(Kernel::Rbf { gamma: Some(2.0) }, Multiclass::OneVsRest, 1.0),
        2,
    )
    .unwrap();
    let gap = fit.primal - fit.dual;
    assert!(gap >= -1e-6 && gap < 1e-4 * (1.0 + fit.primal), "gap {gap}");
}

/// ≥ 95% training accuracy on linearly separable demonstrations: 4 actions
/// decided by which quadrant-like wedge of a 3-D state the point lies in
/// (action = argmax of 4 fixed linear functions, margin ≥ 0.2), for both
/// multi-class schemes and with standardization on.
#[test]
fn linearly_separable_demonstrations_are_learned() {
    let mut rng = seed::rng(1);
    let dirs = [
        [1.0, 0.2, 0.0],
        [-1.0, 0.3, 0.1],
        [0.1, 1.0, -0.5],
        [0.0, -1.0, 0.7],
    ];
    let score = |s: &[f64], a: usize| dirs[a].iter().zip(s).map(|(d, x)| d * x).sum::<f64>();
    let mut demos = vec![];
    for _ in 0..5 {
        let mut data = vec![];
        let mut acts = vec![];
        while acts.len() < 80 {
            let s: Vec<f64> = (0..3).map(|_| rng.random_range(-3.0..3.0)).collect();
            let mut sc: Vec<(f64, usize)> = (0..4).map(|a| (score(&s, a), a)).collect();
            sc.sort_by(|u, v| v.0.total_cmp(&u.0));
            if sc[0].0 - sc[1].0 < 0.2 {
                continue;
            }
            data.extend(s.iter().map(|v| v * 10.0 + 5.0));
            acts.push(sc[0].1);
        }
        demos.push(Trajectory::from_rows(3, data, Some(acts)).unwrap());
    }
    let d = as_dyn(&demos);
    let (x, y) = SvmLearner::pairs(&d, 3, 4).unwrap();
    for mc in [Multiclass::CrammerSinger, Multiclass::OneVsRest] {
        let p = SvmParams {
            multiclass: mc,
            c: 100.0,
            ..SvmParams::default()
        };
        let fit = fit_svm(&x, 3, &y, &p, 5).unwrap();
        assert!(
            fit.train_accuracy >= 0.95,
            "{mc:?}: accuracy {}",
            fit.train_accuracy
        );
    }
}

/// Demonstrations without actions give one clear error naming the source.
#[test]
fn demonstrations_without_actions_are_rejected() {
    let t = Trajectory::from_rows(2, vec![0.0, 1.0, 2.0, 3.0], None)
        .unwrap()
        .with_source("demo3.csv");
    let err = SvmLearner::pairs(&as_dyn(&[t]), 2, 4)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("demo3.csv: step 0 has no action"), "{err}");
    let t = Trajectory::from_rows(2, vec![0.0, 1.0], Some(vec![7])).unwrap();
    let err = SvmLearner::pairs(&as_dyn(&[t]), 2, 4)
        .unwrap_err()
        .to_string();
    assert!(err.contains("action 7"), "{err}");
}

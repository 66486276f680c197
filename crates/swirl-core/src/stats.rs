//! Statistics helpers shared by the phases: means and covariances, a guarded
//! log-sum-exp, special functions and the chi-square quantile used for
//! region membership.
//!
//! Special functions are checked against closed forms in the tests
//! (Γ(n) = (n−1)!, ψ(1) = −γ, chi-square with 2 degrees of freedom has the
//! closed-form quantile −2 ln(1−p)) to `1e-10`.

/// Mean of `n` row-major rows of dimension `d`.
pub fn mean(rows: &[f64], d: usize) -> Vec<f64> {
    let n = rows.len() / d.max(1);
    let mut m = vec![0.0; d];
    for r in rows.chunks_exact(d) {
        for (a, b) in m.iter_mut().zip(r) {
            *a += b;
        }
    }
    if n > 0 {
        m.iter_mut().for_each(|v| *v /= n as f64);
    }
    m
}

/// Maximum-likelihood covariance (divides by `n`) of row-major rows, as a
/// row-major `d × d` matrix. Returns zeros for fewer than one row.
pub fn covariance(rows: &[f64], d: usize) -> Vec<f64> {
    let n = rows.len() / d.max(1);
    let m = mean(rows, d);
    let mut c = vec![0.0; d * d];
    for r in rows.chunks_exact(d) {
        for i in 0..d {
            let di = r[i] - m[i];
            for j in 0..=i {
                c[i * d + j] += di * (r[j] - m[j]);
            }
        }
    }
    for i in 0..d {
        for j in 0..=i {
            let v = if n > 0 { c[i * d + j] / n as f64 } else { 0.0 };
            c[i * d + j] = v;
            c[j * d + i] = v;
        }
    }
    c
}

/// `ln Σ exp(xᵢ)`, guarded: subtracts the maximum first, returns −∞ for an
/// empty slice or all −∞, and propagates NaN.
pub fn log_sum_exp(xs: &[f64]) -> f64 {
    let m = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return if xs.iter().any(|x| x.is_nan()) {
            f64::NAN
        } else {
            f64::NEG_INFINITY
        };
    }
    if !m.is_finite() {
        return m;
    }
    m + xs.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error < 1e-13).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Digamma ψ(x) for `x > 0` (recurrence to x ≥ 10, then the asymptotic series).
pub fn digamma(mut x: f64) -> f64 {
    let mut r = 0.0;
    while x < 10.0 {
        r -= 1.0 / x;
        x += 1.0;
    }
    let f = 1.0 / (x * x);
    r + x.ln()
        - 0.5 / x
        - f * (1.0 / 12.0 - f * (1.0 / 120.0 - f * (1.0 / 252.0 - f * (1.0 / 240.0 - f / 132.0))))
}

/// Regularized lower incomplete gamma P(a, x).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x < a + 1.0 {
        // Series.
        let mut sum = 1.0 / a;
        let mut term = sum;
        let mut n = a;
        for _ in 0..1000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() - x + a * x.ln() - ln_gamma(a)).exp()
    } else {
        // Continued fraction for Q (Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - ln_gamma(a)).exp() * h
    }
}

/// Quantile of the chi-square distribution with `k` degrees of freedom:
/// the `x` with P(χ²ₖ ≤ x) = p, found by bisection to 1e-12.
pub fn chi2_quantile(p: f64, k: usize) -> f64 {
    assert!(p > 0.0 && p < 1.0 && k > 0);
    let a = k as f64 / 2.0;
    let (mut lo, mut hi) = (0.0, (k as f64).max(1.0));
    while gamma_p(a, hi / 2.0) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gamma_p(a, mid / 2.0) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Student-t critical value t_{0.975, ν} for a 95% two-sided interval,
/// tabulated for ν ≤ 30 and the normal 1.96 beyond.
pub fn t975(nu: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if nu == 0 {
        f64::INFINITY
    } else if nu <= 30 {
        T[nu - 1]
    } else {
        1.96
    }
}

/// Mean and 95% Student-t interval `(mean, lo, hi)` of a sample.
pub fn mean_ci95(xs: &[f64]) -> (f64, f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, m, m);
    }
    let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
    let h = t975(n - 1) * (var / n as f64).sqrt();
    (m, m - h, m + h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_closed_forms() {
        let mut f = 1.0f64;
        for n in 1..15 {
            assert!((ln_gamma(n as f64) - f.ln()).abs() < 1e-10, "n={n}");
            f *= n as f64;
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        assert!((digamma(1.0) + 0.577_215_664_901_532_9).abs() < 1e-12);
        assert!((digamma(0.5) + 0.577_215_664_901_532_9 + 2.0 * 2f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn chi2_quantiles() {
        for &p in &[0.5, 0.9, 0.95, 0.99] {
            let want = -2.0 * (1.0 - p as f64).ln();
            assert!((chi2_quantile(p, 2) - want).abs() < 1e-9);
        }
        assert!((chi2_quantile(0.95, 1) - 3.841_458_820_694_124).abs() < 1e-8);
        assert!((chi2_quantile(0.95, 4) - 9.487_729_036_781_154).abs() < 1e-8);
    }

    #[test]
    fn log_sum_exp_is_guarded() {
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
        assert_eq!(
            log_sum_exp(&[f64::NEG_INFINITY, f64::NEG_INFINITY]),
            f64::NEG_INFINITY
        );
        assert!((log_sum_exp(&[1000.0, 1000.0]) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
    }

    #[test]
    fn covariance_of_known_rows() {
        let rows = [1.0, 2.0, 3.0, 6.0];
        let c = covariance(&rows, 2);
        assert_eq!(c, vec![1.0, 2.0, 2.0, 4.0]);
        assert_eq!(mean(&rows, 2), vec![2.0, 4.0]);
    }

    #[test]
    fn ci_contains_mean() {
        let (m, lo, hi) = mean_ci95(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((hi - m - 4.303 * (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(lo < m);
    }
}

//! Statistics helpers shared by the phases: means and covariances, a guarded
//! log-sum-exp, special functions and the chi-square quantile used for
//! region membership.
//!
//! The special functions (`ln_gamma`, `digamma`, `gamma_p`,
//! `chi2_quantile`, `t975`) are the `statrs` crate's, checked in the tests
//! against closed forms (Γ(n) = (n−1)!, ψ(1) = −γ, chi-square with 2 degrees
//! of freedom has the closed-form quantile −2 ln(1−p), P(1, x) = 1 − e⁻ˣ)
//! and published tables.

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

/// `exp(x)` for `x ≤ 0` (arguments below −708 give `exp(−708) ≈ 3e−308`),
/// relative error below 1e-14: `x = k ln 2 + r` with `|r| ≤ ln2/2`, a
/// degree-11 Taylor polynomial of `e^r`, and `2^k` built from its exponent
/// bits. Branch-free, so loops over many arguments vectorize (a log-sum-exp
/// only ever exponentiates `x − max ≤ 0`).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let x = x.clamp(-708.0, 0.0);
    let t = x * std::f64::consts::LOG2_E + MAGIC;
    let kf = t - MAGIC;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let mut p = 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let k = t.to_bits().wrapping_sub(MAGIC.to_bits()) as i64;
    p * f64::from_bits(((k + 1023) as u64) << 52)
}

/// `ln z` for finite `z ≥ 1` (relative error below 1e-15; `z = 2^e m` with
/// `m ∈ [√½, √2)`, then `ln m = 2 atanh((m−1)/(m+1))` by its series to the
/// 21st power). Branch-free, so loops over many values vectorize (the
/// `Σ exp(xᵢ − max)` of a log-sum-exp is at least 1).
#[inline(always)]
pub fn ln_at_least_one(z: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let bits = z.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as f64 - 1023.0;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    m = if big { 0.5 * m } else { m };
    e += if big { 1.0 } else { 0.0 };
    let u = (m - 1.0) / (m + 1.0);
    let u2 = u * u;
    let mut p = 1.0 / 21.0;
    p = p * u2 + 1.0 / 19.0;
    p = p * u2 + 1.0 / 17.0;
    p = p * u2 + 1.0 / 15.0;
    p = p * u2 + 1.0 / 13.0;
    p = p * u2 + 1.0 / 11.0;
    p = p * u2 + 1.0 / 9.0;
    p = p * u2 + 1.0 / 7.0;
    p = p * u2 + 1.0 / 5.0;
    p = p * u2 + 1.0 / 3.0;
    p = p * u2 + 1.0;
    e * LN2_HI + (2.0 * u * p + e * LN2_LO)
}

/// `ln Γ(x)` for `x > 0` (`statrs`).
pub fn ln_gamma(x: f64) -> f64 {
    statrs::function::gamma::ln_gamma(x)
}

/// Digamma ψ(x) for `x > 0` (`statrs`).
pub fn digamma(x: f64) -> f64 {
    statrs::function::gamma::digamma(x)
}

/// Regularized lower incomplete gamma P(a, x) for `a > 0` (`statrs`): 0
/// for `x ≤ 0`, 1 for `x = ∞`, `NaN` for a `NaN` argument or `a` outside
/// (0, ∞) (where `statrs`'s unchecked form would panic).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if a.is_nan() || x.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if x == f64::INFINITY && a > 0.0 && a.is_finite() {
        return 1.0;
    }
    statrs::function::gamma::checked_gamma_lr(a, x).unwrap_or(f64::NAN)
}

/// Quantile of the chi-square distribution with `k` degrees of freedom:
/// the `x` with P(χ²ₖ ≤ x) = p (`statrs`).
pub fn chi2_quantile(p: f64, k: usize) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    assert!(p > 0.0 && p < 1.0 && k > 0);
    ChiSquared::new(k as f64)
        .expect("k > 0 degrees of freedom")
        .inverse_cdf(p)
}

/// Student-t critical value t_{0.975, ν} for a 95% two-sided interval
/// (`statrs`); infinite for ν = 0.
pub fn t975(nu: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if nu == 0 {
        return f64::INFINITY;
    }
    StudentsT::new(0.0, 1.0, nu as f64)
        .expect("ν > 0 degrees of freedom")
        .inverse_cdf(0.975)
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

/// Resamples of [`mean_bootstrap95`].
pub const BOOTSTRAP_RESAMPLES: usize = 4000;

/// Mean and percentile-bootstrap 95% interval of the mean of `xs`: the
/// 2.5% and 97.5% quantiles of the means of [`BOOTSTRAP_RESAMPLES`]
/// resamples with replacement (each the smallest resampled mean at or
/// below which lie at least that share). The interval lies within the data's range,
/// so rates in [0, 1] keep their interval in [0, 1]. The resamples come
/// from a fixed seed, so the same data give the same interval. `NaN`s for
/// no data; a point for one value.
pub fn mean_bootstrap95(xs: &[f64]) -> (f64, f64, f64) {
    use rand::RngExt;
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    if xs.iter().all(|&x| x == xs[0]) {
        return (xs[0], xs[0], xs[0]);
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    let mut rng = crate::seed::rng(crate::seed::derive_str(n as u64, "bootstrap"));
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    // The p-quantile: the smallest resampled mean whose share at or
    // below it is at least p.
    let q = |p: f64| means[((p * BOOTSTRAP_RESAMPLES as f64).ceil() as usize).max(1) - 1];
    (m, q(0.025).min(m), q(0.975).max(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the exact bootstrap distribution, enumerated over all
    /// `n^n` resamples of small samples: the Monte Carlo quantiles are
    /// within 0.02 (relative to the data's range) of the exact ones.
    #[test]
    fn bootstrap_interval_matches_the_enumerated_bootstrap() {
        const TOLERANCE: f64 = 0.02;
        for xs in [
            vec![0.0, 1.0, 1.0],
            vec![0.1, 0.4, 0.9, 1.0],
            vec![0.0, 0.0, 0.0, 0.2, 1.0],
        ] {
            let n = xs.len();
            let mut all = vec![];
            let mut idx = vec![0usize; n];
            loop {
                all.push(idx.iter().map(|&i| xs[i]).sum::<f64>() / n as f64);
                let mut k = 0;
                while k < n {
                    idx[k] += 1;
                    if idx[k] < n {
                        break;
                    }
                    idx[k] = 0;
                    k += 1;
                }
                if k == n {
                    break;
                }
            }
            all.sort_by(f64::total_cmp);
            let q = |p: f64| all[((p * all.len() as f64).ceil() as usize).max(1) - 1];
            let (m, lo, hi) = mean_bootstrap95(&xs);
            let range = 1.0;
            assert!((m - xs.iter().sum::<f64>() / n as f64).abs() < 1e-15);
            assert!(
                (lo - q(0.025)).abs() <= TOLERANCE * range,
                "{xs:?}: {lo} vs {}",
                q(0.025)
            );
            assert!(
                (hi - q(0.975)).abs() <= TOLERANCE * range,
                "{xs:?}: {hi} vs {}",
                q(0.975)
            );
        }
    }

    #[test]
    fn bootstrap_interval_stays_in_the_data_range() {
        let xs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1];
        let (m, lo, hi) = mean_bootstrap95(&xs);
        assert!(lo >= 0.0 && lo <= m && m <= hi && hi <= 0.1);
        // Student t's interval goes below 0 on the same data.
        assert!(mean_ci95(&xs).1 < 0.0);
        assert_eq!(mean_bootstrap95(&[0.3; 4]), (0.3, 0.3, 0.3));
        assert_eq!(mean_bootstrap95(&xs), mean_bootstrap95(&xs));
    }

    #[test]
    fn fast_ln_matches_std_ln() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let z = 1.0 + i as f64 * 5e-4;
            let (a, b) = (ln_at_least_one(z), z.ln());
            worst = worst.max((a - b).abs() / b.max(1e-300));
        }
        for z in [1e3, 1e10, 1e100, 1e300] {
            assert!((ln_at_least_one(z) - z.ln()).abs() < 1e-14 * z.ln());
        }
        assert!(worst < 2e-15, "worst relative error {worst:e}");
        assert_eq!(ln_at_least_one(1.0), 0.0);
    }

    #[test]
    fn fast_exp_matches_std_exp() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -(i as f64) * 3.5e-3;
            let (a, b) = (exp_nonpositive(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-14, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e6) < 1e-300 && exp_nonpositive(-1e6) > 0.0);
        assert!(exp_nonpositive(f64::NEG_INFINITY) >= 0.0);
    }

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
    fn incomplete_gamma_closed_forms() {
        // P(1, x) = 1 − e⁻ˣ; P(1/2, x) = erf(√x), erf(1) tabulated.
        for x in [0.01, 0.5, 1.0, 3.0, 20.0] {
            assert!(
                (gamma_p(1.0, x) - (1.0 - (-x).exp())).abs() < 1e-12,
                "x={x}"
            );
        }
        assert!((gamma_p(0.5, 1.0) - 0.842_700_792_949_714_9).abs() < 1e-12);
        assert_eq!(gamma_p(2.0, 0.0), 0.0);
        // The edges statrs's unchecked form panics on.
        assert_eq!(gamma_p(2.0, f64::INFINITY), 1.0);
        assert!(gamma_p(0.0, 1.0).is_nan() && gamma_p(-1.0, 1.0).is_nan());
        assert!(gamma_p(f64::NAN, 1.0).is_nan() && gamma_p(1.0, f64::NAN).is_nan());
    }

    #[test]
    fn t_critical_values_match_the_table() {
        // The published three-decimal table of t_{0.975, ν}.
        for (nu, t) in [
            (1, 12.706),
            (2, 4.303),
            (5, 2.571),
            (10, 2.228),
            (30, 2.042),
            (60, 2.000),
        ] {
            assert!((t975(nu) - t).abs() < 5e-4, "ν={nu}: {}", t975(nu));
        }
        // Toward the normal's 1.959964 as ν grows (statrs's inverse CDF is
        // within 1.2e-4 of it at ν = 10⁶).
        assert!((t975(1_000_000) - 1.959_963_984_540_054).abs() < 5e-4);
        assert_eq!(t975(0), f64::INFINITY);
    }

    #[test]
    fn chi2_quantiles() {
        for &p in &[0.5, 0.9, 0.95, 0.99] {
            let want = -2.0 * (1.0_f64 - p).ln();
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
        assert!((hi - m - 4.302_652_729_911_275 * (1.0f64 / 3.0).sqrt()).abs() < 1e-9);
        assert!(lo < m);
    }
}

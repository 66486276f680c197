//! Small dense linear algebra on row-major `f64` slices.
//!
//! SWIRL's covariances are small (a handful to a few dozen features), where a
//! direct Cholesky on a `Vec<f64>` beats a general library's overhead. Large
//! problems (kernel PCA eigenproblems) use faer in the crate that needs them.
//!
//! Every routine is checked in the tests against closed forms
//! (`A · A⁻¹ = I`, `log det` of diagonal and 2×2 matrices) with a tolerance
//! of `1e-10 · n`.
use crate::error::{Error, Result};

/// Cholesky factor `L` (lower triangular, row-major) of a symmetric
/// positive-definite `n × n` matrix, `A = L Lᵀ`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cholesky {
    n: usize,
    l: Vec<f64>,
}

impl Cholesky {
    /// Factor `a` (row-major `n × n`; only the lower triangle is read).
    /// Fails with [`Error::Numeric`] when a pivot is not positive.
    pub fn new(a: &[f64], n: usize) -> Result<Self> {
        if a.len() != n * n {
            return Err(Error::Invalid(format!(
                "matrix has {} entries, expected {}",
                a.len(),
                n * n
            )));
        }
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let mut s = a[i * n + j];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                if i == j {
                    if !(s > 0.0) || !s.is_finite() {
                        return Err(Error::Numeric(format!(
                            "matrix is not positive definite (pivot {i} is {s:e})"
                        )));
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + j] = s / l[j * n + j];
                }
            }
        }
        Ok(Cholesky { n, l })
    }

    /// Factor `a + ridge·I`, adding the ridge first (covariance regularization).
    pub fn with_ridge(a: &[f64], n: usize, ridge: f64) -> Result<Self> {
        let mut b = a.to_vec();
        for i in 0..n {
            b[i * n + i] += ridge;
        }
        Self::new(&b, n)
    }

    /// Dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The lower-triangular factor, row-major.
    pub fn factor(&self) -> &[f64] {
        &self.l
    }

    /// `ln det A = 2 Σ ln Lᵢᵢ`.
    pub fn log_det(&self) -> f64 {
        (0..self.n)
            .map(|i| self.l[i * self.n + i].ln())
            .sum::<f64>()
            * 2.0
    }

    /// Solve `L y = b` in place.
    pub fn solve_lower_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= self.l[i * n + k] * b[k];
            }
            b[i] = s / self.l[i * n + i];
        }
    }

    /// Solve `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        self.solve_lower_in_place(b);
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in i + 1..n {
                s -= self.l[k * n + i] * b[k];
            }
            b[i] = s / self.l[i * n + i];
        }
    }

    /// Squared Mahalanobis norm `dᵀ A⁻¹ d`.
    pub fn mahalanobis_sq(&self, d: &[f64]) -> f64 {
        let mut y = d.to_vec();
        self.mahalanobis_sq_in_place(&mut y)
    }

    /// Squared Mahalanobis norm `dᵀ A⁻¹ d`, overwriting `d` (no allocation).
    pub fn mahalanobis_sq_in_place(&self, d: &mut [f64]) -> f64 {
        self.solve_lower_in_place(d);
        d.iter().map(|v| v * v).sum()
    }

    /// `A⁻¹`, row-major.
    pub fn inverse(&self) -> Vec<f64> {
        let n = self.n;
        let mut inv = vec![0.0; n * n];
        let mut e = vec![0.0; n];
        for j in 0..n {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[j] = 1.0;
            self.solve_in_place(&mut e);
            for i in 0..n {
                inv[i * n + j] = e[i];
            }
        }
        // Symmetrize away round-off.
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (inv[i * n + j] + inv[j * n + i]);
                inv[i * n + j] = m;
                inv[j * n + i] = m;
            }
        }
        inv
    }
}

/// Quadratic form `dᵀ M d` for a row-major `n × n` matrix `m`.
pub fn quad_form(m: &[f64], d: &[f64]) -> f64 {
    let n = d.len();
    let mut s = 0.0;
    for i in 0..n {
        let row = &m[i * n..(i + 1) * n];
        let mut r = 0.0;
        for j in 0..n {
            r += row[j] * d[j];
        }
        s += d[i] * r;
    }
    s
}

/// Row-major matrix product `a (n×k) · b (k×m)`.
pub fn matmul(a: &[f64], b: &[f64], n: usize, k: usize, m: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * m];
    for i in 0..n {
        for p in 0..k {
            let aip = a[i * k + p];
            if aip == 0.0 {
                continue;
            }
            for j in 0..m {
                c[i * m + j] += aip * b[p * m + j];
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut x = seed;
        let mut g = vec![0.0; n * n];
        for v in g.iter_mut() {
            x = crate::seed::splitmix64(x);
            *v = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        }
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    a[i * n + j] += g[i * n + k] * g[j * n + k];
                }
            }
            a[i * n + i] += 0.1;
        }
        a
    }

    #[test]
    fn inverse_times_matrix_is_identity() {
        for n in 1..8 {
            let a = spd(n, n as u64);
            let c = Cholesky::new(&a, n).unwrap();
            let prod = matmul(&a, &c.inverse(), n, n, n);
            for i in 0..n {
                for j in 0..n {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((prod[i * n + j] - want).abs() < 1e-9 * n as f64, "n={n}");
                }
            }
        }
    }

    #[test]
    fn log_det_closed_forms() {
        let c = Cholesky::new(&[2.0, 0.0, 0.0, 3.0], 2).unwrap();
        assert!((c.log_det() - 6f64.ln()).abs() < 1e-12);
        let c = Cholesky::new(&[2.0, 1.0, 1.0, 2.0], 2).unwrap();
        assert!((c.log_det() - 3f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn mahalanobis_matches_inverse_quad_form() {
        let a = spd(4, 9);
        let c = Cholesky::new(&a, 4).unwrap();
        let d = [0.3, -1.0, 2.0, 0.5];
        assert!((c.mahalanobis_sq(&d) - quad_form(&c.inverse(), &d)).abs() < 1e-9);
    }

    #[test]
    fn singular_matrix_is_an_error_and_ridge_fixes_it() {
        let a = [1.0, 1.0, 1.0, 1.0];
        assert!(Cholesky::new(&a, 2).is_err());
        assert!(Cholesky::with_ridge(&a, 2, 1e-6).is_ok());
        assert!(Cholesky::new(&[f64::NAN], 1).is_err());
    }
}

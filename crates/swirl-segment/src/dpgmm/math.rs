//! The prior's terms, the expected stick weights and the small linear algebra of the E-step.
use super::*;

impl Prior {
    pub(super) fn new(
        p: &DpGmmParams,
        cov: &[f64],
        d: usize,
        nu0: f64,
        m0: Vec<f64>,
    ) -> Result<Prior> {
        let df = d as f64;
        let s = p.covariance_prior_scale;
        let psi0: Vec<f64> = match p.prior_variance {
            Some(v) => (0..d * d)
                .map(|i| if i % (d + 1) == 0 { v * nu0 } else { 0.0 })
                .collect(),
            None => cov.iter().map(|v| v * s).collect(),
        };
        let mean_var = (0..d).map(|i| psi0[i * d + i]).sum::<f64>() / df;
        let (ln_b0, a0, b0) = match p.covariance {
            CovarianceType::Full => {
                let ch = Cholesky::new(&psi0, d)
                    .map_err(|e| SegmentError::Numeric(format!("DP-GMM covariance prior: {e}")))?;
                (wishart_ln_b(-ch.log_det(), nu0, d), 0.0, 0.0)
            }
            CovarianceType::Spherical => (0.0, 0.5 * nu0 * df, 0.5 * mean_var * df),
        };
        Ok(Prior {
            m0,
            beta0: p.mean_precision,
            nu0,
            psi0,
            ln_b0,
            a0,
            b0,
            ridge: 1e-10 * mean_var.max(1e-300),
        })
    }
}
/// `ln B(W, ν)` of the Wishart normaliser, from `ln |W|`.
pub(super) fn wishart_ln_b(ln_det_w: f64, nu: f64, d: usize) -> f64 {
    let df = d as f64;
    let mut s = -0.5 * nu * ln_det_w
        - 0.5 * nu * df * std::f64::consts::LN_2
        - 0.25 * df * (df - 1.0) * std::f64::consts::PI.ln();
    for i in 0..d {
        s -= ln_gamma(0.5 * (nu - i as f64));
    }
    s
}

pub(super) fn expected_ln_pi(sticks: &[(f64, f64)], k: usize) -> Vec<f64> {
    let mut out = vec![0.0; k];
    let mut acc = 0.0;
    for (c, &(g1, g2)) in sticks.iter().enumerate() {
        let dg = digamma(g1 + g2);
        out[c] = acc + digamma(g1) - dg;
        acc += digamma(g2) - dg;
    }
    out[k - 1] = acc;
    out
}

pub(super) fn expected_pi(sticks: &[(f64, f64)], k: usize) -> Vec<f64> {
    let mut out = vec![0.0; k];
    let mut rest = 1.0;
    for (c, &(g1, g2)) in sticks.iter().enumerate() {
        let ev = g1 / (g1 + g2);
        out[c] = rest * ev;
        rest *= 1.0 - ev;
    }
    out[k - 1] = rest;
    out
}

/// Dot product with four independent accumulators: the reference order of
/// [`tri_norm_sq_lanes`].
#[cfg(test)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// Below this, [`exp_or_zero`] returns exactly 0 (`e^−708 ≈ 3·10⁻³⁰⁸`, the
/// bottom of the normal range).
pub(super) const EXP_UNDERFLOW: f64 = -708.0;

/// `eˣ` for `x ≤ 0` with relative error below 1e-14
/// ([`swirl_core::stats::exp_nonpositive`]), and exactly 0 below
/// [`EXP_UNDERFLOW`] (most pairs of a point and a far component). Branch-free,
/// so the E-step's lanes vectorize.
#[inline(always)]
pub(super) fn exp_or_zero(x: f64) -> f64 {
    let e = exp_nonpositive(x);
    if x < EXP_UNDERFLOW { 0.0 } else { e }
}

/// The points transposed in blocks of [`LANES`]: element
/// `[b·d·LANES + j·LANES + l]` is coordinate `j` of point `b·LANES + l`; the
/// last block is padded with copies of the last point.
pub(super) fn lane_blocks(data: &[f64], d: usize) -> Vec<f64> {
    let n = data.len() / d;
    let nb = n.div_ceil(LANES);
    let mut out = vec![0.0; nb * d * LANES];
    for b in 0..nb {
        for l in 0..LANES {
            let i = (b * LANES + l).min(n - 1);
            for j in 0..d {
                out[b * d * LANES + j * LANES + l] = data[i * d + j];
            }
        }
    }
    out
}

/// `|L⁻¹ x|²` for [`LANES`] vectors at once (`x[j][l]`: coordinate `j` of
/// lane `l`), `L⁻¹` lower-triangular row-major. Every lane does the
/// arithmetic of `Σ_a dot(row_a[..=a], x[..=a])²` with [`dot`] (four
/// accumulators over whole chunks of four, then the remainder), except that
/// the accumulators start from their first product instead of `0 + product`:
/// that changes at most the sign of a zero `y_a`, never `y_a²`, so the result
/// is bit-identical to the one-vector form (checked by a test).
#[inline(always)]
pub(super) fn tri_norm_sq_lanes(linv: &[f64], x: &[[f64; LANES]], d: usize) -> [f64; LANES] {
    // Lets the compiler drop the bounds checks below.
    assert!(linv.len() >= d * d && x.len() >= d);
    let mut q = [0.0; LANES];
    for a in 0..d {
        let row = &linv[a * d..a * d + a + 1];
        let len = a + 1;
        let whole = len / 4 * 4;
        let mut acc = [[0.0; LANES]; 4];
        for c in (0..whole).step_by(4) {
            for i in 0..4 {
                let r = row[c + i];
                let xv = &x[c + i];
                for l in 0..LANES {
                    acc[i][l] = if c == 0 {
                        r * xv[l]
                    } else {
                        acc[i][l] + r * xv[l]
                    };
                }
            }
        }
        let mut s = [0.0; LANES];
        if whole > 0 {
            for l in 0..LANES {
                s[l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
            }
        }
        for m in whole..len {
            let r = row[m];
            for l in 0..LANES {
                s[l] = if m == 0 {
                    r * x[m][l]
                } else {
                    s[l] + r * x[m][l]
                };
            }
        }
        for l in 0..LANES {
            q[l] += s[l] * s[l];
        }
    }
    q
}

pub(super) fn argmax(r: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in r.iter().enumerate() {
        if v > r[best] {
            best = i;
        }
    }
    best
}

/// Inverse of a lower-triangular row-major matrix.
pub(super) fn lower_inverse(l: &[f64], d: usize) -> Vec<f64> {
    let mut inv = vec![0.0; d * d];
    for j in 0..d {
        // Solve L x = e_j.
        for i in j..d {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for m in j..i {
                s -= l[i * d + m] * inv[m * d + j];
            }
            inv[i * d + j] = s / l[i * d + i];
        }
    }
    inv
}

/// `L⁻ᵀ L⁻¹` from `L⁻¹`: the inverse of `L Lᵀ`.
pub(super) fn linv_gram(linv: &[f64], d: usize) -> Vec<f64> {
    let mut w = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..=a {
            let mut s = 0.0;
            for m in a.max(b)..d {
                s += linv[m * d + a] * linv[m * d + b];
            }
            w[a * d + b] = s;
            w[b * d + a] = s;
        }
    }
    w
}

pub(super) fn trace_prod(a: &[f64], b: &[f64], d: usize) -> f64 {
    // tr(A B) for symmetric A, B.
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>() * if d > 0 { 1.0 } else { 0.0 }
}

/// Squared distances of the [`LANES`] points of one block (see
/// [`lane_blocks`]) to `c`, each summed over the coordinates in order.
#[inline]
pub(super) fn dist2_lanes(block: &[f64], c: &[f64], d: usize) -> [f64; LANES] {
    assert!(block.len() >= d * LANES && c.len() >= d);
    let mut s = [-0.0; LANES];
    for j in 0..d {
        let cj = c[j];
        let x = &block[j * LANES..(j + 1) * LANES];
        for l in 0..LANES {
            let t = x[l] - cj;
            s[l] += t * t;
        }
    }
    s
}

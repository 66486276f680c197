//! Local affine laws `z_e − z_{e−1} = A z_{e−1} + b` of a run of states:
//! least-squares fits, predictions, leverages, fixed points and the turning
//! part of a law. Used by the column screening, the merge, the boundary
//! refinement and the two-law time.
use swirl_core::linalg::Cholesky;

/// Least squares `y ≈ [x, 1] β` with a small ridge; returns β (`(q+1) × r`,
/// row-major), the residual sum of squares and the Cholesky factor of the
/// regularized Gram matrix (for leverages).
pub(crate) fn affine_fit(
    x: &[f64],
    y: &[f64],
    q: usize,
    r: usize,
    ridge: f64,
) -> (Vec<f64>, f64, Cholesky) {
    let n = x.len() / q.max(1);
    let m = q + 1;
    let mut g = vec![0.0; m * m];
    let mut b = vec![0.0; m * r];
    let mut row = vec![1.0; m];
    for i in 0..n {
        row[..q].copy_from_slice(&x[i * q..(i + 1) * q]);
        row[q] = 1.0;
        for a in 0..m {
            for c in 0..=a {
                g[a * m + c] += row[a] * row[c];
            }
            for c in 0..r {
                b[a * r + c] += row[a] * y[i * r + c];
            }
        }
    }
    for a in 0..m {
        for c in 0..a {
            g[c * m + a] = g[a * m + c];
        }
    }
    let scale = (0..m).map(|a| g[a * m + a]).fold(0.0, f64::max).max(1.0);
    let ch = Cholesky::with_ridge(&g, m, ridge * scale)
        .or_else(|_| Cholesky::with_ridge(&g, m, 1e-6 * scale))
        .expect("ridge-regularized Gram matrix is positive definite");
    let mut beta = vec![0.0; m * r];
    let mut col = vec![0.0; m];
    for c in 0..r {
        for a in 0..m {
            col[a] = b[a * r + c];
        }
        ch.solve_in_place(&mut col);
        for a in 0..m {
            beta[a * r + c] = col[a];
        }
    }
    let mut sse = 0.0;
    for i in 0..n {
        let xi = &x[i * q..(i + 1) * q];
        for c in 0..r {
            let mut p = beta[q * r + c];
            for a in 0..q {
                p += xi[a] * beta[a * r + c];
            }
            sse += (y[i * r + c] - p).powi(2);
        }
    }
    (beta, sse, ch)
}

/// A law of order `order` (`β` of `(order q + 1) × q`, row-major, the
/// regressor `(z_{e−order}, …, z_{e−1})`) as the first-order law with the
/// same response to a state held still: its matrix blocks summed. For order
/// 1, `β` itself.
pub(crate) fn first_order(beta: &[f64], q: usize, order: usize) -> std::borrow::Cow<'_, [f64]> {
    if order <= 1 {
        return beta.into();
    }
    let mut out = vec![0.0; (q + 1) * q];
    for i in 0..q {
        for c in 0..q {
            out[i * q + c] = (0..order).map(|o| beta[(o * q + i) * q + c]).sum();
        }
    }
    out[q * q..].copy_from_slice(&beta[order * q * q..(order * q + 1) * q]);
    out.into()
}

/// A window cluster's affine law in the merge: its coefficients, residual
/// sum of squares, number of steps, the Cholesky factor of its regressors'
/// Gram matrix, and the mean of the states its steps start from.
pub(crate) type Law = (Vec<f64>, f64, usize, Cholesky, Vec<f64>);

/// Relative pivot below which the matrix of a law counts as singular (the
/// law has no fixed point).
pub(crate) const FIXED_POINT_PIVOT: f64 = 1e-6;

/// Largest distance from the origin (the pooled mean of the standardized
/// columns), in units of `√q`, of a fixed point that is used: one beyond
/// is not a place the demonstrations go to.
pub(crate) const FIXED_POINT_RANGE: f64 = 3.0;

/// Smallest mean cosine between a law's predicted steps at the meeting
/// states and the direction to its fixed point for the fixed-point merge:
/// the law must lead to the point (a circular arc's law turns around its
/// centre instead).
pub(crate) const FIXED_POINT_MIN_COSINE: f64 = 0.5;

/// Two laws turn in opposite senses when the cosine of their turning parts
/// is below this (`merge_smooth_pass_turns`).
pub(crate) const OPPOSITE_TURN_COSINE: f64 = -0.5;

/// The turning part of the affine law `Δz = J z + b` fitted by
/// [`affine_fit`] (`r = q`): the entries `S[j][i]`, `i < j`, of the
/// antisymmetric part `S = (J − Jᵀ)/2` of its Jacobian, and the share
/// `‖S‖ / ‖J‖` (Frobenius). `None` when `J` is zero or not finite.
pub(crate) fn turning(beta: &[f64], q: usize) -> Option<(Vec<f64>, f64)> {
    if beta.len() < (q + 1) * q {
        return None;
    }
    // J[j][i] = β[i][j].
    let jac = |j: usize, i: usize| beta[i * q + j];
    let mut skew = Vec::with_capacity(q * q.saturating_sub(1) / 2);
    let mut norm_j = 0.0;
    for j in 0..q {
        for i in 0..q {
            norm_j += jac(j, i).powi(2);
            if i < j {
                skew.push(0.5 * (jac(j, i) - jac(i, j)));
            }
        }
    }
    // ‖S‖² counts each off-diagonal pair twice.
    let norm_s = (2.0 * skew.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let norm_j = norm_j.sqrt();
    if !(norm_j > 0.0 && norm_j.is_finite()) {
        return None;
    }
    Some((skew, norm_s / norm_j))
}

/// Whether two laws turn in opposite senses, each turning for at least
/// `share` of its Jacobian (`merge_smooth_pass_turns`).
pub(crate) fn opposite_turns(a: &[f64], b: &[f64], q: usize, share: f64) -> bool {
    match (turning(a, q), turning(b, q)) {
        (Some((sa, ra)), Some((sb, rb))) if ra >= share && rb >= share => {
            let dot: f64 = sa.iter().zip(&sb).map(|(u, v)| u * v).sum();
            let na = sa.iter().map(|v| v * v).sum::<f64>().sqrt();
            let nb = sb.iter().map(|v| v * v).sum::<f64>().sqrt();
            na > 0.0 && nb > 0.0 && dot / (na * nb) < OPPOSITE_TURN_COSINE
        }
        _ => false,
    }
}

/// The fixed point `z*` of the affine law `Δz = A z + b` fitted by
/// [`affine_fit`] (`q × q` with `r = q`): the solution of `A z* = −b` by
/// Gaussian elimination with partial pivoting. `None` when `A` is
/// (numerically) singular or the point is farther than
/// `FIXED_POINT_RANGE · √q` from the origin.
pub(crate) fn fixed_point(beta: &[f64], q: usize) -> Option<Vec<f64>> {
    if q == 0 || beta.len() < (q + 1) * q {
        return None;
    }
    // m[j][i] = A[j][i] = β[i][j]; rhs[j] = −b[j] = −β[q][j].
    let mut m: Vec<f64> = (0..q * q).map(|k| beta[(k % q) * q + k / q]).collect();
    let mut rhs: Vec<f64> = (0..q).map(|j| -beta[q * q + j]).collect();
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..q {
        let p = (c..q).max_by(|&a, &b| m[a * q + c].abs().total_cmp(&m[b * q + c].abs()))?;
        if m[p * q + c].abs() <= FIXED_POINT_PIVOT * scale {
            return None;
        }
        if p != c {
            for k in 0..q {
                m.swap(p * q + k, c * q + k);
            }
            rhs.swap(p, c);
        }
        for r in c + 1..q {
            let f = m[r * q + c] / m[c * q + c];
            for k in c..q {
                m[r * q + k] -= f * m[c * q + k];
            }
            rhs[r] -= f * rhs[c];
        }
    }
    let z = back_substitute(&m, &rhs, q);
    let norm = z.iter().map(|v| v * v).sum::<f64>().sqrt();
    (norm.is_finite() && norm <= FIXED_POINT_RANGE * (q as f64).sqrt()).then_some(z)
}

/// The solution of an upper-triangular `q × q` system (row-major `m`, only
/// its upper triangle read) by back substitution.
pub(crate) fn back_substitute(m: &[f64], rhs: &[f64], q: usize) -> Vec<f64> {
    let mut z = vec![0.0; q];
    for c in (0..q).rev() {
        let mut v = rhs[c];
        for k in c + 1..q {
            v -= m[c * q + k] * z[k];
        }
        z[c] = v / m[c * q + c];
    }
    z
}

/// The damped fixed point of a first-order law `Δz = A z + b` around the
/// mean `μ` of its cluster's states (`merge_fixed_point_damping`): `μ + δ`
/// with `(AᵀA + λ s² I) δ = −Aᵀ(A μ + b)`, `s` the largest entry of `A` in
/// magnitude. Along directions the law determines it is the fixed point;
/// along a direction the states do not span (a straight reach), where `A`
/// is nearly singular, it stays at the states' mean. `None` when `A` is
/// zero or the point is farther than `FIXED_POINT_RANGE · √q` from the
/// origin.
pub(crate) fn damped_fixed_point(
    beta: &[f64],
    q: usize,
    mu: &[f64],
    lambda: f64,
) -> Option<Vec<f64>> {
    if q == 0 || beta.len() < (q + 1) * q || mu.len() != q {
        return None;
    }
    let a = |j: usize, i: usize| beta[i * q + j];
    let scale = (0..q * q).fold(0.0f64, |m, k| m.max(beta[k].abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let r: Vec<f64> = (0..q)
        .map(|j| (0..q).map(|i| a(j, i) * mu[i]).sum::<f64>() + beta[q * q + j])
        .collect();
    // Normal equations, row-major, and the right-hand side.
    let mut m = vec![0.0; q * q];
    for u in 0..q {
        for v in 0..q {
            m[u * q + v] = (0..q).map(|j| a(j, u) * a(j, v)).sum::<f64>();
        }
        m[u * q + u] += lambda * scale * scale;
    }
    let mut rhs: Vec<f64> = (0..q)
        .map(|u| -(0..q).map(|j| a(j, u) * r[j]).sum::<f64>())
        .collect();
    // Symmetric positive definite: elimination without pivoting.
    for c in 0..q {
        let piv = m[c * q + c];
        if !(piv > 0.0) {
            return None;
        }
        for row in c + 1..q {
            let f = m[row * q + c] / piv;
            for k in c..q {
                m[row * q + k] -= f * m[c * q + k];
            }
            rhs[row] -= f * rhs[c];
        }
    }
    let mut z = back_substitute(&m, &rhs, q);
    for (zi, mi) in z.iter_mut().zip(mu) {
        *zi += mi;
    }
    let norm = z.iter().map(|v| v * v).sum::<f64>().sqrt();
    (norm.is_finite() && norm <= FIXED_POINT_RANGE * (q as f64).sqrt()).then_some(z)
}

/// Leverage `x̃ᵀ G⁻¹ x̃` of `x̃ = [x, 1]`.
pub(crate) fn leverage(ch: &Cholesky, x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.push(1.0);
    ch.mahalanobis_sq(&v)
}

pub(crate) fn affine_predict(beta: &[f64], x: &[f64], q: usize, r: usize, out: &mut [f64]) {
    for c in 0..r {
        let mut p = beta[q * r + c];
        for a in 0..q {
            p += x[a] * beta[a * r + c];
        }
        out[c] = p;
    }
}

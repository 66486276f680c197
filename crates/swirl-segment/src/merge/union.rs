//! The union tests of the merge: one law for the steps of two clusters,
//! per demonstration ([`SegmentParams::merge_union_each`]).
use crate::laws::affine_fit;

/// The χ²(ν) quantile at the normal deviate `z`, by the Wilson–Hilferty
/// cube-root approximation (relative error below 1% from ν = 6 on, checked
/// against tabulated quantiles and `swirl_core::stats::chi2_quantile` in the
/// tests). The exact quantile takes a probability, and the deviate 8 of
/// `merge_union_each` is a tail of 6·10⁻¹⁶, beyond what `1 − p` resolves in
/// double precision.
pub(crate) fn chi2_quantile(nu: f64, z: f64) -> f64 {
    let h = 2.0 / (9.0 * nu);
    nu * (1.0 - h + z * h.sqrt()).max(0.0).powi(3)
}

/// The steps `(z_{e−1}, z_e − z_{e−1})` of every window in the clusters
/// `cs` (window `k` of a demonstration ends at step `e = k + shift`), stacked
/// row-major: the data an affine law of those clusters is fitted on. With
/// `order` 2 the regressor is `(z_{e−2}, z_{e−1})` (`2q` columns) and steps
/// with `e < 2` are left out.
pub(crate) fn cluster_steps(
    labels: &[Vec<usize>],
    z: &[Vec<f64>],
    q: usize,
    shift: usize,
    cs: &[usize],
    order: usize,
) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (d, l) in labels.iter().enumerate() {
        for (k, &lab) in l.iter().enumerate() {
            let e = k + shift;
            if !cs.contains(&lab) || e < order || (e + 1) * q > z[d].len() {
                continue;
            }
            x.extend_from_slice(&z[d][(e - order) * q..e * q]);
            y.extend((0..q).map(|j| z[d][e * q + j] - z[d][(e - 1) * q + j]));
        }
    }
    (x, y)
}

/// Whether one affine law per demonstration fails to explain the steps of
/// the clusters `a` and `b` (`merge_union_each`): over the demonstrations
/// with at least `2(p + 1)` steps in each (`p = order · q` regressors), the
/// summed excess of the union fits' residual sum of squares over the
/// separate fits', in units of the separate fits' residual variance,
/// against the χ²(`m q (p + 1)`) quantile at the normal deviate `zq`.
/// `false` when no demonstration has enough steps in both.
pub(crate) fn union_each_apart(
    labels: &[Vec<usize>],
    z: &[Vec<f64>],
    q: usize,
    shift: usize,
    (a, b): (usize, usize),
    zq: f64,
    order: usize,
) -> bool {
    let qi = q * order;
    let min = 2 * (qi + 1);
    let (mut excess, mut sep, mut df, mut m) = (0.0, 0.0, 0usize, 0usize);
    for (l, zd) in labels.iter().zip(z) {
        let one = std::slice::from_ref(l);
        let zd = std::slice::from_ref(zd);
        let (xa, ya) = cluster_steps(one, zd, q, shift, &[a], order);
        let (xb, yb) = cluster_steps(one, zd, q, shift, &[b], order);
        let (na, nb) = (ya.len() / q, yb.len() / q);
        if na < min || nb < min {
            continue;
        }
        let (_, sa, _) = affine_fit(&xa, &ya, qi, q, 1e-6);
        let (_, sb, _) = affine_fit(&xb, &yb, qi, q, 1e-6);
        let xu = [xa, xb].concat();
        let yu = [ya, yb].concat();
        let (_, su, _) = affine_fit(&xu, &yu, qi, q, 1e-6);
        excess += (su - sa - sb).max(0.0);
        sep += sa + sb;
        df += q * (na + nb - 2 * (qi + 1));
        m += 1;
    }
    if m == 0 || df == 0 || sep <= 0.0 {
        return false;
    }
    let x = excess / (sep / df as f64);
    x > chi2_quantile((m * q * (qi + 1)) as f64, zq)
}

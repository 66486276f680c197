//! The Transition State Clustering pipeline of Phase I.
use serde_json::json;
use swirl_core::linalg::Cholesky;
use swirl_core::{Demonstration, EllipsoidRegion, Segmentation, Segmenter, TransitionRegion};

use crate::dpgmm::{CovarianceType, DpGmm, DpGmmParams};
use crate::error::{Result, SegmentError};
use crate::kpca;
use crate::params::{
    DenoiseEdges, Kernel, MergeVariance, Representation, SegmentParams, TimeSplit, WindowAnchor,
};

/// Phase I: windows → (kernel PCA) → DP-GMM → transitions → state-then-time
/// clustering → pruning → ordered regions. See the crate docs.
#[derive(Clone, Debug)]
pub struct TscSegmenter {
    params: SegmentParams,
}

/// A column left out of the clustering and why.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DroppedColumn {
    /// Column name.
    pub column: String,
    /// `constant`, `velocity` or `white`.
    pub reason: &'static str,
}

/// Column screening and standardization of the pooled states.
struct Columns {
    kept: Vec<usize>,
    dropped: Vec<DroppedColumn>,
    /// Standardized kept columns per demo, row-major `T × p'`.
    z: Vec<Vec<f64>>,
}

struct Transition {
    demo: usize,
    t: usize,
}

/// The time a transition is split by: its step, or with `normalized` its
/// step as a share of its demonstration's length, in percent (the step at
/// which a demonstration reaches a sub-goal scales with its speed).
fn split_time(x: &Transition, lens: &[usize], normalized: bool) -> f64 {
    if normalized {
        let len = lens.get(x.demo).copied().unwrap_or(2).max(2) as f64;
        100.0 * x.t as f64 / (len - 1.0)
    } else {
        x.t as f64
    }
}

/// Whether the time split sees normalized times: always with
/// `time_split_normalized`, and with `time_split_normalized_1d` when the
/// clustering keeps a single column.
fn normalized_split(prm: &SegmentParams, kept: usize) -> bool {
    prm.time_split_normalized || (prm.time_split_normalized_1d && kept == 1)
}

/// The transition clustering's prior sub-goal deviation for `kept` columns
/// (`transition_prior_sd_1d` when a single column is kept).
fn transition_sd(prm: &SegmentParams, kept: usize) -> f64 {
    match prm.transition_prior_sd_1d {
        Some(sd) if kept == 1 => sd,
        _ => prm.transition_prior_sd,
    }
}

/// Whether a demonstration's end transition is its representative in the
/// cluster that holds it: always with `end_representative`, and with
/// `end_representative_1d` when the clustering keeps a single column.
fn end_representative(prm: &SegmentParams, kept: usize) -> bool {
    prm.end_representative || (prm.end_representative_1d && kept == 1)
}

fn col_name(demos: &[&dyn Demonstration], j: usize) -> String {
    demos[0]
        .columns()
        .and_then(|c| c.get(j).cloned())
        .unwrap_or_else(|| format!("x{j}"))
}

fn source(d: &dyn Demonstration, i: usize) -> String {
    if d.source().is_empty() {
        format!("demonstration {i}")
    } else {
        d.source().to_string()
    }
}

/// Least squares `y ≈ [x, 1] β` with a small ridge; returns β (`(q+1) × r`,
/// row-major), the residual sum of squares and the Cholesky factor of the
/// regularized Gram matrix (for leverages).
fn affine_fit(x: &[f64], y: &[f64], q: usize, r: usize, ridge: f64) -> (Vec<f64>, f64, Cholesky) {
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
fn first_order(beta: &[f64], q: usize, order: usize) -> std::borrow::Cow<'_, [f64]> {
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
type Law = (Vec<f64>, f64, usize, Cholesky, Vec<f64>);

/// The tag the seeds of a seed ensemble's members are derived with
/// (`seed_ensemble`).
const ENSEMBLE_TAG: u64 = 7_000;

/// Relative pivot below which the matrix of a law counts as singular (the
/// law has no fixed point).
const FIXED_POINT_PIVOT: f64 = 1e-6;

/// Largest distance from the origin (the pooled mean of the standardized
/// columns), in units of `√q`, of a fixed point that is used: one beyond
/// is not a place the demonstrations go to.
const FIXED_POINT_RANGE: f64 = 3.0;

/// Smallest mean cosine between a law's predicted steps at the meeting
/// states and the direction to its fixed point for the fixed-point merge:
/// the law must lead to the point (a circular arc's law turns around its
/// centre instead).
const FIXED_POINT_MIN_COSINE: f64 = 0.5;

/// The union test's allowance keeps at least this share of the separate
/// fits' residual sum of squares (`merge_union_noise`).
const UNION_NOISE_FLOOR: f64 = 0.05;

/// The median of a χ²₁ variable.
const CHI2_1_MEDIAN: f64 = 0.454_936_423_119_572_8;

/// How the warning of a seed ensemble without a majority starts (the CLI
/// prints it without `--verbose`).
pub const UNSTABLE_COUNT: &str = "unstable number of regions";

/// The seed ensemble's vote over the runs' region counts (in run order):
/// the count most runs find; on a tie, the one nearest the first run's,
/// then the smaller.
fn ensemble_vote(counts: &[usize]) -> usize {
    let votes = |k: usize| counts.iter().filter(|&&c| c == k).count();
    counts
        .iter()
        .copied()
        .max_by(|&a, &b| {
            votes(a)
                .cmp(&votes(b))
                .then(b.abs_diff(counts[0]).cmp(&a.abs_diff(counts[0])))
                .then(b.cmp(&a))
        })
        .unwrap_or(0)
}

/// Whether the first runs' region counts decide the vote of an ensemble of
/// `n`: the leading count has more votes than any other count could reach
/// with every remaining run, so no later run can change the count kept or
/// (the first run finding it) the run returned.
fn ensemble_decided(counts: &[usize], n: usize) -> bool {
    let rest = n.saturating_sub(counts.len());
    let votes = |k: usize| counts.iter().filter(|&&c| c == k).count();
    let Some(&lead) = counts.iter().max_by_key(|&&c| votes(c)) else {
        return n == 0;
    };
    let other = counts
        .iter()
        .filter(|&&c| c != lead)
        .map(|&c| votes(c))
        .max()
        .unwrap_or(0);
    votes(lead) > other + rest
}

/// Whether every kept column of every demonstration is integer-valued
/// (lattice states, such as a grid world's cells): a moving average of
/// lattice moves is no denoising (`denoise_ratio`).
fn on_lattice(demos: &[&dyn Demonstration], kept: &[usize]) -> bool {
    demos.iter().all(|d| {
        (0..d.len()).all(|t| {
            let x = d.state(t);
            kept.iter().all(|&j| (x[j] - x[j].round()).abs() <= 1e-9)
        })
    })
}

/// The noise ratio `√q σ̂ / median ‖Δz‖` of the standardized kept columns
/// `z` (per demonstration, `q` per step): `σ̂²` from [`step_noise_variance`],
/// the median over every step of every demonstration. For steps that are
/// pure noise it is `√q / median‖ε/σ‖` (1.48 in one column, 1.20 in two),
/// near 0 without noise; 0 when nothing moves.
fn noise_ratio(z: &[Vec<f64>], q: usize) -> f64 {
    noise_stats(z, q).0
}

/// [`noise_ratio`] and [`step_noise_variance`] of `z`, the variance computed
/// once.
fn noise_stats(z: &[Vec<f64>], q: usize) -> (f64, f64) {
    let mut steps: Vec<f64> = Vec::new();
    for zd in z {
        let n = zd.len().checked_div(q).unwrap_or(0);
        for t in 1..n {
            steps.push(row_dist2(zd, q, t, &zd[(t - 1) * q..t * q]).sqrt());
        }
    }
    let s2 = step_noise_variance(z, q);
    if steps.is_empty() {
        return (0.0, s2);
    }
    let mid = steps.len() / 2;
    let (_, m, _) = steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let m = *m;
    (
        if m > 0.0 {
            (q as f64 * s2).sqrt() / m
        } else {
            0.0
        },
        s2,
    )
}

/// A centred moving average of `width` steps of each of the `q` columns of
/// `z` (one row of `q` per step); near the ends the window is cut to the
/// steps that exist, or with `edges` linear (and at least `width` steps)
/// the first and last `width / 2` values are the least-squares line through
/// the first (last) `width` states, evaluated there.
fn moving_average(z: &[f64], q: usize, width: usize, edges: DenoiseEdges) -> Vec<f64> {
    let n = z.len().checked_div(q).unwrap_or(0);
    let h = width / 2;
    let mut out = vec![0.0; z.len()];
    let linear = edges == DenoiseEdges::Linear && n >= width && h > 0;
    for t in 0..n {
        if linear && (t < h || t + h >= n) {
            // The line through `width` states from `a` on, at `t`.
            let a = if t < h { 0 } else { n - width };
            let c = (width - 1) as f64 / 2.0;
            let sxx: f64 = (0..width).map(|u| (u as f64 - c).powi(2)).sum();
            let x = (t - a) as f64 - c;
            for j in 0..q {
                let ys = (0..width).map(|u| z[(a + u) * q + j]);
                let mean = ys.clone().sum::<f64>() / width as f64;
                let slope = ys.enumerate().map(|(u, y)| (u as f64 - c) * y).sum::<f64>() / sxx;
                out[t * q + j] = mean + slope * x;
            }
            continue;
        }
        let (a, b) = (t.saturating_sub(h), (t + h).min(n - 1));
        for j in 0..q {
            out[t * q + j] = (a..=b).map(|u| z[u * q + j]).sum::<f64>() / (b + 1 - a) as f64;
        }
    }
    out
}

/// A robust estimate of the per-step noise variance of the standardized
/// kept columns `z` (one row of `q` per step, per demonstration): for a step
/// noise `ε`, the second difference `Δ²z_t ≈ ε_t − ε_{t−1}` where the law
/// changes slowly, of variance `2σ²`, so `σ̂² = median((Δ²z)²) / (2 ·
/// 0.455)` over every demonstration and column. `0` without three steps.
fn step_noise_variance(z: &[Vec<f64>], q: usize) -> f64 {
    let mut d2: Vec<f64> = Vec::new();
    for zd in z {
        let n = zd.len().checked_div(q).unwrap_or(0);
        for t in 1..n.saturating_sub(1) {
            for j in 0..q {
                let v = zd[(t + 1) * q + j] - 2.0 * zd[t * q + j] + zd[(t - 1) * q + j];
                d2.push(v * v);
            }
        }
    }
    if d2.is_empty() {
        return 0.0;
    }
    let mid = d2.len() / 2;
    let (_, m, _) = d2.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m / (2.0 * CHI2_1_MEDIAN)
}

/// Two laws turn in opposite senses when the cosine of their turning parts
/// is below this (`merge_opposite_turns`).
const OPPOSITE_TURN_COSINE: f64 = -0.5;

/// The turning part of the affine law `Δz = J z + b` fitted by
/// [`affine_fit`] (`r = q`): the entries `S[j][i]`, `i < j`, of the
/// antisymmetric part `S = (J − Jᵀ)/2` of its Jacobian, and the share
/// `‖S‖ / ‖J‖` (Frobenius). `None` when `J` is zero or not finite.
fn turning(beta: &[f64], q: usize) -> Option<(Vec<f64>, f64)> {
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
/// `share` of its Jacobian (`merge_opposite_turns`).
fn opposite_turns(a: &[f64], b: &[f64], q: usize, share: f64) -> bool {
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
fn fixed_point(beta: &[f64], q: usize) -> Option<Vec<f64>> {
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
fn back_substitute(m: &[f64], rhs: &[f64], q: usize) -> Vec<f64> {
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
fn damped_fixed_point(beta: &[f64], q: usize, mu: &[f64], lambda: f64) -> Option<Vec<f64>> {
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
fn leverage(ch: &Cholesky, x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.push(1.0);
    ch.mahalanobis_sq(&v)
}

fn affine_predict(beta: &[f64], x: &[f64], q: usize, r: usize, out: &mut [f64]) {
    for c in 0..r {
        let mut p = beta[q * r + c];
        for a in 0..q {
            p += x[a] * beta[a * r + c];
        }
        out[c] = p;
    }
}

impl TscSegmenter {
    /// Validate the parameters.
    pub fn new(params: SegmentParams) -> Result<TscSegmenter> {
        params.validate()?;
        Ok(TscSegmenter { params })
    }

    /// The parameters.
    pub fn params(&self) -> &SegmentParams {
        &self.params
    }

    fn check_input(&self, demos: &[&dyn Demonstration]) -> Result<()> {
        if demos.is_empty() {
            return Err(SegmentError::input("", "no demonstration given"));
        }
        let p = demos[0].dim();
        let w = self.params.window;
        for (i, d) in demos.iter().enumerate() {
            let src = source(*d, i);
            if d.dim() != p {
                return Err(SegmentError::input(
                    src,
                    format!("has {} columns, the first demonstration has {p}", d.dim()),
                ));
            }
            if p == 0 {
                return Err(SegmentError::input(src, "has no columns"));
            }
            if d.len() < w.max(2) {
                return Err(SegmentError::input(
                    src,
                    format!(
                        "has {} steps, fewer than the window of {w} (and at least 2 are needed)",
                        d.len()
                    ),
                ));
            }
            for t in 0..d.len() {
                if let Some(j) = d.state(t).iter().position(|v| !v.is_finite()) {
                    return Err(SegmentError::input(
                        src,
                        format!("step {t} column {j} is not finite"),
                    ));
                }
            }
        }
        Ok(())
    }

    fn screen_columns(&self, demos: &[&dyn Demonstration]) -> Columns {
        let p = demos[0].dim();
        let prm = &self.params;
        let total: usize = demos.iter().map(|d| d.len()).sum();
        let mut mean = vec![0.0; p];
        let mut lo = vec![f64::INFINITY; p];
        let mut hi = vec![f64::NEG_INFINITY; p];
        for d in demos {
            for t in 0..d.len() {
                for (j, &v) in d.state(t).iter().enumerate() {
                    mean[j] += v;
                    lo[j] = lo[j].min(v);
                    hi[j] = hi[j].max(v);
                }
            }
        }
        mean.iter_mut().for_each(|m| *m /= total as f64);
        let mut var = vec![0.0; p];
        for d in demos {
            for t in 0..d.len() {
                for (j, &v) in d.state(t).iter().enumerate() {
                    var[j] += (v - mean[j]).powi(2);
                }
            }
        }
        var.iter_mut().for_each(|v| *v /= total as f64);
        let sd: Vec<f64> = var.iter().map(|v| v.sqrt()).collect();
        let mut dropped = Vec::new();
        let mut kept: Vec<usize> = Vec::new();
        for j in 0..p {
            let span = hi[j] - lo[j];
            if !(span > 1e-12 * hi[j].abs().max(lo[j].abs())) || sd[j] == 0.0 {
                dropped.push(DroppedColumn {
                    column: col_name(demos, j),
                    reason: "constant",
                });
            } else {
                kept.push(j);
            }
        }
        let std = |d: &dyn Demonstration, t: usize, j: usize| (d.state(t)[j] - mean[j]) / sd[j];
        if prm.drop_white_columns && kept.len() > 1 {
            let mut white = Vec::new();
            for &j in &kept {
                let (mut num, mut den) = (0.0, 0.0);
                for d in demos {
                    for t in 0..d.len() {
                        let a = std(*d, t, j);
                        den += a * a;
                        if t > 0 {
                            num += a * std(*d, t - 1, j);
                        }
                    }
                }
                let r1 = num / den.max(1e-300);
                if r1 < prm.white_autocorrelation {
                    white.push((j, r1));
                }
            }
            // Never leave out every column.
            if white.len() == kept.len() {
                white.sort_by(|a, b| b.1.total_cmp(&a.1));
                white.remove(0);
            }
            for (j, _) in white {
                kept.retain(|&k| k != j);
                dropped.push(DroppedColumn {
                    column: col_name(demos, j),
                    reason: "white",
                });
            }
        }
        if prm.drop_velocity_columns && kept.len() > 1 {
            loop {
                if kept.len() <= 1 {
                    break;
                }
                let mut best: Option<(usize, f64)> = None;
                for &j in &kept {
                    let others: Vec<usize> = kept.iter().cloned().filter(|&k| k != j).collect();
                    let q = 2 * others.len();
                    let mut x = Vec::with_capacity(total * q);
                    let mut y = Vec::with_capacity(total);
                    for d in demos {
                        for t in 1..d.len() {
                            for &k in &others {
                                x.push(std(*d, t, k));
                            }
                            for &k in &others {
                                x.push(std(*d, t - 1, k));
                            }
                            y.push(std(*d, t, j));
                        }
                    }
                    let (_, sse, _) = affine_fit(&x, &y, q, 1, 1e-12);
                    let ym = y.iter().sum::<f64>() / y.len() as f64;
                    let sst: f64 = y.iter().map(|v| (v - ym).powi(2)).sum();
                    let r2 = 1.0 - sse / sst.max(1e-300);
                    if r2 >= prm.velocity_r2 && best.is_none_or(|(_, b)| r2 > b) {
                        best = Some((j, r2));
                    }
                }
                match best {
                    Some((j, _)) => {
                        kept.retain(|&k| k != j);
                        dropped.push(DroppedColumn {
                            column: col_name(demos, j),
                            reason: "velocity",
                        });
                    }
                    None => break,
                }
            }
        }
        let z = demos
            .iter()
            .map(|d| {
                let mut v = Vec::with_capacity(d.len() * kept.len());
                for t in 0..d.len() {
                    for &j in &kept {
                        v.push(if prm.standardize {
                            std(*d, t, j)
                        } else {
                            d.state(t)[j]
                        });
                    }
                }
                v
            })
            .collect();
        Columns { kept, dropped, z }
    }

    /// Window offsets `(left, right)`: the window of `t` covers `t−left ..= t+right`.
    fn offsets(&self) -> (usize, usize) {
        let w = self.params.window;
        match self.params.anchor {
            WindowAnchor::End => (w - 1, 0),
            WindowAnchor::Centre => ((w - 1) / 2, w / 2),
        }
    }

    fn features(&self, z: &[Vec<f64>], q: usize, lens: &[usize]) -> (Vec<f64>, usize) {
        let w = self.params.window;
        let (left, right) = self.offsets();
        let dim = q * w;
        // Pooled std of one-step differences, per column.
        let mut dsd = vec![1.0; q];
        if self.params.standardize && self.params.representation == Representation::Differences {
            let mut s = vec![0.0; q];
            let mut s2 = vec![0.0; q];
            let mut n = 0.0;
            for (zd, &len) in z.iter().zip(lens) {
                for t in 1..len {
                    for j in 0..q {
                        let v = zd[t * q + j] - zd[(t - 1) * q + j];
                        s[j] += v;
                        s2[j] += v * v;
                    }
                    n += 1.0;
                }
            }
            for j in 0..q {
                let m = s[j] / n;
                let v = (s2[j] / n - m * m).max(0.0).sqrt();
                dsd[j] = if v > 1e-12 { v } else { 1.0 };
            }
        }
        let mut f = Vec::new();
        for (zd, &len) in z.iter().zip(lens) {
            for t in left..len - right {
                let s = t - left;
                let e = t + right;
                match self.params.representation {
                    Representation::Stacked => {
                        for u in s..=e {
                            f.extend_from_slice(&zd[u * q..(u + 1) * q]);
                        }
                    }
                    Representation::Differences => {
                        f.extend_from_slice(&zd[t * q..(t + 1) * q]);
                        for u in s + 1..=e {
                            for j in 0..q {
                                f.push((zd[u * q + j] - zd[(u - 1) * q + j]) / dsd[j]);
                            }
                        }
                    }
                }
            }
        }
        (f, dim)
    }

    fn dpgmm(
        &self,
        truncation: usize,
        cov: CovarianceType,
        dof: Option<f64>,
        tag: u64,
    ) -> Result<DpGmm> {
        self.dpgmm_with(truncation, cov, dof, tag, None, 1.0)
    }

    fn dpgmm_with(
        &self,
        truncation: usize,
        cov: CovarianceType,
        dof: Option<f64>,
        tag: u64,
        prior_variance: Option<f64>,
        mean_precision: f64,
    ) -> Result<DpGmm> {
        let p = &self.params;
        let leader_radius = match (prior_variance, p.transition_leader_init) {
            (Some(v), Some(f)) => Some(f * v.sqrt()),
            _ => None,
        };
        DpGmm::new(DpGmmParams {
            leader_radius,
            prior_variance,
            mean_precision,
            truncation,
            concentration: p.concentration,
            estimate_concentration: p.estimate_concentration,
            concentration_shape: p.concentration_shape,
            concentration_rate: p.concentration_rate,
            dof,
            covariance: cov,
            tol: p.tol,
            max_iter: p.max_iter,
            seed: swirl_core::seed::derive(p.seed, tag),
            ..Default::default()
        })
    }

    /// The window features the window DP-GMM clusters (before any kernel
    /// PCA): row-major `n_windows × dim`, pooled over the demonstrations in
    /// the given order. For side-by-side measurements.
    pub fn window_features(&self, demos: &[&dyn Demonstration]) -> Result<(Vec<f64>, usize)> {
        self.check_input(demos)?;
        let cols = self.screen_columns(demos);
        let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();
        Ok(self.features(&cols.z, cols.kept.len(), &lens))
    }

    /// Run Phase I.
    ///
    /// The demonstrations are processed in a canonical order (by length,
    /// then by a hash of their values), so permuting the input permutes
    /// `transitions` and changes nothing else.
    pub fn run(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        let n = self.params.seed_ensemble;
        if n <= 1 {
            return self.run_once(demos);
        }
        // Not on lattice states (`seed_ensemble_lattice`): there the
        // merge snowballs and the number of regions is not stable.
        if !self.params.seed_ensemble_lattice {
            self.check_input(demos)?;
            let kept = self.screen_columns(demos).kept;
            if !kept.is_empty() && on_lattice(demos, &kept) {
                return self.run_once(demos);
            }
        }
        // The pipeline at `n` seeds: the user's, then seeds derived from it.
        // The number of regions most of them find is kept (on a tie, the
        // one nearest the first run's, then the smaller), and the first run
        // that finds it is returned.
        // The runs are independent: they run on the rayon pool, and their
        // results are collected in run order, so the outcome does not
        // depend on the number of threads. The first `n/2 + 1` run first;
        // the others only when those leave the vote open (when they all
        // agree, no later run can change the count kept or the run
        // returned), so the schedule depends on the results alone.
        use rayon::prelude::*;
        let members: Vec<TscSegmenter> = (0..n)
            .map(|r| TscSegmenter {
                params: SegmentParams {
                    seed: if r == 0 {
                        self.params.seed
                    } else {
                        swirl_core::seed::derive(self.params.seed, ENSEMBLE_TAG + r as u64)
                    },
                    seed_ensemble: 1,
                    ..self.params.clone()
                },
            })
            .collect();
        // Owned copies, which can be shared between threads (the
        // pipeline works on copies anyway).
        let owned: Vec<swirl_core::Trajectory> = demos
            .iter()
            .map(|d| swirl_core::Trajectory::from_demo(*d))
            .collect();
        let batch = |ms: &[TscSegmenter]| -> Result<Vec<Segmentation>> {
            let results: Vec<Result<Segmentation>> = ms
                .par_iter()
                .map(|m| m.run_once(&swirl_core::as_dyn(&owned)))
                .collect();
            // The first error in run order, whatever finished first.
            results.into_iter().collect()
        };
        let first = n / 2 + 1;
        let mut runs = batch(&members[..first])?;
        if !ensemble_decided(&runs.iter().map(|s| s.len()).collect::<Vec<_>>(), n) {
            runs.extend(batch(&members[first..])?);
        }
        let counts: Vec<usize> = runs.iter().map(|s| s.len()).collect();
        let best = ensemble_vote(&counts);
        let chosen = counts.iter().position(|&c| c == best).unwrap_or(0);
        let mut seg = runs.swap_remove(chosen);
        // No count found by most runs: the result depends on the seed.
        let majority = 2 * counts.iter().filter(|&&c| c == best).count() > counts.len();
        if !majority
            && let Some(w) = seg
                .diagnostics
                .get_mut("warnings")
                .and_then(|w| w.as_array_mut())
        {
            let found: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
            w.push(json!(format!(
                "{UNSTABLE_COUNT}: the seed ensemble's runs found {} regions; the first run's is returned, and another --seed can give another number",
                found.join(" / ")
            )));
        }
        if let Some(o) = seg.diagnostics.as_object_mut() {
            o.insert(
                "seed_ensemble".into(),
                json!({"region_counts": counts, "chosen": chosen}),
            );
            o.insert(
                "params".into(),
                serde_json::to_value(&self.params).unwrap_or_default(),
            );
        }
        Ok(seg)
    }

    fn run_once(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        self.check_input(demos)?;
        // Exact repeats of the first and the last state (holding perfectly
        // still) are left out before anything else, so they change nothing.
        let min_len = self.params.window.max(2);
        let strips: Vec<(usize, usize)> = demos.iter().map(|d| exact_hold(*d, min_len)).collect();
        let owned: Vec<swirl_core::Trajectory> = demos
            .iter()
            .zip(&strips)
            .map(|(d, &(a, b))| swirl_core::Trajectory::from_demo(*d).slice(a..b + 1))
            .collect();
        let stripped: Vec<&dyn Demonstration> = swirl_core::as_dyn(&owned);
        let demos_in = demos;
        let demos = &stripped[..];
        // The key hashes each demonstration's values standardized by its own
        // mean and deviation: independent of the other demonstrations and of
        // their order, and unchanged when a column is rescaled (exactly, by a
        // power of two).
        let keys: Vec<(usize, u64)> = demos
            .iter()
            .map(|d| {
                let p = d.dim();
                let n = d.len() as f64;
                let mut mean = vec![0.0; p];
                for t in 0..d.len() {
                    for (j, v) in d.state(t).iter().enumerate() {
                        mean[j] += v;
                    }
                }
                mean.iter_mut().for_each(|m| *m /= n);
                let mut sd = vec![0.0; p];
                for t in 0..d.len() {
                    for (j, v) in d.state(t).iter().enumerate() {
                        sd[j] += (v - mean[j]).powi(2);
                    }
                }
                sd.iter_mut().for_each(|v| *v = (*v / n).sqrt());
                let mut h: u64 = 0xCBF2_9CE4_8422_2325;
                for t in 0..d.len() {
                    for (j, v) in d.state(t).iter().enumerate() {
                        if sd[j] > 0.0 {
                            h ^= ((v - mean[j]) / sd[j]).to_bits();
                            h = h.wrapping_mul(0x0000_0100_0000_01B3);
                        }
                    }
                }
                (d.len(), h)
            })
            .collect();
        let mut order: Vec<usize> = (0..demos.len()).collect();
        order.sort_by_key(|&i| (keys[i], i));
        let sorted: Vec<&dyn Demonstration> = order.iter().map(|&i| stripped[i]).collect();
        let offsets: Vec<usize> = order.iter().map(|&i| strips[i].0).collect();
        let mut seg = self.run_ordered(&sorted, &offsets)?;
        // Back to the caller's order.
        let mut transitions = vec![Vec::new(); demos.len()];
        let mut detected = vec![serde_json::Value::Null; demos.len()];
        let mut kept = vec![serde_json::Value::Null; demos.len()];
        let get = |key: &str| {
            seg.diagnostics
                .get(key)
                .and_then(|v| v.as_array())
                .cloned()
                .unwrap_or_default()
        };
        let (det, kst) = (get("transitions_detected"), get("kept_steps"));
        for (k, &i) in order.iter().enumerate() {
            transitions[i] = std::mem::take(&mut seg.transitions[k]);
            if let Some(v) = det.get(k) {
                detected[i] = v.clone();
            }
            if let Some(v) = kst.get(k) {
                kept[i] = v.clone();
            }
        }
        seg.transitions = transitions;
        seg.lengths = demos_in.iter().map(|d| d.len()).collect();
        seg.sources = demos_in.iter().map(|d| d.source().to_string()).collect();
        if let Some(o) = seg.diagnostics.as_object_mut() {
            o.insert(
                "transitions_detected".into(),
                serde_json::Value::Array(detected),
            );
            o.insert("kept_steps".into(), serde_json::Value::Array(kept));
        }
        Ok(seg)
    }

    fn run_ordered(&self, demos: &[&dyn Demonstration], offsets: &[usize]) -> Result<Segmentation> {
        let prm = &self.params;
        let n_demos = demos.len();
        let p_all = demos[0].dim();
        let mut cols = self.screen_columns(demos);
        let q = cols.kept.len();
        let lens0: Vec<usize> = demos.iter().map(|d| d.len()).collect();
        // Dwell at the start and the end, judged on the kept columns.
        let min_len = prm.window.max(2) + 1;
        // Whether the demonstrations dwell at an end is decided on all of
        // them (the median stillness of their end states); each one's dwell
        // then extends by its own deviation.
        let n0 = prm.dwell_min_steps;
        // At high noise the end-dwell spread bound follows the step noise
        // (`denoise_dwell`), judged on the series before any dwell is left out.
        // Lattice states (grid cells) are never smoothed; leaving out a
        // dwell only removes rows, so this is decided once, here.
        let lattice = prm.denoise_ratio.is_some() && q > 0 && on_lattice(demos, &cols.kept);
        let spread_bound = {
            let fixed = prm.dwell_max_spread;
            let noisy = match (prm.denoise_dwell, prm.denoise_ratio) {
                (Some(c), Some(r0)) if q > 0 && !lattice => {
                    let (rho, s2) = noise_stats(&cols.z, q);
                    (rho > r0 || prm.denoise_dwell_any).then(|| c * s2.sqrt())
                }
                _ => None,
            };
            noisy.map_or(fixed, |v| v.max(fixed)) * (q as f64).sqrt()
        };
        let decide = |at_end: bool| -> Vec<Option<f64>> {
            if !prm.trim_dwell || q == 0 {
                return vec![None; n_demos];
            }
            let st: Vec<Option<(f64, f64)>> = cols
                .z
                .iter()
                .map(|z| {
                    end_stats(
                        z,
                        q,
                        if at_end { n0 } else { prm.dwell_start_steps },
                        min_len,
                        at_end,
                    )
                })
                .collect();
            // At the end, a drift small beside the arrival ball is still
            // (`dwell_max_drift`), however small the noise.
            let drift_bound = prm
                .dwell_max_drift
                .zip(prm.arrival_radius)
                .filter(|_| at_end)
                .map(|(f, r)| f * r);
            let st: Vec<Option<(f64, f64)>> = st
                .into_iter()
                .map(|s| {
                    s.map(|(ratio, sd)| {
                        let still = drift_bound.is_some_and(|b| ratio * sd <= b);
                        (if still { 0.0 } else { ratio }, sd)
                    })
                })
                .collect();
            let mut r: Vec<f64> = st
                .iter()
                .map(|s| s.map_or(f64::INFINITY, |s| s.0))
                .collect();
            r.sort_by(|a, b| a.total_cmp(b));
            let med = r[(r.len() - 1) / 2];
            // The median deviation of the end states, for the spread test
            // decided on all demonstrations.
            let mut sds: Vec<f64> = st
                .iter()
                .map(|s| s.map_or(f64::INFINITY, |s| s.1))
                .collect();
            sds.sort_by(|a, b| a.total_cmp(b));
            let med_sd = sds[(sds.len() - 1) / 2];
            let each = if at_end { prm.dwell_spread_each } else { None };
            st.iter()
                .map(|s| {
                    s.filter(|&(ratio, _)| {
                        if at_end || !prm.dwell_start_each {
                            med <= prm.dwell_max_trend && ratio <= prm.dwell_max_trend_each
                        } else {
                            ratio <= prm.dwell_max_trend_each
                        }
                    })
                    // A dwell stays within a small part of the data's spread
                    // (the kept columns are standardized: √q in all).
                    .filter(|&(_, sd)| {
                        within_spread(
                            prm.dwell_radius * sd,
                            prm.dwell_radius * med_sd,
                            if at_end || prm.denoise_dwell_start {
                                spread_bound
                            } else {
                                prm.dwell_max_spread * (q as f64).sqrt()
                            },
                            each,
                        )
                    })
                    .map(|s| s.1)
                })
                .collect()
        };
        let starts = if prm.dwell_start {
            decide(false)
        } else {
            vec![None; n_demos]
        };
        let ends = decide(true);
        // The end arrival of noisy demonstrations on smoothed states
        // (`end_arrival_smooth`), judged before any dwell is left out.
        // Whether the smoothing of high noise applies to the whole
        // demonstrations (before any dwell is left out); computed only
        // for the options below that ask.
        let noisy = std::cell::OnceCell::new();
        let noisy = || {
            *noisy.get_or_init(|| match prm.denoise_ratio {
                Some(r0) if q > 0 && !lattice => noise_ratio(&cols.z, q) > r0,
                _ => false,
            })
        };
        let end_smooth = prm.end_arrival_smooth.filter(|&w| w > 1 && noisy());
        let time_only = prm.end_arrival_smooth_time_only;
        // A sustained entry into the hold's ball (`end_arrival_sustain`),
        // at any noise or only where the smoothing of high noise applies.
        let sustain = prm
            .end_arrival_sustain
            .filter(|_| !prm.end_arrival_sustain_noisy || noisy());
        let mut end_times: Vec<Option<usize>> = vec![None; n_demos];
        // The end arrival as the knee of the approach (`end_arrival_hinge`).
        let hinge = prm.end_arrival_hinge && !lattice && (!prm.end_arrival_hinge_noisy || noisy());
        let trims: Vec<(usize, usize)> = cols
            .z
            .iter()
            .enumerate()
            .map(|(i, z)| {
                if q > 0 {
                    // `end`: the hold's deviation for the still run; `hold`:
                    // the one the arrival radius widens to.
                    let bounds_with = |z: &[f64], end: Option<f64>, hold: Option<f64>| {
                        dwell_bounds(
                            z,
                            q,
                            min_len,
                            prm.dwell_radius,
                            starts[i],
                            end,
                            prm.arrival_radius.map(|r| {
                                (
                                    arrival_within(r, hold, prm.arrival_noise),
                                    prm.dwell_min_steps,
                                    sustain,
                                )
                            }),
                        )
                    };
                    let kept = bounds_with(z, ends[i], ends[i]);
                    let kept = match (end_smooth, ends[i]) {
                        (Some(w), Some(_)) => {
                            let zs = moving_average(z, q, w, DenoiseEdges::Cut);
                            // The hold's deviation on the smoothed states.
                            let sd = end_stats(&zs, q, n0, min_len, true)
                                .map(|s| s.1)
                                .or(ends[i]);
                            let hold = if prm.end_arrival_smooth_radius_states {
                                ends[i]
                            } else {
                                sd
                            };
                            let (_, b) = bounds_with(&zs, sd, hold);
                            if time_only {
                                // Only the last time moves (step 16).
                                end_times[i] = b.checked_sub(kept.0);
                                kept
                            } else if b + 1 >= kept.0 + min_len {
                                (kept.0, b)
                            } else {
                                kept
                            }
                        }
                        _ => kept,
                    };
                    if hinge && ends[i].is_some() {
                        let knee = end_knee(z, q, kept.1, prm.dwell_min_steps);
                        end_times[i] = knee.checked_sub(kept.0);
                    }
                    kept
                } else {
                    (0, lens0[i] - 1)
                }
            })
            .collect();
        for (z, &(a, b)) in cols.z.iter_mut().zip(&trims) {
            if q > 0 {
                *z = z[a * q..(b + 1) * q].to_vec();
            }
        }
        let owned: Vec<swirl_core::Trajectory> = demos
            .iter()
            .zip(&trims)
            .map(|(d, &(a, b))| swirl_core::Trajectory::from_demo(*d).slice(a..b + 1))
            .collect();
        let demos: &[&dyn Demonstration] = &swirl_core::as_dyn(&owned);
        let off: Vec<usize> = offsets.iter().zip(&trims).map(|(o, t)| o + t.0).collect();
        let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();

        let (left, right) = self.offsets();
        let mut warnings: Vec<String> = cols
            .dropped
            .iter()
            .map(|c| match c.reason {
                "constant" => format!("column `{}` is constant; left out of the clustering", c.column),
                "velocity" => format!(
                    "column `{}` is a linear function of the others at t and t-1 (a velocity); left out of the clustering",
                    c.column
                ),
                _ => format!("column `{}` is temporally white (noise); left out of the clustering", c.column),
            })
            .collect();
        let mut diag = serde_json::Map::new();

        // The series the window features and the merge's laws see: the
        // kept columns, smoothed when they are noisy (`denoise_ratio`).
        // The noise ratio of the kept columns (continuous states only).
        let rho = (q > 0
            && !lattice
            && (prm.denoise_ratio.is_some() || prm.merge_union_each_ratio.is_some()))
        .then(|| noise_ratio(&cols.z, q));
        let zf: std::borrow::Cow<'_, [Vec<f64>]> = match (prm.denoise_ratio, rho) {
            (Some(r0), Some(rho)) => {
                if rho > r0 {
                    let width = match prm.denoise_wide {
                        Some((r1, w1)) if rho > r1 => w1,
                        _ => prm.denoise_width,
                    };
                    diag.insert(
                        "denoised".into(),
                        json!({"noise_ratio": rho, "width": width}),
                    );
                    cols.z
                        .iter()
                        .map(|z| moving_average(z, q, width, prm.denoise_edges))
                        .collect::<Vec<_>>()
                        .into()
                } else {
                    cols.z.as_slice().into()
                }
            }
            _ => cols.z.as_slice().into(),
        };
        // Whether the smoothing of high noise is on.
        let denoised = matches!(zf, std::borrow::Cow::Owned(_));

        // Per-demo window labels (window index i ↔ time t = i + left).
        let mut labels: Vec<Vec<usize>> = Vec::with_capacity(n_demos);
        if q == 0 {
            warnings.push(
                "no informative column: only the ends of the demonstrations are transitions".into(),
            );
            for &len in &lens {
                labels.push(vec![0; len - left - right]);
            }
        } else {
            let (mut feats, mut fdim) =
                self.features(if prm.denoise_features { &zf } else { &cols.z }, q, &lens);
            if let Kernel::Rbf { gamma } = prm.kernel {
                let e = kpca::embed(
                    &feats,
                    fdim,
                    &kpca::KpcaParams {
                        gamma,
                        components: prm.kpca_components.unwrap_or(fdim),
                        exact_max: prm.kpca_exact_max,
                        landmarks: prm.kpca_landmarks,
                        seed: swirl_core::seed::derive_str(prm.seed, "kpca"),
                    },
                )?;
                diag.insert(
                    "kpca".into(),
                    json!({"method": e.method, "gamma": e.gamma, "components": e.components, "eigenvalues": e.eigenvalues}),
                );
                feats = e.data;
                fdim = e.components;
            }
            let gm = self.dpgmm(
                prm.truncation,
                CovarianceType::Full,
                Some(prm.dof.value(fdim)),
                1,
            )?;
            let mut fit = gm.fit(&feats, fdim)?;
            // Restarts from other seeds (`window_restarts`): the fit with the
            // largest evidence bound is kept (the first on a tie).
            for r in 1..prm.window_restarts.max(1) {
                let other = self
                    .dpgmm(
                        prm.truncation,
                        CovarianceType::Full,
                        Some(prm.dof.value(fdim)),
                        1000 + r as u64,
                    )?
                    .fit(&feats, fdim)?;
                let bound = |f: &crate::dpgmm::DpGmmFit| {
                    f.elbo.last().copied().unwrap_or(f64::NEG_INFINITY)
                };
                if bound(&other) > bound(&fit) {
                    fit = other;
                }
            }
            let flat = if prm.weight_mass < 1.0 {
                fit.labels_within_mass(prm.weight_mass)
            } else {
                fit.labels.clone()
            };
            diag.insert(
                "window_dpgmm".into(),
                json!({
                    "windows": fit.labels.len(),
                    "feature_dim": fdim,
                    "effective_components": fit.effective_components,
                    "iterations": fit.elbo.len() - 1,
                    "converged": fit.converged,
                    "concentration": fit.concentration,
                    "elbo": fit.elbo.last(),
                }),
            );
            let mut off = 0;
            for &len in &lens {
                let nw = len - left - right;
                labels.push(flat[off..off + nw].to_vec());
                off += nw;
            }
        }
        if prm.smooth_single_flips {
            labels.iter_mut().for_each(|l| smooth(l));
        }
        if prm.merge && q > 0 {
            // Lattice states (grid cells) move a cell a step and turn by
            // whole cells: the smooth-pass test does not apply to them.
            let smooth_lattice = prm.merge_smooth_pass.is_some()
                && (lattice || (prm.denoise_ratio.is_none() && on_lattice(demos, &cols.kept)));
            let each = prm.merge_union_each.filter(|_| {
                denoised
                    || !prm.merge_union_each_noisy
                    || prm
                        .merge_union_each_ratio
                        .is_some_and(|r| rho.is_some_and(|rho| rho > r))
            });
            let merges = self.merge(
                &mut labels,
                if prm.denoise_merge { &zf } else { &cols.z },
                (&cols.z, each, !smooth_lattice),
                q,
            );
            diag.insert("merges".into(), json!(merges));
            if prm.smooth_single_flips {
                labels.iter_mut().for_each(|l| smooth(l));
            }
        }
        if let (Some(m), true) = (prm.refine_boundaries, q > 0) {
            let moved = self.refine_boundaries(
                &mut labels,
                if prm.denoise_merge { &zf } else { &cols.z },
                q,
                m,
            );
            diag.insert("boundaries_moved".into(), json!(moved));
        }
        let min_segment = match prm.denoise_min_segment {
            Some(m) if denoised => m.max(prm.min_segment),
            _ => prm.min_segment,
        };
        if min_segment > 1 {
            labels.iter_mut().for_each(|l| absorb_short(l, min_segment));
        }
        if std::env::var_os("SWIRL_DEBUG_RUNS").is_some() {
            for (d, l) in labels.iter().enumerate() {
                let mut runs = Vec::new();
                let mut s0 = 0;
                for k in 1..=l.len() {
                    if k == l.len() || l[k] != l[k - 1] {
                        runs.push(format!("{}@{}+{}", l[s0], s0 + left + right, k - s0));
                        s0 = k;
                    }
                }
                eprintln!("runs demo {d}: {}", runs.join(" "));
            }
        }
        let mut distinct: Vec<usize> = labels.iter().flatten().cloned().collect();
        distinct.sort_unstable();
        distinct.dedup();
        diag.insert("window_clusters".into(), json!(distinct.len()));

        // Transitions.
        let mut trans: Vec<Transition> = Vec::new();
        let mut stops_added = 0usize;
        // Not at high noise when `stop_transitions_quiet` says so.
        let quiet = !(prm.stop_transitions_quiet && denoised);
        let stop_rho = prm.stop_transitions.filter(|_| {
            q > 0
                && !lattice
                && !(prm.denoise_ratio.is_none() && on_lattice(demos, &cols.kept))
                && quiet
        });
        for (i, l) in labels.iter().enumerate() {
            let len = lens[i];
            let mut ts: Vec<usize> = Vec::new();
            for k in 1..l.len().saturating_sub(1) {
                if l[k] != l[k + 1] {
                    let t = k + left;
                    if t + 1 < len {
                        ts.push(t);
                    }
                }
            }
            // A full stop between two motions inside a run
            // (`stop_transitions`).
            if let Some(rho) = stop_rho {
                let mut bounds = vec![left];
                bounds.extend(ts.iter().copied());
                bounds.push(len - 1);
                let stops: Vec<usize> = bounds
                    .windows(2)
                    .filter_map(|w| {
                        full_stop(
                            &zf[i],
                            q,
                            w[0],
                            w[1],
                            rho,
                            prm.stop_transitions_turn
                                .map(|c| (c, prm.stop_transitions_turn_steps)),
                        )
                    })
                    .collect();
                stops_added += stops.len();
                ts.extend(stops);
                ts.sort_unstable();
            }
            trans.extend(ts.into_iter().map(|t| Transition { demo: i, t }));
            if prm.end_transitions {
                trans.push(Transition {
                    demo: i,
                    t: len - 1,
                });
            }
        }
        if prm.stop_transitions.is_some() {
            diag.insert("stop_transitions".into(), json!(stops_added));
        }
        diag.insert(
            "transitions_detected".into(),
            json!(
                (0..n_demos)
                    .map(|i| trans.iter().filter(|x| x.demo == i).count())
                    .collect::<Vec<_>>()
            ),
        );
        let (rho, need) = match prm.denoise_prune {
            Some(r) if denoised => SegmentParams {
                prune: Some(r),
                ..prm.clone()
            }
            .prune_rule(n_demos),
            _ => prm.prune_rule(n_demos),
        };
        diag.insert("prune_fraction".into(), json!(rho));
        diag.insert("prune_min_demos".into(), json!(need));

        // State clustering of transition states (standardized kept columns).
        let qs = q.max(1);
        let tstate = |x: &Transition| -> Vec<f64> {
            if q == 0 {
                vec![0.0]
            } else {
                cols.z[x.demo][x.t * q..(x.t + 1) * q].to_vec()
            }
        };
        let mut clusters: Vec<Vec<usize>> = Vec::new(); // indices into trans
        if !trans.is_empty() {
            let data: Vec<f64> = trans.iter().flat_map(tstate).collect();
            let sl = if trans.len() == 1 || q == 0 {
                vec![0; trans.len()]
            } else {
                let gm = self.dpgmm_with(
                    prm.truncation.min(trans.len()),
                    prm.transition_covariance,
                    Some(prm.dof.value(qs).max(qs as f64 + 1.0)),
                    2,
                    if prm.standardize {
                        Some(transition_sd(prm, q).powi(2))
                    } else {
                        None
                    },
                    if prm.standardize {
                        prm.transition_mean_precision
                    } else {
                        1.0
                    },
                )?;
                gm.fit(&data, qs)?.labels
            };
            let ns = sl.iter().max().map_or(0, |m| m + 1);
            let mut state_clusters: Vec<Vec<usize>> = vec![Vec::new(); ns];
            for (i, &l) in sl.iter().enumerate() {
                state_clusters[l].push(i);
            }
            state_clusters.retain(|c| !c.is_empty());
            diag.insert("state_clusters".into(), json!(state_clusters.len()));
            let mut splits = 0;
            for (ci, members) in state_clusters.into_iter().enumerate() {
                let split = match prm.time_split {
                    TimeSplit::Never => false,
                    TimeSplit::Always => members.len() > 1,
                    TimeSplit::Revisit => revisits(&members, &trans, &sl),
                };
                if !split {
                    clusters.push(members);
                    continue;
                }
                splits += 1;
                // Time DP-GMM, times slightly jittered so the variance is never zero.
                let mut rng =
                    swirl_core::seed::rng(swirl_core::seed::derive(prm.seed, 100 + ci as u64));
                let times: Vec<f64> = members
                    .iter()
                    .map(|&m| {
                        let z: f64 =
                            rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                        split_time(&trans[m], &lens, normalized_split(prm, q)) + 1e-3 * z
                    })
                    .collect();
                let gm = self.dpgmm(
                    prm.truncation.min(members.len()),
                    CovarianceType::Full,
                    None,
                    200 + ci as u64,
                )?;
                let tl = gm.fit(&times, 1)?.labels;
                let nt = tl.iter().max().map_or(0, |m| m + 1);
                let mut sub: Vec<Vec<usize>> = vec![Vec::new(); nt];
                for (k, &l) in tl.iter().enumerate() {
                    sub[l].push(members[k]);
                }
                clusters.extend(sub.into_iter().filter(|s| !s.is_empty()));
            }
            diag.insert("time_splits".into(), json!(splits));
        }

        // Pruning.
        let mut pruned = Vec::new();
        clusters.retain(|c| {
            let mut ds: Vec<usize> = c.iter().map(|&m| trans[m].demo).collect();
            ds.sort_unstable();
            ds.dedup();
            let keep = ds.len() >= need;
            if !keep {
                pruned.push(json!({"transitions": c.len(), "demos": ds.len()}));
            }
            keep
        });
        diag.insert("pruned".into(), json!(pruned));
        // Every demonstration ends at the task's goal: when the end states
        // were split into clusters that were all pruned, they form one.
        if prm.end_transitions {
            let is_end = |m: usize| trans[m].t + 1 == lens[trans[m].demo];
            if !clusters.iter().any(|c| c.iter().any(|&m| is_end(m))) {
                clusters.push((0..trans.len()).filter(|&m| is_end(m)).collect());
                diag.insert("end_cluster_restored".into(), json!(true));
            }
        }
        if clusters.is_empty() {
            warnings.push(format!(
                "no region: no cluster of transition states holds transitions of {need} of the \
                 {n_demos} demonstrations (lower `prune`, or turn `end_transitions` on)"
            ));
        }

        // Per cluster: representatives (one per demo) and order.
        let mut pooled_mean = vec![0.0; p_all];
        let mut pooled_var = vec![0.0; p_all];
        {
            let total: usize = lens.iter().sum();
            for d in demos {
                for t in 0..d.len() {
                    for (j, v) in d.state(t).iter().enumerate() {
                        pooled_mean[j] += v / total as f64;
                    }
                }
            }
            for d in demos {
                for t in 0..d.len() {
                    for (j, v) in d.state(t).iter().enumerate() {
                        pooled_var[j] += (v - pooled_mean[j]).powi(2) / total as f64;
                    }
                }
            }
        }
        struct Draft {
            members: Vec<usize>,
            reps: Vec<Option<usize>>, // per demo, index into trans
            order_key: f64,
        }
        let mut drafts: Vec<Draft> = Vec::new();
        for c in clusters {
            // Cluster centre in the standardized state space.
            let mut centre = vec![0.0; qs];
            for &m in &c {
                for (a, v) in centre.iter_mut().zip(tstate(&trans[m])) {
                    *a += v / c.len() as f64;
                }
            }
            let mut reps: Vec<Option<usize>> = vec![None; n_demos];
            let is_end = |m: usize| trans[m].t + 1 == lens[trans[m].demo];
            let end_rep = end_representative(prm, q);
            let slow = prm.slow_representative_1d && q == 1;
            for &m in &c {
                let d = trans[m].demo;
                if end_rep && reps[d].is_some_and(is_end) {
                    continue;
                }
                if end_rep && is_end(m) {
                    reps[d] = Some(m);
                    continue;
                }
                let dist = |k: usize| -> f64 {
                    tstate(&trans[k])
                        .iter()
                        .zip(&centre)
                        .map(|(a, b)| (a - b).powi(2))
                        .sum()
                };
                let share = |k: usize| -> f64 {
                    step_share(
                        &cols.z[trans[k].demo],
                        q,
                        trans[k].t,
                        prm.arrival_slowdown_near,
                    )
                    .unwrap_or(f64::INFINITY)
                };
                match reps[d] {
                    None => reps[d] = Some(m),
                    Some(o) => {
                        let better = if slow {
                            match share(m).total_cmp(&share(o)) {
                                std::cmp::Ordering::Less => true,
                                std::cmp::Ordering::Greater => false,
                                std::cmp::Ordering::Equal => dist(m) < dist(o),
                            }
                        } else {
                            dist(m) < dist(o)
                        };
                        if better {
                            reps[d] = Some(m)
                        }
                    }
                }
            }
            let mut ts: Vec<f64> = reps
                .iter()
                .flatten()
                .map(|&m| trans[m].t as f64 / (lens[trans[m].demo] - 1) as f64)
                .collect();
            ts.sort_by(|a, b| a.total_cmp(b));
            let med = if ts.len() % 2 == 1 {
                ts[ts.len() / 2]
            } else {
                0.5 * (ts[ts.len() / 2 - 1] + ts[ts.len() / 2])
            };
            drafts.push(Draft {
                members: c,
                reps,
                order_key: med,
            });
        }
        drafts.sort_by(|a, b| a.order_key.total_cmp(&b.order_key));
        // In one dimension, a region where the demonstrations do not slow
        // down is not an arrival (a speed change inside a segment).
        let slowdown = if q == 1 {
            prm.arrival_slowdown_1d
        } else {
            prm.arrival_slowdown_nd.filter(|_| q > 1)
        };
        if let Some(f) = slowdown {
            let near = prm.arrival_slowdown_near;
            let last = drafts.len().saturating_sub(1);
            let mut k = 0;
            let mut dropped = 0;
            drafts.retain(|dr| {
                let keep = k == last || {
                    let mut r: Vec<f64> = dr
                        .reps
                        .iter()
                        .flatten()
                        .filter_map(|&m| step_share(&cols.z[trans[m].demo], q, trans[m].t, near))
                        .collect();
                    r.sort_by(|a, b| a.total_cmp(b));
                    r.is_empty() || r[(r.len() - 1) / 2] <= f
                };
                k += 1;
                dropped += !keep as usize;
                keep
            });
            diag.insert("not_slowing".into(), json!(dropped));
        }
        // A region whose times the demonstrations pass without turning or
        // slowing down is a cut inside one reach.
        if let Some(limits) = prm
            .region_smooth_pass
            .filter(|_| q >= 2 || (q == 1 && prm.region_smooth_pass_1d))
        {
            let last = drafts.len().saturating_sub(1);
            let mut k = 0;
            let mut dropped = 0;
            drafts.retain(|dr| {
                let keep = k == last || {
                    let (mut p, mut n) = (0usize, 0usize);
                    for &m in dr.reps.iter().flatten() {
                        n += 1;
                        p += usize::from(passes_smoothly(
                            &cols.z[trans[m].demo],
                            q,
                            trans[m].t,
                            prm.merge_context,
                            limits,
                            None,
                        ));
                    }
                    !(n >= 2 && 3 * p >= 2 * n)
                };
                k += 1;
                dropped += !keep as usize;
                keep
            });
            diag.insert("passed_smoothly".into(), json!(dropped));
        }

        // Representatives in task order: for every demonstration, one
        // transition per region with increasing times, the set closest to
        // the regions' centres in total (a region may be skipped, at the cost
        // of a transition three prior deviations from its centre).
        if prm.ordered_representatives && !drafts.is_empty() {
            let greedy_reps: Vec<Vec<Option<usize>>> =
                drafts.iter().map(|d| d.reps.clone()).collect();
            let centres: Vec<Vec<f64>> = drafts
                .iter()
                .map(|dr| {
                    let mut c = vec![0.0; qs];
                    for &m in &dr.members {
                        for (a, v) in c.iter_mut().zip(tstate(&trans[m])) {
                            *a += v / dr.members.len() as f64;
                        }
                    }
                    c
                })
                .collect();
            let miss = 9.0 * qs.max(1) as f64 * transition_sd(prm, q).powi(2);
            for i in 0..n_demos {
                // Candidates per region: this demonstration's members, by time.
                let cands: Vec<Vec<(usize, usize, f64)>> = drafts
                    .iter()
                    .zip(&centres)
                    .map(|(dr, c)| {
                        let mut v: Vec<(usize, usize, f64)> = dr
                            .members
                            .iter()
                            .filter(|&&m| trans[m].demo == i)
                            .map(|&m| {
                                let d2 = tstate(&trans[m])
                                    .iter()
                                    .zip(c)
                                    .map(|(a, b)| (a - b).powi(2))
                                    .sum::<f64>();
                                (m, trans[m].t, d2)
                            })
                            .collect();
                        v.sort_by_key(|x| x.1);
                        v
                    })
                    .collect();
                let picks = ordered_picks(&cands, miss);
                for (dr, pick) in drafts.iter_mut().zip(picks) {
                    dr.reps[i] = pick;
                }
            }
            // A region no demonstration could take in order keeps its
            // nearest transitions (its times then come from the entry test).
            for (dr, greedy) in drafts.iter_mut().zip(greedy_reps) {
                if dr.reps.iter().all(|r| r.is_none()) {
                    dr.reps = greedy;
                }
            }
        }

        // Regions in the original feature space.
        let chi = swirl_core::stats::chi2_quantile(prm.region_probability, p_all);
        let mut regions = Vec::with_capacity(drafts.len());
        for dr in &drafts {
            let shapes: Vec<usize> = if prm.representative {
                dr.reps.iter().flatten().cloned().collect()
            } else {
                dr.members.clone()
            };
            let rows: Vec<f64> = shapes
                .iter()
                .flat_map(|&m| demos[trans[m].demo].state(trans[m].t).to_vec())
                .collect();
            let mean = swirl_core::stats::mean(&rows, p_all);
            let mut cov = swirl_core::stats::covariance(&rows, p_all);
            for j in 0..p_all {
                cov[j * p_all + j] += prm.region_ridge * pooled_var[j]
                    + 1e-9 * (pooled_var[j] + pooled_mean[j].powi(2)).max(1e-12);
            }
            let times: Vec<f64> = shapes
                .iter()
                .map(|&m| (trans[m].t + off[trans[m].demo]) as f64)
                .collect();
            let lo = times.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = times.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let r = EllipsoidRegion::new(mean, cov, [lo, hi], Some(chi))
                .map_err(|e| SegmentError::Numeric(e.to_string()))?;
            regions.push(r);
        }

        // Per-demo transition times, in region order, non-decreasing.
        let mut transitions = Vec::with_capacity(n_demos);
        // The regions an entry is tested against: the marginals on the kept
        // columns, or the regions themselves.
        let use_kept = prm.entry_kept_columns && !cols.kept.is_empty() && cols.kept.len() < p_all;
        let marginals: Vec<EllipsoidRegion> = if use_kept {
            regions
                .iter()
                .map(|r| r.marginal(&cols.kept))
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| SegmentError::Numeric(e.to_string()))?
        } else {
            Vec::new()
        };
        let entry_regions: &[EllipsoidRegion] = if use_kept { &marginals } else { &regions };
        // The pause test's widening at an intermediate sub-goal.
        let pause_noise = match prm.denoise_pause_noise {
            Some(f) if denoised => Some(f),
            _ => prm.pause_noise,
        };
        // The hold radius of `two_law_still`.
        let still = prm.arrival_radius.filter(|_| prm.two_law_still);
        for (i, d) in demos.iter().enumerate() {
            let len = d.len();
            let mut out = Vec::with_capacity(regions.len());
            let mut prev: Option<usize> = None;
            // Per time: whether the pause and ramp tests left it as it was.
            let mut untested: Vec<bool> = Vec::with_capacity(regions.len());
            // The state as the entry test sees it (a copy only for the marginals).
            let sub = |t: usize| -> std::borrow::Cow<'_, [f64]> {
                let s = d.state(t);
                if use_kept {
                    std::borrow::Cow::Owned(cols.kept.iter().map(|&j| s[j]).collect())
                } else {
                    std::borrow::Cow::Borrowed(s)
                }
            };
            for (dr, reg) in drafts.iter().zip(entry_regions) {
                let after = prev.map_or(0, |p| p + 1).min(len - 1);
                let own = if prm.own_transitions {
                    dr.reps[i].map(|m| trans[m].t).filter(|&t| t >= after)
                } else {
                    None
                };
                let t = own.unwrap_or_else(|| {
                    (after..len)
                        .find(|&t| reg.contains(&sub(t)))
                        .unwrap_or_else(|| {
                            // Closest approach after the previous transition.
                            (after..len)
                                .min_by(|&a, &b| {
                                    reg.distance(&sub(a)).total_cmp(&reg.distance(&sub(b)))
                                })
                                .unwrap_or(len - 1)
                        })
                });
                // The sharpest turn near this time (`corner_time`).
                let t = match prm.corner_time {
                    Some((k, m, c))
                        if q >= 2
                            && !lattice
                            && out.len() + 1 < drafts.len()
                            && !(prm.corner_quiet && denoised) =>
                    {
                        corner_near(
                            &cols.z[i],
                            q,
                            t,
                            after,
                            (k, m, c),
                            prm.corner_steady,
                            prm.corner_at_speed,
                        )
                    }
                    _ => t,
                };
                let t_raw = t;
                // A pause before this time: report the arrival, the first
                // step of the still run that ends here.
                let t = if prm.trim_dwell
                    && prm.dwell_pauses
                    && q > 0
                    && t + 1 < len
                    && t + 1 >= after + n0
                {
                    match still_stats(&cols.z[i], q, t + 1 - n0, t) {
                        Some((ratio, sd)) if ratio <= prm.pause_max_trend => {
                            still_run(&cols.z[i], q, t, false, prm.dwell_radius * sd).max(after)
                        }
                        _ => t,
                    }
                } else {
                    t
                };
                // A pause at an intermediate sub-goal: the arrival, the
                // first step near where the demonstration held.
                let t = match (prm.pause_min_steps, prm.arrival_radius) {
                    (Some(m), Some(r)) if q > 0 && t + 1 < len && out.len() + 1 < drafts.len() => {
                        let pause = |at: usize, noise: Option<f64>| {
                            pause_arrival(&cols.z[i], q, at, after, r, m, noise, prm.pause_smooth)
                        };
                        let moved = pause(t, pause_noise);
                        // A pause before a start from rest: the test again
                        // at the state the demonstration started from, its
                        // ball widened with the noise when
                        // `pause_after_ramp_noise` says so.
                        match prm.pause_after_ramp {
                            Some(f) if moved == t && (prm.pause_after_ramp_noisy || !denoised) => {
                                let (stop, climb) = prm
                                    .pause_after_ramp_start
                                    .map_or((None, None), |(rho, gamma)| (Some(rho), Some(gamma)));
                                let noise = prm.pause_after_ramp_noise.or(prm.pause_noise);
                                let retest = |at: usize| pause(at, noise);
                                pause_before_start(&zf[i], q, t, after, retest, (f, stop, climb))
                            }
                            _ => moved,
                        }
                    }
                    _ => t,
                };
                // A start from rest just before this time: the state it
                // started from.
                let t = match prm.arrival_ramp {
                    Some(f) if q > 0 && out.len() + 1 < drafts.len() => {
                        let moved = ramp_start(
                            &zf[i],
                            q,
                            t,
                            after,
                            (
                                f,
                                prm.arrival_ramp_steps.max(1),
                                prm.arrival_ramp_stop,
                                prm.arrival_ramp_climb,
                            ),
                        );
                        // Never out of the region (`arrival_ramp_inside`).
                        if moved == t || !prm.arrival_ramp_inside || reg.contains(&sub(moved)) {
                            moved
                        } else {
                            t
                        }
                    }
                    _ => t,
                };
                // The smoothed end arrival as the last time
                // (`end_arrival_smooth_time_only`).
                let t = match end_times[i] {
                    Some(e) if out.len() + 1 == drafts.len() && e >= after => e,
                    _ => t,
                };
                out.push(t);
                untested.push(t == t_raw);
                prev = Some(t);
            }
            // The time between two laws (`two_law_time`), where no pause or
            // ramp test moved it.
            if let Some(m) = prm
                .two_law_time
                .filter(|_| q > 0 && !lattice && !(prm.two_law_quiet && denoised))
            {
                for j in 0..out.len().saturating_sub(1) {
                    if untested[j] {
                        let t_before = out[j];
                        let lo = match (j, still) {
                            (0, Some(r)) => held_from_start(&cols.z[i], q, r),
                            (0, None) => 0,
                            _ => out[j - 1],
                        };
                        let u = two_law_split_within(
                            &cols.z[i],
                            q,
                            (lo, out[j + 1]),
                            out[j],
                            m,
                            (prm.two_law_guard, prm.two_law_span),
                            prm.two_law_margin,
                        );
                        // The moved time through the pause test, as any
                        // time at an intermediate sub-goal
                        // (`two_law_guard`).
                        out[j] = match (prm.pause_min_steps, prm.arrival_radius) {
                            (Some(n), Some(r)) if prm.two_law_guard && u != out[j] => {
                                let after = if j == 0 { 0 } else { out[j - 1] + 1 };
                                pause_arrival(
                                    &cols.z[i],
                                    q,
                                    u,
                                    after,
                                    r,
                                    n,
                                    pause_noise,
                                    prm.pause_smooth,
                                )
                            }
                            _ => u,
                        };
                        // Not later from where the demonstration held
                        // (`two_law_still`).
                        if let Some(r) = still
                            && out[j] > t_before
                            && held_after(&cols.z[i], q, t_before, r, TWO_LAW_HELD_STEPS)
                        {
                            out[j] = t_before;
                        }
                    }
                }
            }
            transitions.push(out);
        }
        if let (Some(ex), Some(r)) = (prm.pause_excess, prm.arrival_radius)
            && q > 0
            && !denoised
        {
            let still = prm.pause_excess_still.then(|| {
                (
                    prm.dwell_min_steps,
                    prm.dwell_max_trend,
                    prm.dwell_max_drift.map(|f| f * r),
                )
            });
            pause_by_excess(&mut transitions, &cols.z, q, r, ex, still);
        }
        for (tr, &o) in transitions.iter_mut().zip(&off) {
            for t in tr.iter_mut() {
                *t += o;
            }
        }
        diag.insert(
            "kept_steps".into(),
            json!(
                off.iter()
                    .zip(&lens)
                    .map(|(&o, &l)| [o, o + l - 1])
                    .collect::<Vec<_>>()
            ),
        );
        diag.insert("warnings".into(), json!(warnings));
        diag.insert("dropped_columns".into(), json!(cols.dropped));
        diag.insert(
            "kept_columns".into(),
            json!(
                cols.kept
                    .iter()
                    .map(|&j| col_name(demos, j))
                    .collect::<Vec<_>>()
            ),
        );
        diag.insert(
            "region_support".into(),
            json!(
                drafts
                    .iter()
                    .map(|d| d.reps.iter().filter(|r| r.is_some()).count())
                    .collect::<Vec<_>>()
            ),
        );
        diag.insert(
            "params".into(),
            serde_json::to_value(prm).unwrap_or_default(),
        );
        Ok(Segmentation {
            regions,
            transitions,
            columns: (0..p_all).map(|j| col_name(demos, j)).collect(),
            lengths: lens,
            sources: demos.iter().map(|d| d.source().to_string()).collect(),
            diagnostics: serde_json::Value::Object(diag),
        })
    }

    /// Change-point refinement (`refine_boundaries`): refit each window
    /// cluster's law, then move each boundary of each demonstration, left to
    /// right, by at most `m` windows within its two runs to where the summed
    /// squared residuals (first law before, second after) are smallest;
    /// ties keep the boundary. Returns the number of boundaries moved.
    fn refine_boundaries(
        &self,
        labels: &mut [Vec<usize>],
        z: &[Vec<f64>],
        q: usize,
        m: usize,
    ) -> usize {
        let (left, right) = self.offsets();
        // The step pair (e − 1, e) of window k, e = k + left + right.
        let step = |d: usize, k: usize| -> Option<(&[f64], Vec<f64>)> {
            let e = k + left + right;
            (e >= 1 && (e + 1) * q <= z[d].len()).then(|| {
                let x = &z[d][(e - 1) * q..e * q];
                let y = (0..q).map(|j| z[d][e * q + j] - x[j]).collect();
                (x, y)
            })
        };
        let mut ids: Vec<usize> = labels.iter().flatten().cloned().collect();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() < 2 {
            return 0;
        }
        let mut laws = std::collections::BTreeMap::new();
        for &c in &ids {
            let (x, y) = cluster_steps(labels, z, q, left + right, &[c], 1);
            laws.insert(c, affine_fit(&x, &y, q, q, 1e-6).0);
        }
        let mut pred = vec![0.0; q];
        let mut moved = 0;
        for (d, l) in labels.iter_mut().enumerate() {
            let mut resid = |c: usize, k: usize| -> f64 {
                match step(d, k) {
                    Some((x, y)) => {
                        affine_predict(&laws[&c], x, q, q, &mut pred);
                        y.iter().zip(&pred).map(|(a, b)| (a - b).powi(2)).sum()
                    }
                    None => 0.0,
                }
            };
            let mut k = 0;
            while k + 1 < l.len() {
                if l[k] == l[k + 1] {
                    k += 1;
                    continue;
                }
                // Runs [s, k] of label a and [k + 1, e] of label b.
                let (a, b) = (l[k], l[k + 1]);
                let mut s = k;
                while s > 0 && l[s - 1] == a {
                    s -= 1;
                }
                let mut e = k + 1;
                while e + 1 < l.len() && l[e + 1] == b {
                    e += 1;
                }
                let lo = s.max(k.saturating_sub(m));
                let hi = (e - 1).min(k + m);
                // cost(c) for a boundary after window c, over windows lo..=hi+1.
                let ra: Vec<f64> = (lo..=hi + 1).map(|j| resid(a, j)).collect();
                let rb: Vec<f64> = (lo..=hi + 1).map(|j| resid(b, j)).collect();
                let cost = |c: usize| -> f64 {
                    (lo..=hi + 1)
                        .map(|j| if j <= c { ra[j - lo] } else { rb[j - lo] })
                        .sum()
                };
                let mut best = (k, cost(k));
                for c in lo..=hi {
                    let v = cost(c);
                    if v < best.1 {
                        best = (c, v);
                    }
                }
                if best.0 != k {
                    moved += 1;
                    for v in l.iter_mut().take(best.0 + 1).skip(s) {
                        *v = a;
                    }
                    for v in l.iter_mut().take(e + 1).skip(best.0 + 1) {
                        *v = b;
                    }
                }
                k = best.0 + 1;
            }
        }
        moved
    }

    /// Merge adjacent clusters whose affine laws `z_e − z_{e−1} = A z_{e−1} + b`
    /// agree on the states where their runs meet, whose laws lead to one
    /// point, or (`smooth_ok`, `merge_smooth_pass`) where the demonstrations
    /// pass from one to the other without turning or slowing down; laws
    /// fitted on `z`
    /// (`raw`: the kept columns before any smoothing, for the per-demonstration
    /// union test at the normal deviate `each`, `merge_union_each`). Returns
    /// the number of merges.
    fn merge(
        &self,
        labels: &mut [Vec<usize>],
        z: &[Vec<f64>],
        (raw, each, smooth_ok): (&[Vec<f64>], Option<f64>, bool),
        q: usize,
    ) -> usize {
        let prm = &self.params;
        let (left, right) = self.offsets();
        // Step index of window k: e = k + left + right (its last state), pairs (e−1, e).
        let pair = |k: usize| -> Option<usize> {
            let e = k + left + right;
            if e >= 1 { Some(e) } else { None }
        };
        let mut merges = 0;
        // The laws' order: their regressor has `qi` columns.
        let order = prm.merge_order;
        let qi = q * order;
        let e_min = order;
        // A cluster's law depends only on its own steps, so it is fitted once
        // and refitted only when a merge changes the cluster.
        let mut laws: std::collections::BTreeMap<usize, Law> = Default::default();
        let mut initial_sigma2: Option<f64> = None;
        let noise2 = prm.merge_union_noise.map(|_| step_noise_variance(z, q));
        loop {
            let mut ids: Vec<usize> = labels.iter().flatten().cloned().collect();
            ids.sort_unstable();
            ids.dedup();
            if ids.len() < 2 {
                break;
            }
            // Fit a law per cluster.
            let collect = |cs: &[usize]| cluster_steps(labels, z, q, left + right, cs, order);
            for &c in &ids {
                if laws.contains_key(&c) {
                    continue;
                }
                let (x, y) = collect(&[c]);
                let n = y.len() / q;
                let (beta, sse, ch) = affine_fit(&x, &y, qi, q, 1e-6);
                // The mean of the states the cluster's steps start from
                // (the damped fixed point's centre).
                let mut mu = vec![0.0; q];
                for row in x.chunks(qi) {
                    for (m, v) in mu.iter_mut().zip(&row[(order - 1) * q..]) {
                        *m += v / n as f64;
                    }
                }
                laws.insert(c, (beta, sse, n, ch, mu));
            }
            // The noise scale of the clusters before any merge.
            if initial_sigma2.is_none() {
                let (sse, n) = laws
                    .values()
                    .fold((0.0, 0usize), |(s, n), l: &Law| (s + l.1, n + l.2));
                initial_sigma2 = Some((sse / ((n * q) as f64).max(1.0)).max(1e-300));
            }
            // Disagreement on the meeting states of every adjacent pair.
            let mut pairs: std::collections::BTreeMap<(usize, usize), (f64, usize)> =
                Default::default();
            // Fixed points of the laws, and per pair the summed distance of
            // the meeting states to the nearer of the two.
            let fps: std::collections::BTreeMap<usize, Option<Vec<f64>>> =
                if prm.merge_fixed_point.is_some() {
                    ids.iter()
                        .map(|&c| {
                            let beta = first_order(&laws[&c].0, q, order);
                            let exact = fixed_point(&beta, q);
                            let damped =
                                prm.merge_fixed_point_damping.and_then(|(lambda, always)| {
                                    if exact.is_some() && !always {
                                        return None;
                                    }
                                    let law = &laws[&c];
                                    if law.2 == 0 {
                                        return None;
                                    }
                                    damped_fixed_point(&beta, q, &law.4, lambda)
                                });
                            (c, damped.or(exact))
                        })
                        .collect()
                } else {
                    Default::default()
                };
            // Per pair: summed distance to the nearer fixed point, and the
            // smaller of the two laws' summed cosines between the predicted
            // step and the direction to their fixed point.
            let mut reach: std::collections::BTreeMap<(usize, usize), (f64, f64, f64)> =
                Default::default();
            let cosine = |step: &[f64], x: &[f64], p: &[f64]| -> f64 {
                let (mut dot, mut n1, mut n2) = (0.0, 0.0, 0.0);
                for ((s, a), b) in step.iter().zip(x).zip(p) {
                    dot += s * (b - a);
                    n1 += s * s;
                    n2 += (b - a) * (b - a);
                }
                let den = (n1 * n2).sqrt();
                if den > 0.0 { dot / den } else { 0.0 }
            };
            let dist = |x: &[f64], p: &[f64]| -> f64 {
                x.iter()
                    .zip(p)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let m = prm.merge_context;
            // Per pair: the places where one cluster follows the other that
            // the demonstration passes without turning or slowing down, and
            // all such places (`merge_smooth_pass`).
            let mut passes: std::collections::BTreeMap<(usize, usize), (usize, usize)> =
                Default::default();
            // Per pair: the places where the demonstration nearly stops and
            // turns, and all places (`merge_stop_turn`).
            let mut stops: std::collections::BTreeMap<(usize, usize), (usize, usize)> =
                Default::default();
            // Per pair: the places where the path bends the other way, and
            // all places (`merge_reverse_bend`).
            let mut bends: std::collections::BTreeMap<(usize, usize), (usize, usize)> =
                Default::default();
            let mut pa = vec![0.0; q];
            let mut pb = vec![0.0; q];
            for (d, l) in labels.iter().enumerate() {
                for k in 0..l.len().saturating_sub(1) {
                    if l[k] == l[k + 1] {
                        continue;
                    }
                    let (a, b) = (l[k].min(l[k + 1]), l[k].max(l[k + 1]));
                    if let Some((smax, cmax)) = prm.merge_stop_turn.filter(|_| smooth_ok && q >= 2)
                    {
                        let t = k + 1 + left + right;
                        let e = stops.entry((a, b)).or_insert((0, 0));
                        e.1 += 1;
                        e.0 += usize::from(
                            turn_and_share(&z[d], q, t, m)
                                .is_some_and(|(turn, share)| share <= smax && turn <= cmax),
                        );
                    }
                    if let Some((blk, sine)) =
                        prm.merge_reverse_bend.filter(|_| smooth_ok && q >= 2)
                    {
                        let t = k + 1 + left + right;
                        if let Some(rev) = bend_reversal(&z[d], q, t, blk, sine) {
                            let e = bends.entry((a, b)).or_insert((0, 0));
                            e.1 += 1;
                            e.0 += usize::from(rev);
                        }
                    }
                    if let Some(limits) = prm.merge_smooth_pass.filter(|_| smooth_ok) {
                        // The first step of the second cluster's run.
                        let t = k + 1 + left + right;
                        let e = passes.entry((a, b)).or_insert((0, 0));
                        e.1 += 1;
                        e.0 += usize::from(passes_smoothly(
                            &z[d],
                            q,
                            t,
                            m,
                            limits,
                            prm.merge_smooth_pass_speed,
                        ));
                    }
                    let lo = (k + 1).saturating_sub(m);
                    let hi = (k + m).min(l.len() - 1);
                    let (la, lb) = (&laws[&a], &laws[&b]);
                    let own = |l: &Law| (l.1 / ((l.2 * q) as f64).max(1.0)).max(1e-300);
                    let sigma2 = match prm.merge_variance {
                        MergeVariance::Pair => {
                            ((la.1 + lb.1) / (((la.2 + lb.2) * q) as f64).max(1.0)).max(1e-300)
                        }
                        MergeVariance::Initial => initial_sigma2.unwrap_or(1.0),
                        MergeVariance::Smaller => own(la).min(own(lb)),
                    };
                    let sigma2 = match (prm.merge_variance_cap, initial_sigma2) {
                        (Some(c), Some(s0)) => sigma2.min(c * s0),
                        _ => sigma2,
                    };
                    let entry = pairs.entry((a, b)).or_insert((0.0, 0));
                    for kk in lo..=hi {
                        if let Some(e) = pair(kk).filter(|&e| e >= e_min) {
                            // The regressor, and the state the step starts from.
                            let xi = &z[d][(e - order) * q..e * q];
                            let x = &z[d][(e - 1) * q..e * q];
                            affine_predict(&la.0, xi, qi, q, &mut pa);
                            affine_predict(&lb.0, xi, qi, q, &mut pb);
                            let diff = pa
                                .iter()
                                .zip(&pb)
                                .map(|(u, v)| (u - v).powi(2))
                                .sum::<f64>();
                            let var = if prm.merge_leverage {
                                1.0 + leverage(&la.3, xi) + leverage(&lb.3, xi)
                            } else {
                                1.0
                            };
                            entry.0 += diff / (q as f64 * sigma2 * var);
                            entry.1 += 1;
                            if let (Some(Some(u)), Some(Some(v))) = (fps.get(&a), fps.get(&b)) {
                                let e = reach.entry((a, b)).or_insert((0.0, 0.0, 0.0));
                                e.0 += dist(x, u).min(dist(x, v));
                                e.1 += cosine(&pa, x, u);
                                e.2 += cosine(&pb, x, v);
                            }
                        }
                    }
                }
            }
            let mut best: Option<((usize, usize), f64)> = None;
            for (&(a, b), &(s, cnt)) in &pairs {
                if cnt == 0 {
                    continue;
                }
                let dis = s / cnt as f64;
                // Two laws that lead to one point lead to one sub-goal (a
                // change of speed on the way, a pause on arrival).
                // Seen from where they meet: the distance between the two
                // fixed points against the meeting states' distance to them.
                let same_goal = prm.merge_fixed_point.is_some_and(|tol| {
                    match (fps.get(&a), fps.get(&b), reach.get(&(a, b))) {
                        (Some(Some(u)), Some(Some(v)), Some(&(r, ca, cb))) => {
                            let n = cnt as f64;
                            dist(u, v) <= tol * r / n && ca.min(cb) / n >= FIXED_POINT_MIN_COSINE
                        }
                        _ => false,
                    }
                });
                // A boundary passed without turning or slowing down.
                let smooth = passes.get(&(a, b)).is_some_and(|&(p, n)| {
                    n >= prm.merge_smooth_pass_places.max(1) && 3 * p >= 2 * n
                }) && prm.merge_smooth_pass_turns.is_none_or(|share| {
                    q >= 2
                        && !opposite_turns(
                            &first_order(&laws[&a].0, q, order),
                            &first_order(&laws[&b].0, q, order),
                            q,
                            share,
                        )
                });
                if smooth && !same_goal && std::env::var_os("SWIRL_DEBUG_MERGE").is_some() {
                    eprintln!("smooth pass {a}-{b} dis {dis:.2} {:?}", passes.get(&(a, b)));
                }
                if std::env::var_os("SWIRL_DEBUG_MERGE").is_some() && dis < prm.merge_threshold {
                    let fpd = match (fps.get(&a), fps.get(&b), reach.get(&(a, b))) {
                        (Some(Some(u)), Some(Some(v)), Some(&(r, ca, cb))) => {
                            let n = cnt as f64;
                            format!(
                                "fp {:.3} vs {:.3}, cos {:.2} {:.2}",
                                dist(u, v),
                                r / n,
                                ca / n,
                                cb / n
                            )
                        }
                        (x, y, _) => format!(
                            "fp none {} {}",
                            x.is_some_and(|v| v.is_some()),
                            y.is_some_and(|v| v.is_some())
                        ),
                    };
                    let (x, y) = collect(&[a, b]);
                    let (_, sse_u, _) = affine_fit(&x, &y, qi, q, 1e-6);
                    let sep = laws[&a].1 + laws[&b].1;
                    eprintln!("pair {a}-{b} dis {dis:.2} {fpd} union {:.3}", sse_u / sep);
                }
                if same_goal || smooth {
                    if best.is_none_or(|(_, v)| dis < v) {
                        best = Some(((a, b), dis));
                    }
                    continue;
                }
                if dis >= prm.merge_threshold {
                    continue;
                }
                // Where the demonstrations stop and turn: a sub-goal.
                if stops
                    .get(&(a, b))
                    .is_some_and(|&(p, n)| n >= 2 && 3 * p >= 2 * n)
                {
                    continue;
                }
                // Where the path bends the other way: an S-curve's sub-goal.
                if bends
                    .get(&(a, b))
                    .is_some_and(|&(p, n)| n >= 2 && 3 * p >= 2 * n)
                {
                    continue;
                }
                if prm.merge_opposite_turns.is_some_and(|share| {
                    opposite_turns(
                        &first_order(&laws[&a].0, q, order),
                        &first_order(&laws[&b].0, q, order),
                        q,
                        share,
                    )
                }) {
                    continue;
                }
                if let Some(tau) = prm.merge_union {
                    // One law must explain both clusters' steps.
                    let (x, y) = collect(&[a, b]);
                    let (_, sse_u, _) = affine_fit(&x, &y, qi, q, 1e-6);
                    let sep = laws[&a].1 + laws[&b].1;
                    let base = match (prm.merge_union_noise, noise2) {
                        (Some(l), Some(s2)) => {
                            (sep - l * y.len() as f64 * s2).max(UNION_NOISE_FLOOR * sep)
                        }
                        _ => sep,
                    };
                    if sse_u > sep + tau * base {
                        continue;
                    }
                    if let Some(fmax) = prm.merge_union_f {
                        let p = (q * (qi + 1)) as f64;
                        let df = (y.len() as f64 - 2.0 * p).max(1.0);
                        let f = ((sse_u - sep).max(0.0) / p) / (sep / df).max(1e-300);
                        if f > fmax {
                            continue;
                        }
                    }
                }
                if each.is_some_and(|zq| {
                    union_each_apart(labels, raw, q, left + right, (a, b), zq, order)
                }) {
                    continue;
                }
                if best.is_none_or(|(_, v)| dis < v) {
                    best = Some(((a, b), dis));
                }
            }
            if std::env::var_os("SWIRL_DEBUG_MERGE").is_some() {
                let all: Vec<String> = pairs
                    .iter()
                    .map(|(&(a, b), &(s, cnt))| {
                        format!(
                            "{a}-{b}:{:.2}(n{},{})",
                            s / cnt.max(1) as f64,
                            laws[&a].2,
                            laws[&b].2
                        )
                    })
                    .collect();
                eprintln!("merge candidates {}", all.join(" "));
            }
            match best {
                Some(((a, b), _)) => {
                    for l in labels.iter_mut() {
                        for v in l.iter_mut() {
                            if *v == b {
                                *v = a;
                            }
                        }
                    }
                    laws.remove(&a);
                    laws.remove(&b);
                    merges += 1;
                }
                _ => break,
            }
        }
        merges
    }
}

/// Whether a row-major `T × q` series passes step `t` without turning or
/// slowing down (`merge_smooth_pass`): the cosine between its net
/// displacements over the `m` steps before and after `t` is at least `c`,
/// and the smallest step within one step of `t` is at least `s` of the
/// largest over the [`ARRIVAL_PEAK_STEPS`] steps before (`step_share`);
/// with `speed = Some(f)` the mean steps over the `m` steps up to `t` and
/// after it also differ by at least the factor `f`. `false` when `t` is
/// within `m` steps of an end.
fn passes_smoothly(
    z: &[f64],
    q: usize,
    t: usize,
    m: usize,
    (c, s): (f64, f64),
    speed: Option<f64>,
) -> bool {
    let Some((turn, share)) = turn_and_share(z, q, t, m) else {
        return false;
    };
    let changes = speed.is_none_or(|f| {
        let mean = |r: std::ops::Range<usize>| {
            let n = r.len().max(1) as f64;
            r.map(|u| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt())
                .sum::<f64>()
                / n
        };
        let (sb, sa) = (mean(t + 1 - m..t + 1), mean(t + 1..t + m + 1));
        sb.max(sa) >= f * sb.min(sa)
    });
    turn >= c && share >= s && changes
}

/// Whether the path of a row-major `T × q` series bends one way before
/// step `t` and the other way after it (`merge_reverse_bend`): with the net
/// displacements `d₁, d₂` over the two blocks of `b` steps before `t` and
/// `d₃, d₄` over the two after, both bends `d₁ ∧ d₂` and `d₃ ∧ d₄` have a
/// sine of at least `sine` and their planes a cosine below
/// `OPPOSITE_TURN_COSINE` (in the plane: opposite signs of the cross
/// products). `None` within `2b` steps of an end or with a zero block.
fn bend_reversal(z: &[f64], q: usize, t: usize, b: usize, sine: f64) -> Option<bool> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if b == 0 || t < 2 * b || t + 2 * b >= len {
        return None;
    }
    let disp = |from: usize, to: usize| -> Vec<f64> {
        (0..q).map(|j| z[to * q + j] - z[from * q + j]).collect()
    };
    let (d1, d2) = (disp(t - 2 * b, t - b), disp(t - b, t));
    let (d3, d4) = (disp(t, t + b), disp(t + b, t + 2 * b));
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
    // The inner product of the bivectors a ∧ b and c ∧ d.
    let wedge =
        |a: &[f64], b: &[f64], c: &[f64], d: &[f64]| dot(a, c) * dot(b, d) - dot(a, d) * dot(b, c);
    let (n1, n2, n3, n4) = (dot(&d1, &d1), dot(&d2, &d2), dot(&d3, &d3), dot(&d4, &d4));
    if n1 * n2 * n3 * n4 <= 0.0 {
        return None;
    }
    let (w1, w2) = (
        wedge(&d1, &d2, &d1, &d2).max(0.0),
        wedge(&d3, &d4, &d3, &d4).max(0.0),
    );
    let (s1, s2) = ((w1 / (n1 * n2)).sqrt(), (w2 / (n3 * n4)).sqrt());
    if s1 < sine || s2 < sine || w1 * w2 <= 0.0 {
        return Some(false);
    }
    Some(wedge(&d1, &d2, &d3, &d4) / (w1 * w2).sqrt() < OPPOSITE_TURN_COSINE)
}

/// At step `t` of a row-major `T × q` series: the cosine between the net
/// displacements over the `m` steps before and after `t` (0 when one is
/// zero), and the step share within one step of `t` (`step_share`, 0 when
/// undefined). `None` within `m` steps of an end.
fn turn_and_share(z: &[f64], q: usize, t: usize, m: usize) -> Option<(f64, f64)> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t <= m || t + m >= len {
        return None;
    }
    let turn = move_cosine(z, q, t - 1 - m, t, t + m).unwrap_or(0.0);
    Some((turn, step_share(z, q, t, 1).unwrap_or(0.0)))
}

/// The cosine between the net displacement from step `from` to `t − 1` and
/// the one from `t` to `to` of a row-major `T × q` series; `None` when
/// either is zero.
fn move_cosine(z: &[f64], q: usize, from: usize, t: usize, to: usize) -> Option<f64> {
    let (mut dot, mut nb, mut na) = (0.0, 0.0, 0.0);
    for j in 0..q {
        let before = z[(t - 1) * q + j] - z[from * q + j];
        let after = z[to * q + j] - z[t * q + j];
        dot += before * after;
        nb += before * before;
        na += after * after;
    }
    (nb > 0.0 && na > 0.0).then(|| dot / (nb * na).sqrt())
}

/// The χ²(ν) quantile at the normal deviate `z`, by the Wilson–Hilferty
/// cube-root approximation (relative error below 1% from ν = 6 on, checked
/// against tabulated quantiles and `swirl_core::stats::chi2_quantile` in the
/// tests). The exact quantile takes a probability, and the deviate 8 of
/// `merge_union_each` is a tail of 6·10⁻¹⁶, beyond what `1 − p` resolves in
/// double precision.
fn chi2_quantile(nu: f64, z: f64) -> f64 {
    let h = 2.0 / (9.0 * nu);
    nu * (1.0 - h + z * h.sqrt()).max(0.0).powi(3)
}

/// Whether one affine law per demonstration fails to explain the steps of
/// the clusters `a` and `b` (`merge_union_each`): over the demonstrations
/// with at least `2(p + 1)` steps in each (`p = order · q` regressors), the
/// summed excess of the union fits' residual sum of squares over the
/// separate fits', in units of the separate fits' residual variance,
/// against the χ²(`m q (p + 1)`) quantile at the normal deviate `zq`.
/// `false` when no demonstration has enough steps in both.
fn union_each_apart(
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

/// The steps `(z_{e−1}, z_e − z_{e−1})` of every window in the clusters
/// `cs` (window `k` of a demonstration ends at step `e = k + shift`), stacked
/// row-major: the data an affine law of those clusters is fitted on. With
/// `order` 2 the regressor is `(z_{e−2}, z_{e−1})` (`2q` columns) and steps
/// with `e < 2` are left out.
fn cluster_steps(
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

/// Steps before a region's time over which its largest step is taken
/// (`arrival_slowdown_1d`).
const ARRIVAL_PEAK_STEPS: usize = 30;

/// The smallest step within `near` steps of `t` of a row-major `T × q`
/// series (Euclidean length) as a share of the largest step over the
/// `ARRIVAL_PEAK_STEPS` steps before (`None` at the first step or when the
/// demonstration did not move).
fn step_share(z: &[f64], q: usize, t: usize, near: usize) -> Option<f64> {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t == 0 || t >= len {
        return None;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let peak = (t.saturating_sub(ARRIVAL_PEAK_STEPS).max(1)..=t)
        .map(step)
        .fold(0.0, f64::max);
    let near = (t.saturating_sub(near).max(1)..=(t + near).min(len - 1))
        .map(step)
        .fold(f64::INFINITY, f64::min);
    (peak > 0.0).then(|| near / peak)
}

/// The steps `[a, b]` left after removing exact repeats of the first and of
/// the last state, keeping at least `min_len` steps.
fn exact_hold(d: &dyn Demonstration, min_len: usize) -> (usize, usize) {
    let len = d.len();
    let mut b = len - 1;
    while b > 0 && d.state(b - 1) == d.state(len - 1) {
        b -= 1;
    }
    let mut a = 0;
    while a < b && d.state(a + 1) == d.state(0) {
        a += 1;
    }
    if b + 1 - a >= min_len {
        (a, b)
    } else if b + 1 >= min_len {
        (0, b)
    } else {
        (0, len - 1)
    }
}

/// Squared Euclidean distance of row `u` of a row-major `T × q` series to `c`.
fn row_dist2(z: &[f64], q: usize, u: usize, c: &[f64]) -> f64 {
    z[u * q..(u + 1) * q]
        .iter()
        .zip(c)
        .map(|(a, b)| (a - b).powi(2))
        .sum()
}

/// Mean of the rows `range` of a row-major `T × q` series (each row divided
/// by their number, then summed).
fn mean_rows(z: &[f64], q: usize, range: std::ops::Range<usize>) -> Vec<f64> {
    let n = range.len() as f64;
    let mut c = vec![0.0; q];
    for u in range {
        for (a, b) in c.iter_mut().zip(&z[u * q..(u + 1) * q]) {
            *a += b / n;
        }
    }
    c
}

/// The last index of the run of states that stays near `z[from]`, walking
/// from `from` in direction `step` (±1): states within `r` of the run's
/// centre (first `z[from]`, then the mean of the run, twice), a single state
/// outside the ball tolerated.
fn still_run(z: &[f64], q: usize, from: usize, forward: bool, r: f64) -> usize {
    let t = z.len() / q;
    let row = |u: usize| &z[u * q..(u + 1) * q];
    let dist2 = |u: usize, c: &[f64]| row_dist2(z, q, u, c);
    let next = |u: usize| -> Option<usize> {
        if forward {
            (u + 1 < t).then_some(u + 1)
        } else {
            u.checked_sub(1)
        }
    };
    let mut c = row(from).to_vec();
    let mut end = from;
    for _ in 0..3 {
        end = from;
        let mut u = from;
        while let Some(v) = next(u) {
            if dist2(v, &c) <= r * r {
                end = v;
                u = v;
            } else if let Some(w) = next(v)
                && dist2(w, &c) <= r * r
            {
                end = w;
                u = w;
            } else {
                break;
            }
        }
        let (lo, hi) = if forward { (from, end) } else { (end, from) };
        let n = (hi - lo + 1) as f64;
        c.iter_mut().for_each(|v| *v = 0.0);
        for u in lo..=hi {
            for (a, b) in c.iter_mut().zip(row(u)) {
                *a += b / n;
            }
        }
    }
    end
}

/// How still the states `lo..=hi` hold: the distance between the mean of
/// their first third and the mean of their last third in units of their
/// deviation `√Σσ_j²` around their mean (a steady drift over the run gives
/// `(2/3)√12 ≈ 2.3`, pure noise about 1), and that deviation. `None` when
/// the states do not vary at all.
fn still_stats(z: &[f64], q: usize, lo: usize, hi: usize) -> Option<(f64, f64)> {
    let n = hi - lo + 1;
    if n < 3 {
        return None;
    }
    let m = (n / 3).max(1);
    let mut var = 0.0;
    let mut drift = 0.0;
    for j in 0..q {
        let col = |u: usize| z[u * q + j];
        let mean = (lo..=hi).map(col).sum::<f64>() / n as f64;
        var += (lo..=hi).map(|u| (col(u) - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let a = (lo..lo + m).map(col).sum::<f64>() / m as f64;
        let b = (hi + 1 - m..=hi).map(col).sum::<f64>() / m as f64;
        drift += (b - a).powi(2);
    }
    let sd = var.sqrt();
    (sd > 0.0).then(|| (drift.sqrt() / sd, sd))
}

/// [`still_stats`] of the `n` states at the start (`at_end == false`) or
/// the end of a row-major `T × q` series, when it has room for both.
fn end_stats(z: &[f64], q: usize, n: usize, min_len: usize, at_end: bool) -> Option<(f64, f64)> {
    let t = z.len() / q;
    if t < min_len + 2 * n {
        return None;
    }
    if at_end {
        still_stats(z, q, t - n, t - 1)
    } else {
        still_stats(z, q, 0, n - 1)
    }
}

/// How the end arrival is found ([`end_arrival_sustained`]): the arrival
/// radius, the number of last states whose centre it is taken around, and
/// the sustained entry (`end_arrival_sustain`).
type EndArrival = (f64, usize, Option<(usize, usize)>);

/// The steps `[a, b]` of a demonstration between its dwell at the start and
/// its dwell at the end, keeping at least `min_len` steps. `start` and `end`
/// are the deviations of the held states when that end dwells; the dwell
/// then extends over every state within `radius` deviations of the run's
/// centre ([`still_run`]).
fn dwell_bounds(
    z: &[f64],
    q: usize,
    min_len: usize,
    radius: f64,
    start: Option<f64>,
    end: Option<f64>,
    arrival: Option<EndArrival>,
) -> (usize, usize) {
    let t = z.len() / q;
    let b = end.map_or(t - 1, |sd| match arrival {
        Some((r, n, sustain)) => end_arrival_sustained(z, q, radius * sd, r, n, sustain),
        None => still_run(z, q, t - 1, false, radius * sd),
    });
    let a = start.map_or(0, |sd| still_run(z, q, 0, true, radius * sd));
    if b + 1 >= a + min_len {
        (a, b)
    } else if b + 1 >= min_len {
        (0, b)
    } else {
        (0, t - 1)
    }
}

/// Whether a dwell of radius `own` is small enough: at most `bound`, or,
/// with a factor `each`, the median radius `median` of all demonstrations'
/// dwells at most `bound` and `own` at most `each × bound`.
fn within_spread(own: f64, median: f64, bound: f64, each: Option<f64>) -> bool {
    match each {
        Some(f) => median <= bound && own <= f * bound,
        None => own <= bound,
    }
}

/// The arrival radius `r`, widened to `f` hold deviations when the
/// demonstrations hold with a deviation `sd` and a factor `f` is given: a
/// noisy hold is reached when the state comes within its own spread.
fn arrival_within(r: f64, sd: Option<f64>, f: Option<f64>) -> f64 {
    match (sd, f) {
        (Some(sd), Some(f)) if sd.is_finite() => r.max(f * sd),
        _ => r,
    }
}

/// Steps after a time over which a demonstration that stays within
/// `arrival_radius` of its state held there (`two_law_still`).
const TWO_LAW_HELD_STEPS: usize = 3;

/// The last step `u` of a row-major `T × q` series such that every state
/// up to `u` is within `r` of the first (`two_law_still`): where the
/// demonstration leaves its start.
fn held_from_start(z: &[f64], q: usize, r: f64) -> usize {
    let len = z.len() / q.max(1);
    let z0 = &z[..q];
    (1..len)
        .find(|&u| row_dist2(z, q, u, z0) > r * r)
        .map_or(len.saturating_sub(1), |u| u - 1)
}

/// Whether the `n` states after `t` all stay within `r` of the state at
/// `t` (false when the series ends before).
fn held_after(z: &[f64], q: usize, t: usize, r: f64, n: usize) -> bool {
    let len = z.len() / q.max(1);
    t + n < len && (t + 1..=t + n).all(|u| row_dist2(z, q, u, &z[t * q..(t + 1) * q]) <= r * r)
}

/// The summed squared residuals of one affine law
/// `z_e − z_{e−1} = A z_{e−1} + b` fitted to the steps `e` in
/// `a + 1 ..= b` of a row-major `T × q` series (ridge 1e-6, the merge's).
/// The regressors are the rows `a .. b` of `z` itself; `y` is scratch for
/// the steps, reused across calls.
fn piece_sse(z: &[f64], q: usize, a: usize, b: usize, y: &mut Vec<f64>) -> f64 {
    y.clear();
    y.extend((a * q..b * q).map(|k| z[k + q] - z[k]));
    affine_fit(&z[a * q..b * q], y, q, q, 1e-6).1
}

/// The time between two laws (`two_law_time`): among the steps `u` within
/// `m` of `t`, strictly between `lo` and `hi` with at least `2 (q + 1)`
/// steps on each side, the one where an affine law fitted to the steps
/// `lo + 1 ..= u` and another fitted to `u + 1 ..= hi` leave the smallest
/// summed squared residuals (ties: the nearest to `t`, then the earlier);
/// `t` itself when no step qualifies.
/// With `own` (`two_law_guard`), `t` stays unless it is itself a
/// candidate; with `Some(w)` (`two_law_span`), each piece spans at most `w`
/// steps from the split.
fn two_law_split_within(
    z: &[f64],
    q: usize,
    (lo, hi): (usize, usize),
    t: usize,
    m: usize,
    (own, span): (bool, Option<usize>),
    margin: Option<f64>,
) -> usize {
    let len = z.len() / q.max(1);
    let hi = hi.min(len.saturating_sub(1));
    let need = 2 * (q + 1);
    let has_room = |u: usize| u >= lo + need && u + need <= hi;
    if hi < lo + 2 * need || (own && !has_room(t)) {
        return t;
    }
    // The two pieces' summed squared residuals split at `u`, and the
    // number of steps they span.
    let mut y = Vec::with_capacity((hi - lo) * q);
    let mut split_sse = |u: usize| {
        let (a, b) = match span {
            Some(w) => (lo.max(u.saturating_sub(w)), hi.min(u + w)),
            None => (lo, hi),
        };
        let first = piece_sse(z, q, a, u, &mut y);
        (first + piece_sse(z, q, u, b, &mut y), b - a)
    };
    let (first, last) = (t.saturating_sub(m).max(lo + need), (t + m).min(hi - need));
    let mut best: Option<(usize, f64, usize)> = None;
    for u in first..=last {
        let (v, steps) = split_sse(u);
        let better = match best {
            None => true,
            Some((b, bv, _)) => v < bv || (v == bv && u.abs_diff(t) < b.abs_diff(t)),
        };
        if better {
            best = Some((u, v, steps));
        }
    }
    let Some((u, v, steps)) = best else {
        return t;
    };
    // The move must explain at least the `p` quantile of a chi-square
    // with `q` degrees of freedom, in residual variances, more than the
    // time it replaces (`two_law_margin`); a time without room for its own
    // pieces cannot be compared and stays.
    if let Some(p) = margin
        && u != t
    {
        if !has_room(t) {
            return t;
        }
        let vt = split_sse(t).0;
        let dof = (steps * q).saturating_sub(2 * q * (q + 1)).max(1);
        let s2 = v / dof as f64;
        if std::env::var_os("SWIRL_DEBUG_TWO_LAW").is_some() {
            eprintln!(
                "two-law t {t} u {u} q {q} n {steps} gain {:.2}",
                (vt - v) / s2.max(f64::MIN_POSITIVE)
            );
        }
        if vt - v < swirl_core::stats::chi2_quantile(p, q) * s2 {
            return t;
        }
    }
    u
}

/// The step near `t` where a row-major `T × q` series turns most
/// (`corner_time`): among the steps `u` within `m` of `t`, from `lo` on and
/// with `k` steps on both sides, the one whose net displacements over the
/// `k` steps before and after have the smallest cosine, when that cosine
/// is at most `c` (ties: the step nearest `t`, the earlier first);
/// otherwise `t`. A step with no motion on either side has no angle.
/// With `steady = Some(ρ)` (`corner_steady`) a step is a candidate only
/// when both displacements are at least `ρ` times the largest net
/// displacement over `k` steps that ends within the
/// [`CORNER_STEADY_SPAN`] steps before it: the demonstration passes it at
/// speed, where a slow stretch's displacements are short and turn at
/// random; with `at_speed` (`corner_at_speed`) `t` itself must pass that
/// test too, or it stays (a switch at rest or at a slowdown is no corner).
fn corner_near(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    (k, m, c): (usize, usize, f64),
    steady: Option<f64>,
    at_speed: bool,
) -> usize {
    let len = z.len() / q.max(1);
    if q == 0 || k == 0 || len < 2 * k + 1 {
        return t;
    }
    let first = t.saturating_sub(m).max(lo).max(k);
    let last = (t + m).min(len - 1 - k);
    let disp = |a: usize, b: usize| row_dist2(z, q, b, &z[a * q..(a + 1) * q]).sqrt();
    // Both net displacements at `u` at least `ρ` times the largest over
    // `k` steps ending within the span before it (`k ≤ u ≤ len − 1 − k`).
    let steady_at = |u: usize, rho: f64| -> bool {
        let top = (u.saturating_sub(CORNER_STEADY_SPAN).max(k)..=u)
            .map(|v| disp(v - k, v))
            .fold(0.0, f64::max);
        disp(u - k, u).min(disp(u, u + k)) >= rho * top
    };
    if let (true, Some(rho)) = (at_speed, steady)
        && (t < k || t + k > len - 1 || !steady_at(t, rho))
    {
        return t;
    }
    let cosine = |u: usize| -> Option<f64> {
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for j in 0..q {
            let a = z[u * q + j] - z[(u - k) * q + j];
            let b = z[(u + k) * q + j] - z[u * q + j];
            ab += a * b;
            aa += a * a;
            bb += b * b;
        }
        if let Some(rho) = steady
            && !steady_at(u, rho)
        {
            return None;
        }
        (aa > 0.0 && bb > 0.0).then(|| ab / (aa * bb).sqrt())
    };
    let mut best: Option<(f64, usize)> = None;
    for u in first..=last {
        let Some(v) = cosine(u) else { continue };
        let better = match best {
            None => true,
            Some((bv, bu)) => v < bv || (v == bv && u.abs_diff(t) < bu.abs_diff(t)),
        };
        if better {
            best = Some((v, u));
        }
    }
    match best {
        Some((v, u)) if v <= c => u,
        _ => t,
    }
}

/// How many steps before a corner's candidate step `corner_steady` looks
/// back for the demonstration's largest displacement over `k` steps.
const CORNER_STEADY_SPAN: usize = 30;

/// The radius of the ball a pause stays in, as a share of the arrival
/// radius: an approach crosses it in a few steps.
const PAUSE_BALL_SHARE: f64 = 0.5;

/// The largest net displacement of a pause's run, as a share of its path,
/// when its ball is widened (`pause_noise`).
const PAUSE_WINDING: f64 = 0.3;

/// The arrival at a pause that ends at step `t` of a row-major `T × q`
/// series: when at least `min_run` states up to `t` stay within `r / 2` of
/// the state at `t` (one state outside tolerated), the first step from `lo`
/// on within `r` of their centre (at most `t`); otherwise `t`. An approach passes
/// through a ball of radius `r / 2` in a few steps; a demonstration that
/// holds at a sub-goal stays in it. With `noise = Some(f)` both radii widen
/// to `f` median steps of the run before `t` when larger, and a winding run
/// is then required (`pause_noise`); with `smooth` > 1 the ball test sees
/// the mean of the `smooth` states up to each state (`pause_smooth`).
#[allow(clippy::too_many_arguments)]
fn pause_arrival(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    r: f64,
    min_run: usize,
    noise: Option<f64>,
    smooth: usize,
) -> usize {
    if q == 0 || z.len() < (t + 1) * q || lo > t {
        return t;
    }
    // At high noise the radii widen to `f` median steps of the run.
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let first = t.saturating_sub(min_run.max(2) - 1).max(lo).max(1);
    let widened = noise.and_then(|f| {
        let mut s: Vec<f64> = (first..=t).map(step).collect();
        s.sort_by(|a, b| a.total_cmp(b));
        let m = *s.get((s.len().max(1) - 1) / 2)?;
        (f * m > PAUSE_BALL_SHARE * r).then(|| f * m / PAUSE_BALL_SHARE)
    });
    let r = widened.unwrap_or(r);
    // The states before `t` within `r / 2` of its state (one outside
    // tolerated), the centre fixed at `z_t`.
    let zt = &z[t * q..(t + 1) * q];
    let frac = PAUSE_BALL_SHARE;
    let near = |u: usize, c: &[f64], rr: f64| row_dist2(z, q, u, c) <= rr * rr;
    // With `smooth` > 1 the ball test sees each state as the mean of the
    // `smooth` states up to it (from `lo` on): the noise shrinks, a drift
    // does not.
    let zs: std::borrow::Cow<'_, [f64]> = if smooth > 1 {
        (0..=t)
            .flat_map(|u| {
                let a = (u + 1).saturating_sub(smooth).max(lo.min(u));
                mean_rows(z, q, a..u + 1)
            })
            .collect::<Vec<f64>>()
            .into()
    } else {
        z.into()
    };
    let w = t + 1 - still_run_len(&zs, q, t, lo, frac * r);
    if t + 1 - w < min_run {
        return t;
    }
    // A widened ball also requires a winding run: a slow approach moves
    // one way, a pause's states scatter.
    if widened.is_some() {
        let path: f64 = (w + 1..=t).map(step).sum();
        if row_dist2(z, q, w, zt).sqrt() > PAUSE_WINDING * path {
            return t;
        }
    }
    let c = mean_rows(z, q, w..t + 1);
    let within = |u: usize| near(u, &c, r);
    // Walk back over the states near the centre, then forward to the first
    // of them within `r`.
    let mut u = w;
    while u > lo && within(u - 1) {
        u -= 1;
    }
    (u..=t).find(|&v| within(v)).unwrap_or(t)
}

/// The length of the still run that ends at step `t` of the row-major
/// `T × q` series `z`: `t` and the states before it, from `lo` on, within
/// `rr` of `z_t`, one state outside tolerated.
fn still_run_len(z: &[f64], q: usize, t: usize, lo: usize, rr: f64) -> usize {
    let zt = &z[t * q..(t + 1) * q];
    let near = |u: usize| row_dist2(z, q, u, zt) <= rr * rr;
    let mut w = t;
    while w > lo {
        if near(w - 1) {
            w -= 1;
        } else if w > lo + 1 && near(w - 2) {
            w -= 2;
        } else {
            break;
        }
    }
    t + 1 - w
}

/// A pause judged against the other demonstrations (`pause_excess`): at
/// every intermediate region, the demonstrations whose still run up to
/// their time is at least `excess` states longer than the lower quartile
/// run of all of them, and at least `ratio` times it, get the pause's
/// arrival ([`pause_arrival`]) as their time. `times[i]` are demonstration
/// `i`'s times (on its kept span), `z[i]` its standardized kept columns.
fn pause_by_excess(
    times: &mut [Vec<usize>],
    z: &[Vec<f64>],
    q: usize,
    r: f64,
    (excess, ratio): (usize, f64),
    still: Option<(usize, f64, Option<f64>)>,
) {
    let k = times.first().map_or(0, Vec::len);
    for j in 0..k.saturating_sub(1) {
        let lo = |i: usize, times: &[Vec<usize>]| {
            if j == 0 { 0 } else { times[i][j - 1] + 1 }
        };
        let runs: Vec<usize> = (0..times.len())
            .map(|i| {
                let (t, a) = (times[i][j], lo(i, times));
                if a > t || z[i].len() < (t + 1) * q {
                    0
                } else {
                    still_run_len(&z[i], q, t, a, PAUSE_BALL_SHARE * r)
                }
            })
            .collect();
        let mut sorted = runs.clone();
        sorted.sort_unstable();
        let reference = sorted[(sorted.len() - 1) / 4];
        for i in 0..times.len() {
            let n = runs[i];
            let (t, a) = (times[i][j], lo(i, times));
            // The run's last half holds still (the end dwell's test).
            let holds = |(most, trend, drift): (usize, f64, Option<f64>)| {
                let m = n.div_ceil(2).clamp(4, most.max(4)).min(n);
                still_stats(&z[i], q, t + 1 - m, t)
                    .is_some_and(|(rho, sd)| rho <= trend || drift.is_some_and(|b| rho * sd <= b))
            };
            if n >= 2
                && n >= reference + excess
                && n as f64 >= ratio * reference as f64
                && still.is_none_or(holds)
            {
                times[i][j] = pause_arrival(&z[i], q, t, a, r, n, None, 0);
            }
        }
    }
}

/// A pause before a start from rest (`pause_after_ramp`): the state `u` a
/// demonstration started from before step `t` ([`ramp_start`] on the
/// row-major `T × q` series `zs`, factor `f`, at least two steps of descent,
/// the optional stop and climb shares), and the pause test `pause` run
/// there. The pause's arrival when that test finds one (a step before
/// `u`); otherwise `t`: a start from rest without a pause before it moves
/// nothing.
fn pause_before_start(
    zs: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    pause: impl Fn(usize) -> usize,
    (f, stop, climb): (f64, Option<f64>, Option<f64>),
) -> usize {
    let u = ramp_start(zs, q, t, lo, (f, 2, stop, climb));
    if u >= t {
        return t;
    }
    let v = pause(u);
    if v < u { v } else { t }
}

/// Steps a full stop keeps from either end of its run ([`full_stop`]).
const STOP_MARGIN: usize = 5;

/// A full stop between two motions inside the run of steps `a..=b` of a
/// row-major `T × q` series (`stop_transitions`): the step `u`, at least
/// [`STOP_MARGIN`] steps from both ends, where the mean of the three step
/// lengths around it is smallest (the first such), when that mean is at
/// most `rho` times the largest step of the run before `u` and at most
/// `rho` times the largest after it, and, with `turn = Some((c, m))`, when
/// the cosine between the net displacements over the `m` steps before and
/// after `u` (at least [`STOP_MARGIN`], cut at the run's ends) is at most
/// `c`; otherwise `None`.
fn full_stop(
    z: &[f64],
    q: usize,
    a: usize,
    b: usize,
    rho: f64,
    turn: Option<(f64, usize)>,
) -> Option<usize> {
    let len = z.len().checked_div(q)?;
    let b = b.min(len.checked_sub(1)?);
    let lo = (a + STOP_MARGIN).max(2);
    let hi = b.checked_sub(STOP_MARGIN)?.min(len.checked_sub(2)?);
    if lo > hi {
        return None;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let mean3 = |u: usize| (step(u - 1) + step(u) + step(u + 1)) / 3.0;
    let u = (lo..=hi).min_by(|&x, &y| mean3(x).total_cmp(&mean3(y)))?;
    let before = (a.max(1)..=u).map(step).fold(0.0, f64::max);
    let after = (u + 1..=b).map(step).fold(0.0, f64::max);
    let m = mean3(u);
    let turns = turn.is_none_or(|(c, span)| {
        if span <= STOP_MARGIN {
            return turn_and_share(z, q, u, STOP_MARGIN).is_some_and(|(cos, _)| cos <= c);
        }
        // Over up to `span` steps each side, cut at the run's ends.
        let from = (u - 1).saturating_sub(span).max(a);
        move_cosine(z, q, from, u, (u + span).min(b)).is_some_and(|cos| cos <= c)
    });
    (m <= rho * before && m <= rho * after && turns).then_some(u)
}

/// Steps walked back by [`ramp_start`] at most.
const RAMP_LOOKBACK: usize = 15;

/// The state a demonstration started from rest before step `t` of a
/// row-major `T × q` series (`arrival_ramp`): walking back from `t` while
/// the smoothed step (the mean of the two steps ending at a state) keeps
/// shortening, at most [`RAMP_LOOKBACK`] steps and not before `lo`, to the
/// slowest `u`; when that is at least `n` steps back and the smoothed step
/// at `t` is at least `f` times the one at `u`, the state before the
/// slower of the two steps at `u`; otherwise `t`. With `stop = Some(ρ)` the
/// smoothed step at `u` must also be at most `ρ` of the largest step over
/// the [`ARRIVAL_PEAK_STEPS`] steps before `u`; with `climb = Some(γ)` the
/// smoothed step at `t` at least `γ` of that largest step.
fn ramp_start(
    z: &[f64],
    q: usize,
    t: usize,
    lo: usize,
    (f, n, stop, climb): (f64, usize, Option<f64>, Option<f64>),
) -> usize {
    let len = z.len().checked_div(q).unwrap_or(0);
    if t < 3 || t >= len {
        return t;
    }
    let step = |u: usize| row_dist2(z, q, u, &z[(u - 1) * q..u * q]).sqrt();
    let smooth = |u: usize| 0.5 * (step(u) + step(u - 1));
    // The slowest state reached going back; `u − 2 ≥ lo` keeps the result
    // at or after `lo`.
    let floor = (lo + 2).max(2);
    let mut u = t;
    while u > floor && t - u < RAMP_LOOKBACK && smooth(u - 1) < smooth(u) {
        u -= 1;
    }
    let peak = (u.saturating_sub(ARRIVAL_PEAK_STEPS).max(1)..=u)
        .map(step)
        .fold(0.0, f64::max);
    let stopped = stop.is_none_or(|rho| smooth(u) <= rho * peak);
    let climbs = climb.is_none_or(|g| smooth(t) >= g * peak);
    if t - u >= n && smooth(t) >= f * smooth(u) && stopped && climbs {
        if step(u - 1) < step(u) { u - 2 } else { u - 1 }
    } else {
        t
    }
}

/// The arrival at the dwell at the end of a row-major `T × q` series: walking
/// back over the still run (radius the larger of `still` and `r`), then
/// forward to the first state within `r` of the centre of the last `n`
/// states. A sub-goal is reached within `r` of where the demonstration holds,
/// however small or large the noise of the hold.
#[cfg(test)]
fn end_arrival(z: &[f64], q: usize, still: f64, r: f64, n: usize) -> usize {
    end_arrival_sustained(z, q, still, r, n, None)
}

/// [`end_arrival`], with `sustain = Some((m, k))` the first step within `r`
/// of the hold's centre from which at least `m` of the `k` states (as many
/// as there are, at the end) are within `r` too (`end_arrival_sustain`):
/// at high noise an approach state can fall inside the ball by chance.
fn end_arrival_sustained(
    z: &[f64],
    q: usize,
    still: f64,
    r: f64,
    n: usize,
    sustain: Option<(usize, usize)>,
) -> usize {
    let t = z.len() / q;
    let w = still_run(z, q, t - 1, false, still.max(r));
    let n = n.clamp(1, t);
    let c = mean_rows(z, q, t - n..t);
    let within = |u: usize| row_dist2(z, q, u, &c) <= r * r;
    let held = |u: usize| match sustain {
        Some((m, k)) => {
            let hi = (u + k.max(1)).min(t);
            (u..hi).filter(|&v| within(v)).count() >= m.min(hi - u)
        }
        None => true,
    };
    (w..t).find(|&u| within(u) && held(u)).unwrap_or(w)
}

/// The knee of the approach to the hold at the end of a row-major `T × q`
/// series (`end_arrival_hinge`): the distances `d_u` of the states to the
/// centre of the last `n` states, for `u` from `b − max(T − b, n)` on,
/// fitted by least squares as `a + s · max(0, τ − u)` with `s > 0`; the knee
/// `τ` (from two steps into that span to `n` steps before the end) of least
/// squared error, the earliest on a tie. `b` when no knee has `s > 0`.
fn end_knee(z: &[f64], q: usize, b: usize, n: usize) -> usize {
    let t = z.len() / q;
    let n = n.clamp(1, t);
    let c = mean_rows(z, q, t - n..t);
    let lo = b.saturating_sub((t - b.min(t)).max(n));
    let d: Vec<f64> = (lo..t).map(|u| row_dist2(z, q, u, &c).sqrt()).collect();
    let m = d.len() as f64;
    let sd: f64 = d.iter().sum();
    let sdd: f64 = d.iter().map(|v| v * v).sum();
    let mut best: Option<(f64, usize)> = None;
    for tau in lo + 2..=t.saturating_sub(n) {
        // The regressor x_u = τ − u before the knee, 0 from it on.
        let (mut sx, mut sxx, mut sxd) = (0.0, 0.0, 0.0);
        for (u, &du) in (lo..tau).zip(&d) {
            let x = (tau - u) as f64;
            sx += x;
            sxx += x * x;
            sxd += x * du;
        }
        let vxx = sxx - sx * sx / m;
        let vxd = sxd - sx * sd / m;
        if vxx <= 0.0 || vxd <= 0.0 {
            continue;
        }
        let sse = (sdd - sd * sd / m) - vxd * vxd / vxx;
        if best.is_none_or(|(e, _)| sse < e) {
            best = Some((sse, tau));
        }
    }
    best.map_or(b, |(_, tau)| tau)
}

/// Smooth single-step flips `a, b, a → a, a, a` (one left-to-right pass).
/// One pick per region, in region order, with strictly increasing times:
/// `cands[j]` holds region `j`'s candidates `(id, time, cost)`; a region may
/// be skipped at cost `miss`. Returns the picks of least total cost (ties:
/// the first found in a fixed order), by dynamic programming over the last
/// picked candidate.
fn ordered_picks(cands: &[Vec<(usize, usize, f64)>], miss: f64) -> Vec<Option<usize>> {
    type State = Option<(usize, usize)>; // (time, id) of the last pick
    let mut cur: Vec<(State, f64)> = vec![(None, 0.0)];
    let mut back: Vec<Vec<(State, State, Option<usize>)>> = Vec::with_capacity(cands.len());
    for cand in cands {
        let mut next: Vec<(State, f64, State, Option<usize>)> = Vec::new();
        let mut relax = |st: State, cost: f64, prev: State, pick: Option<usize>| {
            if let Some(e) = next.iter_mut().find(|e| e.0 == st) {
                if cost < e.1 {
                    *e = (st, cost, prev, pick);
                }
            } else {
                next.push((st, cost, prev, pick));
            }
        };
        for &(st, cost) in &cur {
            relax(st, cost + miss, st, None);
            let after = st.map(|(t, _)| t);
            for &(m, t, c) in cand {
                if after.is_none_or(|a| t > a) {
                    relax(Some((t, m)), cost + c, st, Some(m));
                }
            }
        }
        next.sort_by_key(|a| a.0);
        cur = next.iter().map(|e| (e.0, e.1)).collect();
        back.push(next.iter().map(|e| (e.0, e.2, e.3)).collect());
    }
    let mut st = cur
        .iter()
        .fold(None::<(State, f64)>, |best, &(s, c)| match best {
            Some((_, bc)) if bc <= c => best,
            _ => Some((s, c)),
        })
        .and_then(|b| b.0);
    let mut picks = vec![None; cands.len()];
    for j in (0..cands.len()).rev() {
        if let Some(&(_, prev, pick)) = back[j].iter().find(|e| e.0 == st) {
            picks[j] = pick;
            st = prev;
        }
    }
    picks
}

fn smooth(l: &mut [usize]) {
    for k in 1..l.len().saturating_sub(1) {
        if l[k - 1] == l[k + 1] && l[k] != l[k - 1] {
            l[k] = l[k - 1];
        }
    }
}

/// Absorb runs shorter than `min` into the preceding run (the first run into the next).
fn absorb_short(l: &mut [usize], min: usize) {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut s = 0;
    for k in 1..=l.len() {
        if k == l.len() || l[k] != l[s] {
            runs.push((s, k));
            s = k;
        }
    }
    for r in 0..runs.len() {
        let (a, b) = runs[r];
        if b - a < min && runs.len() > 1 {
            let v = if r > 0 { l[a - 1] } else { l[runs[1].0] };
            l[a..b].iter_mut().for_each(|x| *x = v);
        }
    }
}

/// Whether some demonstration has two transitions in `members` with a
/// transition of another state cluster between them.
fn revisits(members: &[usize], trans: &[Transition], labels: &[usize]) -> bool {
    let c = labels[members[0]];
    let mut by_demo: std::collections::BTreeMap<usize, Vec<(usize, usize)>> = Default::default();
    for (i, tr) in trans.iter().enumerate() {
        by_demo.entry(tr.demo).or_default().push((tr.t, labels[i]));
    }
    by_demo.values_mut().any(|v| {
        v.sort_unstable();
        let mut seen = false;
        let mut left = false;
        for &(_, l) in v.iter() {
            if l == c {
                if seen && left {
                    return true;
                }
                seen = true;
                left = false;
            } else if seen {
                left = true;
            }
        }
        false
    })
}

impl Segmenter for TscSegmenter {
    fn segment(&self, demos: &[&dyn Demonstration]) -> swirl_core::Result<Segmentation> {
        self.run(demos).map_err(Into::into)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    /// Cost of a set of picks, or `None` when their times do not increase.
    fn picks_cost(
        cands: &[Vec<(usize, usize, f64)>],
        picks: &[Option<usize>],
        miss: f64,
    ) -> Option<f64> {
        let mut last: Option<usize> = None;
        let mut cost = 0.0;
        for (cand, p) in cands.iter().zip(picks) {
            match p {
                None => cost += miss,
                Some(id) => {
                    let &(_, t, c) = cand.iter().find(|x| x.0 == *id)?;
                    if last.is_some_and(|l| t <= l) {
                        return None;
                    }
                    last = Some(t);
                    cost += c;
                }
            }
        }
        Some(cost)
    }

    /// Least cost over every assignment, by enumeration.
    fn brute_force(cands: &[Vec<(usize, usize, f64)>], miss: f64) -> f64 {
        fn go(cands: &[Vec<(usize, usize, f64)>], j: usize, last: Option<usize>, miss: f64) -> f64 {
            if j == cands.len() {
                return 0.0;
            }
            let mut best = miss + go(cands, j + 1, last, miss);
            for &(_, t, c) in &cands[j] {
                if last.is_none_or(|l| t > l) {
                    best = best.min(c + go(cands, j + 1, Some(t), miss));
                }
            }
            best
        }
        go(cands, 0, None, miss)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// The ordered picks have increasing times and the least total cost
        /// (against enumeration; tolerance 1e-9 absolute on sums of at most
        /// 20 terms below 10).
        #[test]
        fn ordered_picks_are_increasing_and_optimal(
            raw in prop::collection::vec(prop::collection::vec((0usize..30, 0.0f64..5.0), 0..4), 1..6),
            miss in 0.1f64..6.0,
        ) {
            let mut id = 0;
            let cands: Vec<Vec<(usize, usize, f64)>> = raw
                .iter()
                .map(|v| {
                    let mut c: Vec<(usize, usize, f64)> = v
                        .iter()
                        .map(|&(t, c)| {
                            id += 1;
                            (id, t, c)
                        })
                        .collect();
                    c.sort_by_key(|x| x.1);
                    c
                })
                .collect();
            let picks = ordered_picks(&cands, miss);
            prop_assert_eq!(picks.len(), cands.len());
            let cost = picks_cost(&cands, &picks, miss);
            prop_assert!(cost.is_some(), "picks out of order: {:?}", picks);
            let best = brute_force(&cands, miss);
            prop_assert!((cost.unwrap() - best).abs() < 1e-9, "{} against {}", cost.unwrap(), best);
        }
    }

    use super::*;

    /// Brute force over every sequence of region counts: whenever the first
    /// `n/2 + 1` runs decide the vote, every way the remaining runs could
    /// come out keeps the same count and the same first run finding it.
    #[test]
    fn an_ensemble_decided_early_votes_as_the_whole_ensemble() {
        for n in [2usize, 3, 4, 5] {
            let first = n / 2 + 1;
            let all = 4usize.pow(n as u32);
            let mut decided = 0;
            for code in 0..all {
                let counts: Vec<usize> = (0..n)
                    .map(|i| 1 + (code / 4usize.pow(i as u32)) % 4)
                    .collect();
                let prefix = &counts[..first];
                if !ensemble_decided(prefix, n) {
                    continue;
                }
                decided += 1;
                let (early, full) = (ensemble_vote(prefix), ensemble_vote(&counts));
                assert_eq!(early, full, "{counts:?}");
                let pos = |c: &[usize], k| c.iter().position(|&x| x == k);
                assert_eq!(pos(prefix, early), pos(&counts, full), "{counts:?}");
            }
            // Runs that all agree decide it: 4 counts for the first runs.
            assert!(
                decided >= 4 * 4usize.pow((n - first) as u32),
                "n {n}: {decided}"
            );
        }
        assert!(ensemble_decided(&[3, 3], 3));
        assert!(!ensemble_decided(&[3, 4], 3));
        assert!(ensemble_decided(&[3, 4, 3], 3));
        assert!(!ensemble_decided(&[2, 2, 3], 5));
        assert!(ensemble_decided(&[2, 2, 2], 5));
    }

    #[test]
    fn smoothing_removes_single_flips_only() {
        let mut l = vec![0, 1, 0, 0, 2, 2, 0, 3, 3];
        smooth(&mut l);
        assert_eq!(l, vec![0, 0, 0, 0, 2, 2, 0, 3, 3]);
    }

    #[test]
    fn short_runs_are_absorbed() {
        let mut l = vec![0, 0, 0, 1, 1, 0, 0, 0, 2, 2, 2];
        absorb_short(&mut l, 3);
        assert_eq!(l, vec![0, 0, 0, 0, 0, 0, 0, 0, 2, 2, 2]);
    }

    #[test]
    fn affine_fit_recovers_a_known_law() {
        // y = 2 x0 − x1 + 0.5
        let x: Vec<f64> = (0..20)
            .flat_map(|i| [i as f64 * 0.1, (i * i) as f64 * 0.01])
            .collect();
        let y: Vec<f64> = x.chunks(2).map(|r| 2.0 * r[0] - r[1] + 0.5).collect();
        let (b, sse, _) = affine_fit(&x, &y, 2, 1, 1e-12);
        assert!(
            (b[0] - 2.0).abs() < 1e-6 && (b[1] + 1.0).abs() < 1e-6 && (b[2] - 0.5).abs() < 1e-6
        );
        assert!(sse < 1e-10);
    }

    /// A 2-D approach toward (1, 1) at gain `k`, `approach` steps, then
    /// `hold` steps at (1, 1) with seeded normal noise of deviation `eps`.
    fn approach_then_hold(approach: usize, hold: usize, k: f64, eps: f64) -> Vec<f64> {
        let mut z = Vec::new();
        let mut x = [0.0f64, 0.0];
        for _ in 0..approach {
            z.extend_from_slice(&x);
            x[0] += k * (1.0 - x[0]);
            x[1] += k * (1.0 - x[1]);
        }
        let mut rng = swirl_core::seed::rng(7);
        for _ in 0..hold {
            let a: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            let b: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            z.extend_from_slice(&[1.0 + eps * a, 1.0 + eps * b]);
        }
        z
    }

    #[test]
    fn a_still_run_holds_still_and_a_drift_does_not() {
        let z = approach_then_hold(30, 20, 0.15, 0.01);
        // The last 8 states hold still; 8 states of the approach drift.
        assert!(still_stats(&z, 2, 42, 49).unwrap().0 < 1.5);
        assert!(still_stats(&z, 2, 5, 12).unwrap().0 > 2.0);
        // A steady drift (no noise): for 9 states the thirds' means are 1
        // and 7, the deviation √7.5.
        let line: Vec<f64> = (0..9).map(|u| u as f64).collect();
        let (r, sd) = still_stats(&line, 1, 0, 8).unwrap();
        assert!((sd - 7.5f64.sqrt()).abs() < 1e-12);
        assert!((r - 6.0 / 7.5f64.sqrt()).abs() < 1e-12);
        assert!(still_stats(&[2.0; 10], 1, 0, 9).is_none());
    }

    #[test]
    fn dwell_bounds_find_the_arrival_and_the_departure() {
        // Start: 12 still states, then the approach; end: 25 still states.
        let mut z = approach_then_hold(0, 12, 0.0, 0.01)
            .chunks(2)
            .flat_map(|r| [r[0] - 1.0, r[1] - 1.0])
            .collect::<Vec<_>>();
        // The approach ends 0.8¹² ≈ 0.07 from (1, 1) per coordinate, several
        // noise deviations away, and the hold starts at step 24.
        z.extend(approach_then_hold(12, 25, 0.2, 0.01));
        let start = end_stats(&z, 2, 8, 3, false).unwrap();
        let end = end_stats(&z, 2, 8, 3, true).unwrap();
        assert!(start.0 < 1.5 && end.0 < 1.5, "{start:?} {end:?}");
        let (a, b) = dwell_bounds(&z, 2, 3, 3.0, Some(start.1), Some(end.1), None);
        assert!((10..=12).contains(&a), "departure {a}");
        assert!((23..=24).contains(&b), "arrival {b}");
        // Without dwell the end drifts, and nothing is trimmed.
        let z = approach_then_hold(40, 0, 0.12, 0.0);
        assert!(end_stats(&z, 2, 8, 3, true).unwrap().0 > 2.0);
        assert_eq!(dwell_bounds(&z, 2, 3, 3.0, None, None, None), (0, 39));
    }

    #[test]
    fn a_noisy_hold_widens_the_end_arrival() {
        // The radius widens to f hold deviations, never below r.
        // Tolerance 1e-12: 1.5 × 0.1 is not exact in binary.
        assert!((arrival_within(0.12, Some(0.1), Some(1.5)) - 0.15).abs() < 1e-12);
        assert_eq!(arrival_within(0.12, Some(0.05), Some(1.5)), 0.12);
        assert_eq!(arrival_within(0.12, None, Some(1.5)), 0.12);
        assert_eq!(arrival_within(0.12, Some(0.1), None), 0.12);
        assert_eq!(arrival_within(0.12, Some(f64::INFINITY), Some(1.5)), 0.12);
        // An approach halving its distance to 0 from 1, then a hold whose
        // states alternate between ±0.14 around 0 (deviation 0.14): with
        // r = 0.12 the first state near the hold's centre is a hold state
        // (step 12, the approach's 2⁻³ = 0.125 is outside), with the radius
        // widened to 1.5 × 0.14 = 0.21 it is the approach's 2⁻³ (step 3).
        let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
        z.extend((0..16).map(|u| if u % 2 == 0 { 0.14 } else { -0.14 }));
        let r = arrival_within(0.12, Some(0.14), Some(1.5));
        assert!(end_arrival(&z, 1, 0.42, 0.12, 8) >= 4);
        assert_eq!(end_arrival(&z, 1, 0.42, r, 8), 3);
    }

    #[test]
    fn the_end_arrival_is_the_first_step_near_the_hold() {
        // A 1-d approach halving its distance to 0 every step from 1, then
        // a hold at 0: the first state within 0.1 of the hold is 2⁻⁴ (step 4).
        let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
        z.extend([0.0; 10]);
        let z: Vec<f64> = z
            .iter()
            .enumerate()
            .map(|(u, v)| if u >= 12 { 1e-4 * (u % 3) as f64 } else { *v })
            .collect();
        assert_eq!(end_arrival(&z, 1, 3e-4, 0.1, 8), 4);
        // A noisy hold whose still run reaches back beyond the radius: the
        // walk back goes to 0.25 (step 2), the arrival is still step 4.
        assert_eq!(end_arrival(&z, 1, 0.3, 0.1, 8), 4);
        // The old rule (the still run's first state) stops late, at step 12.
        assert_eq!(still_run(&z, 1, 21, false, 3e-4), 12);
        // A radius below every state's distance keeps the walk back's end.
        let far: Vec<f64> = (0..10).map(|u| 1.0 + 1e-3 * u as f64).collect();
        assert_eq!(end_arrival(&far, 1, 0.5, 1e-9, 2), 0);
    }

    #[test]
    fn a_noisier_hold_counts_when_the_median_hold_is_small() {
        assert!(within_spread(0.3, 0.1, 0.35, None));
        assert!(!within_spread(0.4, 0.1, 0.35, None));
        assert!(within_spread(0.4, 0.1, 0.35, Some(1.5)));
        assert!(!within_spread(0.6, 0.1, 0.35, Some(1.5)));
        assert!(!within_spread(0.3, 0.4, 0.35, Some(1.5)));
        assert!(!within_spread(f64::NAN, 0.1, 0.35, Some(1.5)));
    }

    #[test]
    fn normalized_split_in_one_dimension_only() {
        let on = SegmentParams::default();
        assert!(on.time_split_normalized_1d);
        assert!(normalized_split(&on, 1));
        assert!(!normalized_split(&on, 2));
        assert!(!normalized_split(&on, 0));
        let off = SegmentParams {
            time_split_normalized_1d: false,
            ..Default::default()
        };
        assert!(!normalized_split(&off, 1));
        let all = SegmentParams {
            time_split_normalized: true,
            time_split_normalized_1d: false,
            ..Default::default()
        };
        assert!(normalized_split(&all, 1) && normalized_split(&all, 3));
    }

    #[test]
    fn end_representative_in_one_dimension_only() {
        let on = SegmentParams::default();
        assert!(on.end_representative_1d && !on.end_representative);
        assert!(end_representative(&on, 1));
        assert!(!end_representative(&on, 2));
        let all = SegmentParams {
            end_representative: true,
            end_representative_1d: false,
            ..Default::default()
        };
        assert!(end_representative(&all, 1) && end_representative(&all, 4));
        assert!(!end_representative(&SegmentParams::plain(), 1));
    }

    #[test]
    fn a_step_share_is_small_at_an_arrival_only() {
        // An approach whose steps halve, then a new segment from step 6,
        // its speed changed at step 10 (steps 0.6 → 0.4).
        let z = [
            0.0, 1.0, 1.5, 1.75, 1.875, 1.9375, 2.9375, 3.5375, 4.1375, 4.7375, 5.1375, 5.5375,
            5.9375,
        ];
        assert!(step_share(&z, 1, 5, 2).unwrap() < 0.1);
        assert!(step_share(&z, 1, 10, 2).unwrap() > 0.3);
        assert_eq!(SegmentParams::default().arrival_slowdown_1d, Some(0.2));
        assert_eq!(SegmentParams::plain().arrival_slowdown_1d, None);
        assert_eq!(step_share(&z, 1, 0, 2), None);
        assert_eq!(step_share(&[1.0, 1.0, 1.0], 1, 2, 2), None);
    }

    #[test]
    fn split_times_scale_with_the_length() {
        let lens = [51, 101, 1];
        let a = Transition { demo: 0, t: 20 };
        let b = Transition { demo: 1, t: 40 };
        assert_eq!(split_time(&a, &lens, false), 20.0);
        assert_eq!(split_time(&b, &lens, false), 40.0);
        assert_eq!(split_time(&a, &lens, true), 40.0);
        assert_eq!(split_time(&b, &lens, true), 40.0);
        // A one-step demonstration does not divide by zero.
        let c = Transition { demo: 2, t: 0 };
        assert_eq!(split_time(&c, &lens, true), 0.0);
    }

    #[test]
    fn the_time_between_two_laws_is_where_the_law_changes() {
        // Two feedback laws in the plane: toward (1, 0) at gain 0.15 for 25
        // steps, then toward (1, 1) at gain 0.25 for 25 steps. State 25 is
        // the last one the first law produced: the split is there.
        let law =
            |x: [f64; 2], g: [f64; 2], k: f64| [x[0] + k * (g[0] - x[0]), x[1] + k * (g[1] - x[1])];
        let mut x = [0.0, 0.0];
        let mut z = vec![x[0], x[1]];
        // A deterministic wobble of 1e-3 (a linear congruential draw), so
        // that no fit is exact.
        let mut r: u64 = 12345;
        let mut wobble = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((r >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 2e-3
        };
        for t in 1..=50 {
            x = if t <= 25 {
                law(x, [1.0, 0.0], 0.15)
            } else {
                law(x, [1.0, 1.0], 0.25)
            };
            z.extend([x[0] + wobble(), x[1] + wobble()]);
        }
        // (previous and next time, t, m, guard, span) and the split found.
        type Case = ((usize, usize), usize, usize, bool, Option<usize>, usize);
        let cases: &[Case] = &[
            // From either side within m = 10 steps.
            ((0, 50), 17, 10, false, None, 25),
            ((0, 50), 20, 10, false, None, 25),
            ((0, 50), 25, 10, false, None, 25),
            ((0, 50), 30, 10, false, None, 25),
            ((0, 50), 33, 10, false, None, 25),
            // From 22 with m = 3 the split is just within reach.
            ((0, 50), 22, 3, false, None, 25),
            // Without room for two pieces of 2 (q + 1) = 6 steps each, the
            // time stays.
            ((20, 31), 25, 10, false, None, 25),
            ((20, 31), 27, 10, false, None, 27),
            // With the guard, a time without room for its own two pieces
            // stays (26 is 5 steps from the next time 31: fewer than 6);
            // without it, it moves. A time with room moves either way.
            ((0, 31), 26, 10, false, None, 25),
            ((0, 31), 26, 10, true, None, 26),
            ((0, 50), 20, 10, true, None, 25),
            // Pieces of at most 12 steps from the split find it when every
            // candidate is within 12 steps of it (a candidate 12 or more
            // steps away sees one law on each side, and fits as well).
            ((0, 50), 22, 5, false, Some(12), 25),
        ];
        for &(range, t, m, guard, span, want) in cases {
            assert_eq!(
                two_law_split_within(&z, 2, range, t, m, (guard, span), None),
                want,
                "{range:?} from {t}, m {m}, guard {guard}, span {span:?}"
            );
        }
        // The pieces never reach past the previous or next time: from 40
        // with the next time at 45 the split stays within (lo + 6, 45 − 6).
        let u = two_law_split_within(&z, 2, (0, 45), 40, 15, (false, None), None);
        assert!((6..=39).contains(&u), "{u}");
        // One law throughout: every candidate fits about as well, and the
        // result stays inside the reach of t.
        let line: Vec<f64> = (0..=50).flat_map(|t| [t as f64, 0.5 * t as f64]).collect();
        let u = two_law_split_within(&line, 2, (0, 50), 25, 5, (false, None), None);
        assert!((20..=30).contains(&u), "{u}");
        // With a margin (`two_law_margin`): the real switch gains far more
        // than χ²₂(0.99) = 9.21 residual variances and still moves the
        // time, from either side and without or with the guard.
        for (t, guard) in [(17, false), (20, true), (33, false)] {
            let u = two_law_split_within(&z, 2, (0, 50), t, 10, (guard, None), Some(0.99));
            assert_eq!(u, 25, "from {t}, guard {guard}");
        }
        // One law and the wobble only: without a margin the noise picks a
        // split away from the time; with it the time stays.
        let mut x = [0.0, 0.0];
        let mut one = vec![x[0], x[1]];
        for _ in 1..=50 {
            x = law(x, [1.0, 1.0], 0.05);
            one.extend([x[0] + wobble(), x[1] + wobble()]);
        }
        let free = two_law_split_within(&one, 2, (0, 50), 25, 10, (false, None), None);
        assert_ne!(free, 25, "the noise alone should move it");
        for p in [0.95, 0.99] {
            let u = two_law_split_within(&one, 2, (0, 50), 25, 10, (false, None), Some(p));
            assert_eq!(u, 25, "margin {p}");
        }
        // A time without room for its own pieces cannot be compared, so
        // with a margin it stays even without the guard.
        let u = two_law_split_within(&z, 2, (0, 31), 26, 10, (false, None), Some(0.5));
        assert_eq!(u, 26);
    }

    #[test]
    fn a_hold_is_seen_at_the_start_and_after_a_time() {
        // Still at 0 for 5 states (within 0.05), then unit steps along x.
        let mut z: Vec<f64> = Vec::new();
        for t in 0..5 {
            z.extend([0.01 * t as f64, 0.0]);
        }
        for t in 1..=10 {
            z.extend([t as f64, 0.0]);
        }
        assert_eq!(held_from_start(&z, 2, 0.1), 4);
        assert_eq!(held_from_start(&z, 2, 100.0), 14);
        // Held after 0 for 3 steps, not after 5 (the steps are 1 long), and
        // not when the series ends within the 3 steps.
        assert!(held_after(&z, 2, 0, 0.1, 3));
        assert!(!held_after(&z, 2, 5, 0.1, 3));
        assert!(!held_after(&z, 2, 13, 100.0, 3));
    }

    #[test]
    fn a_corner_is_found_where_the_path_turns_most() {
        // An L: 20 unit steps along x, then 20 along y; the corner is step
        // 20, where the displacements before and after are orthogonal
        // (cosine 0), and a straight step has cosine 1.
        let mut z = Vec::new();
        for t in 0..=20 {
            z.extend([t as f64, 0.0]);
        }
        for t in 1..=20 {
            z.extend([20.0, t as f64]);
        }
        assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, 0.5), None, false), 20);
        assert_eq!(corner_near(&z, 2, 26, 0, (5, 10, 0.5), None, false), 20);
        // Out of reach (the smallest cosine within 10 steps of 8 is 0.55,
        // at 18), above the cosine bound, or the corner before `lo`:
        // unchanged.
        assert_eq!(corner_near(&z, 2, 8, 0, (5, 10, 0.5), None, false), 8);
        assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, -0.1), None, false), 14);
        assert_eq!(corner_near(&z, 2, 30, 26, (5, 10, 0.5), None, false), 30);
        // Within k steps of the corner the cosine is 1 − share of the
        // turn: steps 16–24 are all below 1, 20 is the smallest.
        assert_eq!(corner_near(&z, 2, 18, 0, (2, 3, 0.9), None, false), 20);
        // No motion on one side: no angle, the time stays.
        let still = vec![1.0; 2 * 30];
        assert_eq!(corner_near(&still, 2, 15, 0, (5, 10, 1.0), None, false), 15);
        // At speed through the corner, the steady gate admits it; where
        // the demonstration slows to a crawl into the corner (steps of
        // 0.1 over its last 6 steps, against 1 before) it does not.
        assert_eq!(
            corner_near(&z, 2, 14, 0, (5, 10, 0.5), Some(0.5), false),
            20
        );
        let mut slow = Vec::new();
        let mut x = 0.0;
        for t in 0..=20 {
            slow.extend([x, 0.0]);
            x += if t < 14 { 1.0 } else { 0.1 };
        }
        for t in 1..=20 {
            slow.extend([x - 0.1, t as f64 * 0.1]);
        }
        assert_eq!(corner_near(&slow, 2, 18, 0, (5, 10, 0.5), None, false), 20);
        assert_eq!(
            corner_near(&slow, 2, 18, 0, (5, 10, 0.5), Some(0.5), false),
            18
        );
        // With `at_speed`, a time on the fast leg of the L moves to the
        // corner; a time where the demonstration slows to a crawl (10 unit
        // steps after the corner, then steps of 0.1) stays, though the
        // corner 10 steps before it is taken without `at_speed`.
        assert_eq!(corner_near(&z, 2, 14, 0, (5, 10, 0.5), Some(0.5), true), 20);
        let mut crawl = z[..2 * 31].to_vec();
        for t in 1..=10 {
            crawl.extend([20.0, 10.0 + t as f64 * 0.1]);
        }
        assert_eq!(
            corner_near(&crawl, 2, 30, 0, (5, 10, 0.5), Some(0.5), false),
            20
        );
        assert_eq!(
            corner_near(&crawl, 2, 30, 0, (5, 10, 0.5), Some(0.5), true),
            30
        );
    }

    #[test]
    fn the_knee_of_a_steady_approach_is_its_arrival() {
        // 2-d: a straight approach to (0, 0) of 0.1 per step for 30 steps
        // (steps 0..=29, distance 3.0 down to 0.1), then a hold at (0, 0)
        // with a deterministic alternating wobble of ±0.05 for 25 steps.
        let mut z = Vec::new();
        for u in 0..30 {
            z.extend([0.1 * (30 - u) as f64, 0.0]);
        }
        for u in 0..25 {
            let w = if u % 2 == 0 { 0.05 } else { -0.05 };
            z.extend([0.0, w]);
        }
        // The hinge is exact but for the wobble: the knee is the first
        // step of the hold, whatever the present arrival it starts from.
        for b in [18, 30, 40] {
            assert_eq!(end_knee(&z, 2, b, 8), 30, "from {b}");
        }
        // An approach with no hold at all: the distances fall to the
        // end, every knee has s > 0 and the latest allowed one fits best.
        let ramp: Vec<f64> = (0..40).map(|u| 0.1 * (40 - u) as f64).collect();
        assert_eq!(end_knee(&ramp, 1, 30, 8), 32);
        // Nothing approaches (a flat series): no knee with s > 0, `b` stays.
        let flat = vec![1.0; 40];
        assert_eq!(end_knee(&flat, 1, 25, 8), 25);
    }

    #[test]
    fn a_pause_reports_the_arrival_and_an_approach_its_own_step() {
        // 1-d: approach 1 → 0 halving every step (steps 0..=11), a pause
        // at 0 for 12 steps (12..=23), then a departure upwards.
        let mut z: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
        z.extend((0..12).map(|u| 1e-3 * (u % 2) as f64));
        z.extend((1..6).map(|u| 0.2 * u as f64));
        // The first state within 0.12 of the pause is 2⁻⁴ (step 4).
        assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 10, None, 0), 4);
        // Too short a run for the test: the time stays.
        assert_eq!(pause_arrival(&z, 1, 23, 0, 0.12, 30, None, 0), 23);
        // Never before `lo`.
        assert_eq!(pause_arrival(&z, 1, 23, 8, 0.12, 10, None, 0), 8);
        // A steady approach (steps of 0.05) passes the 0.06 ball in two steps.
        let line: Vec<f64> = (0..30).map(|u| 0.05 * u as f64).collect();
        assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, None, 0), 29);
        // Bad input leaves the time alone.
        assert_eq!(pause_arrival(&line, 1, 40, 0, 0.12, 10, None, 0), 40);
        assert_eq!(pause_arrival(&line, 0, 5, 0, 0.12, 10, None, 0), 5);
    }

    #[test]
    fn an_s_curve_reverses_its_bend_and_one_arc_does_not() {
        // Unit-speed steps turning by 0.1 rad a step, left for 20 steps;
        // then left again (one arc) or right (an S-curve).
        let path = |second: f64| -> Vec<f64> {
            let (mut x, mut y, mut th) = (0.0f64, 0.0f64, 0.0f64);
            let mut z = vec![x, y];
            for u in 0..40 {
                th += if u < 20 { 0.1 } else { second };
                x += th.cos();
                y += th.sin();
                z.extend([x, y]);
            }
            z
        };
        assert_eq!(bend_reversal(&path(-0.1), 2, 20, 8, 0.2), Some(true));
        assert_eq!(bend_reversal(&path(0.1), 2, 20, 8, 0.2), Some(false));
        // A straight line does not bend at all.
        let line: Vec<f64> = (0..41).flat_map(|u| [u as f64, 0.5 * u as f64]).collect();
        assert_eq!(bend_reversal(&line, 2, 20, 8, 0.2), Some(false));
        // Too near an end, or a bend below the sine asked for.
        assert_eq!(bend_reversal(&path(-0.1), 2, 10, 8, 0.2), None);
        assert_eq!(bend_reversal(&path(-0.1), 2, 20, 8, 0.95), Some(false));
        // In three columns the same S-curve, tilted out of the plane.
        let tilted: Vec<f64> = path(-0.1)
            .chunks(2)
            .flat_map(|p| [p[0], 0.6 * p[1], 0.8 * p[1]])
            .collect();
        assert_eq!(bend_reversal(&tilted, 3, 20, 8, 0.2), Some(true));
    }

    #[test]
    fn a_still_run_counts_back_with_one_state_outside_tolerated() {
        // 1-d: far, then states at 0 with one outlier (step 6) inside.
        let z = [5.0, 4.0, 0.0, 0.01, 0.0, 0.02, 0.5, 0.0, 0.01, 0.0];
        assert_eq!(still_run_len(&z, 1, 9, 0, 0.06), 8);
        // Two states outside in a row end the run.
        let z2 = [0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 0.0];
        assert_eq!(still_run_len(&z2, 1, 6, 0, 0.06), 3);
        // Never before `lo`, and the state itself always counts.
        assert_eq!(still_run_len(&z, 1, 9, 5, 0.06), 5);
        assert_eq!(still_run_len(&z, 1, 1, 0, 0.06), 1);
    }

    #[test]
    fn a_pause_stands_out_of_its_regions_other_runs() {
        // Four 1-d demonstrations with two regions: an approach 1 → 0 by
        // steps of 0.1 (steps 0..=10), then a departure. Demonstration 3
        // holds at 0 for 12 more steps before it departs.
        let approach: Vec<f64> = (0..=10).map(|u| 1.0 - 0.1 * u as f64).collect();
        let depart: Vec<f64> = (1..=10).map(|u| -0.2 * u as f64).collect();
        let plain: Vec<f64> = approach.iter().chain(&depart).cloned().collect();
        let mut paused = approach.clone();
        paused.extend(std::iter::repeat_n(0.0, 12));
        paused.extend(&depart);
        let z = vec![plain.clone(), plain.clone(), plain, paused];
        // Times: the departure (the last state at 0) and the last row.
        let mut times = vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![22, 32]];
        pause_by_excess(&mut times, &z, 1, 0.12, (5, 2.0), None);
        // The paused one moves to its arrival (the first step within 0.12
        // of the pause's centre, 0.1 at step 9); the others and the last
        // region stay.
        assert_eq!(
            times,
            vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![9, 32]]
        );
        // An excess the run does not reach: nothing moves.
        let mut same = vec![vec![10, 20], vec![10, 20], vec![10, 20], vec![22, 32]];
        pause_by_excess(&mut same, &z, 1, 0.12, (20, 2.0), None);
        assert_eq!(same[3], vec![22, 32]);
    }

    #[test]
    fn a_pause_before_a_start_from_rest_reports_the_arrival() {
        // 1-d: approach 1 → 0 halving every step (steps 0..=11), a pause
        // at 0 for 12 steps (12..=23), then a start from rest whose steps
        // grow 0.002, 0.008, 0.03, 0.06, 0.1, 0.15, 0.2 (24..=30).
        let approach: Vec<f64> = (0..12).map(|u| 0.5f64.powi(u)).collect();
        let pause: Vec<f64> = (0..12).map(|u| 1e-3 * (u % 2) as f64).collect();
        let ramp = [0.002, 0.01, 0.04, 0.1, 0.2, 0.35, 0.55];
        let z: Vec<f64> = [&approach[..], &pause, &ramp].concat();
        let test = |u: usize| pause_arrival(&z, 1, u, 0, 0.12, 10, None, 0);
        let start = (3.0, Some(0.25), Some(0.3));
        // Seven steps up the ramp the pause test alone sees no pause.
        assert_eq!(test(30), 30);
        // From where the demonstration started, it finds the pause and its
        // arrival, the first state within 0.12 of it (2⁻⁴, step 4).
        assert_eq!(pause_before_start(&z, 1, 30, 0, test, start), 4);
        // Never before `lo`.
        let from8 = |u: usize| pause_arrival(&z, 1, u, 8, 0.12, 10, None, 0);
        assert_eq!(pause_before_start(&z, 1, 30, 8, from8, start), 8);
        // A start from rest straight after the approach: no pause, no move.
        let z2: Vec<f64> = [&approach[..], &ramp].concat();
        let test2 = |u: usize| pause_arrival(&z2, 1, u, 0, 0.12, 10, None, 0);
        assert_eq!(pause_before_start(&z2, 1, 18, 0, test2, start), 18);
        // A ramp that does not climb back to a real speed (its last step
        // 0.03 against the approach's 0.5): no move.
        let slow: Vec<f64> = [&approach[..], &pause, &[0.002, 0.01, 0.04][..]].concat();
        let test3 = |u: usize| pause_arrival(&slow, 1, u, 0, 0.12, 10, None, 0);
        assert_eq!(pause_before_start(&slow, 1, 26, 0, test3, start), 26);
        // Without the climb condition the same ramp does lead back to it.
        assert_eq!(
            pause_before_start(&slow, 1, 26, 0, test3, (3.0, None, None)),
            4
        );
    }

    #[test]
    fn a_full_stop_between_two_motions_is_found_and_a_steady_motion_has_none() {
        // 1-d: a bell-shaped reach 0 → 1 (steps 0..=20), then back to 0
        // (21..=40): the slowest step is the turn at 20.
        let bell = |s: f64| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let mut z: Vec<f64> = (0..=20).map(|u| bell(u as f64 / 20.0)).collect();
        z.extend((1..=20).map(|u| 1.0 - bell(u as f64 / 20.0)));
        assert_eq!(full_stop(&z, 1, 0, 40, 0.25, None), Some(20));
        // A reversal is a turn of cosine −1.
        assert_eq!(full_stop(&z, 1, 0, 40, 0.25, Some((0.5, 5))), Some(20));
        // One reach alone slows down at both ends, with no motion beyond:
        // none; nor in a run too short for the margins.
        assert_eq!(full_stop(&z, 1, 0, 20, 0.25, None), None);
        assert_eq!(full_stop(&z, 1, 0, 8, 0.25, None), None);
        // A steady motion: none.
        let line: Vec<f64> = (0..40).map(|u| 0.05 * u as f64).collect();
        assert_eq!(full_stop(&line, 1, 0, 39, 0.25, None), None);
        // Slowing down to 0.1 and speeding up along the same line (a
        // speed change, not a sub-goal): a stop at ρ = 0.25, none with the
        // turn condition.
        let mut v = 0.0;
        let mut slow = vec![0.0];
        for u in 1..40 {
            v += if u < 20 { 0.5f64.powi(u / 4) } else { 0.5 };
            slow.push(v);
        }
        assert!(full_stop(&slow, 1, 0, 39, 0.25, None).is_some());
        assert_eq!(full_stop(&slow, 1, 0, 39, 0.25, Some((0.5, 5))), None);
    }

    #[test]
    fn a_noisy_pause_is_found_with_a_widened_or_a_smoothed_ball() {
        // 1-d: approach 1 → 0 halving every step (steps 0..=5), a pause at
        // 0 whose states go −0.05, +0.05, −0.05 over and over (steps
        // 6..=19, +0.05 at 19), then a departure.
        let mut z: Vec<f64> = (0..6).map(|u| 0.5f64.powi(u)).collect();
        z.extend((0..14).map(|u| if u % 3 == 1 { 0.05 } else { -0.05 }));
        z.extend((1..6).map(|u| 0.2 * u as f64));
        // The fixed ball (0.06 around the state at 19) holds one state in
        // three, and two in a row are outside.
        assert_eq!(pause_arrival(&z, 1, 19, 0, 0.12, 10, None, 0), 19);
        // Widened to 2 median steps (0.1): the radii become 0.4 and 0.2.
        let t = pause_arrival(&z, 1, 19, 0, 0.12, 10, Some(2.0), 0);
        assert!(t <= 6, "{t}");
        // Smoothed over 2 states the pause's states are 0: the fixed ball.
        let t = pause_arrival(&z, 1, 19, 0, 0.12, 10, None, 2);
        assert!(t <= 6, "{t}");
        // A steady approach stays a steady approach either way.
        let line: Vec<f64> = (0..30).map(|u| 0.05 * u as f64).collect();
        assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, Some(2.0), 0), 29);
        assert_eq!(pause_arrival(&line, 1, 29, 0, 0.12, 10, None, 4), 29);
        assert_eq!(SegmentParams::default().pause_noise, None);
        assert_eq!(SegmentParams::default().pause_smooth, 0);
        assert_eq!(SegmentParams::plain().pause_noise, None);
    }

    #[test]
    fn a_step_share_in_several_dimensions_and_with_a_wider_neighbourhood() {
        // 2-d: steps of length 0.5 (0.3, 0.4), then one of length 0.05.
        let mut z = vec![0.0, 0.0];
        for u in 1..=6 {
            z.extend([0.3 * u as f64, 0.4 * u as f64]);
        }
        z.extend([1.8 + 0.03, 2.4 + 0.04]);
        assert!((step_share(&z, 2, 3, 0).unwrap() - 1.0).abs() < 1e-12);
        assert!((step_share(&z, 2, 7, 0).unwrap() - 0.1).abs() < 1e-12);
        // The smallest step within 4 steps of step 3 reaches step 7.
        assert!((step_share(&z, 2, 3, 4).unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(SegmentParams::default().arrival_slowdown_nd, None);
        assert_eq!(SegmentParams::default().arrival_slowdown_near, 2);
        assert_eq!(SegmentParams::plain().arrival_slowdown_nd, None);
    }

    #[test]
    fn the_moving_average_is_centred_and_cut_at_the_ends() {
        // Two columns: t and t².
        let z: Vec<f64> = (0..6).flat_map(|t| [t as f64, (t * t) as f64]).collect();
        let m = moving_average(&z, 2, 3, DenoiseEdges::Cut);
        // Interior: the mean of t−1, t, t+1 (exact for a line; t² gains 2/3).
        for t in 1..5 {
            assert!((m[t * 2] - t as f64).abs() < 1e-12);
            assert!((m[t * 2 + 1] - ((t * t) as f64 + 2.0 / 3.0)).abs() < 1e-12);
        }
        // Ends: the two steps that exist.
        assert!((m[0] - 0.5).abs() < 1e-12 && (m[1] - 0.5).abs() < 1e-12);
        assert!((m[10] - 4.5).abs() < 1e-12 && (m[11] - 20.5).abs() < 1e-12);
        assert_eq!(
            moving_average(&[], 2, 3, DenoiseEdges::Cut),
            Vec::<f64>::new()
        );
    }

    #[test]
    fn linear_ends_keep_a_steady_motion_and_fit_a_line_elsewhere() {
        // A line 1 + 2t and a parabola t², width 5 over 9 steps.
        let z: Vec<f64> = (0..9)
            .flat_map(|t| [1.0 + 2.0 * t as f64, (t * t) as f64])
            .collect();
        let m = moving_average(&z, 2, 5, DenoiseEdges::Linear);
        let cut = moving_average(&z, 2, 5, DenoiseEdges::Cut);
        for t in 0..9 {
            // The line is reproduced at every step, the ends included.
            assert!((m[t * 2] - (1.0 + 2.0 * t as f64)).abs() < 1e-12, "t {t}");
        }
        // The interior is the centred mean, as with the cut ends.
        for t in 2..7 {
            assert_eq!(m[t * 2 + 1], cut[t * 2 + 1]);
        }
        // At the first step the parabola's least-squares line over t = 0..4
        // (slope 4, mean 6 at t = 2) gives 6 − 8 = −2; the cut mean 5/3.
        assert!((m[1] + 2.0).abs() < 1e-12);
        assert!((cut[1] - 5.0 / 3.0).abs() < 1e-12);
        assert!((cut[0] - 3.0).abs() < 1e-12);
        // Fewer steps than the width: the cut mean.
        let short = &z[..6];
        assert_eq!(
            moving_average(short, 2, 5, DenoiseEdges::Linear),
            moving_average(short, 2, 5, DenoiseEdges::Cut)
        );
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
        // Straight at constant speed: a pass, but not with a speed change asked for.
        let line = series(&|_| [0.1, 0.0]);
        assert!(passes_smoothly(&line, 2, 10, 3, lim, None));
        assert!(!passes_smoothly(&line, 2, 10, 3, lim, Some(1.2)));
        // Speeding up ×2 at step 11 on the same line: a pass, with or without it.
        let faster = series(&|t| [if t > 10 { 0.2 } else { 0.1 }, 0.0]);
        assert!(passes_smoothly(&faster, 2, 10, 3, lim, None));
        assert!(passes_smoothly(&faster, 2, 10, 3, lim, Some(1.2)));
        // A right angle at step 10: a turn.
        let corner = series(&|t| if t > 10 { [0.0, 0.1] } else { [0.1, 0.0] });
        assert!(!passes_smoothly(&corner, 2, 10, 3, lim, None));
        // Nearly stopping at step 10 (step share 0.05): an arrival.
        let stop = series(&|t| [if t == 10 { 0.005 } else { 0.1 }, 0.0]);
        assert!(!passes_smoothly(&stop, 2, 10, 3, lim, None));
        // Within `m` steps of an end: no verdict.
        assert!(!passes_smoothly(&line, 2, 3, 3, lim, None));
        assert!(!passes_smoothly(&line, 2, 17, 3, lim, None));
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
    fn a_boundary_moves_to_where_the_two_laws_fit_best() {
        // One column: a decay towards 0 (Δz = −0.5 z), then from step 12 a
        // constant climb (Δz = +0.3). Windows of 2 states ending at t.
        let mut z = vec![8.0];
        for t in 1..24 {
            let prev: f64 = z[t - 1];
            z.push(if t <= 12 {
                prev - 0.5 * prev
            } else {
                prev + 0.3
            });
        }
        let seg = TscSegmenter::new(SegmentParams {
            window: 2,
            ..SegmentParams::default()
        })
        .unwrap();
        // 23 windows (k = 0..22, window k is the step pair (k, k + 1)).
        // The true boundary is after window 11 (the last decay step 11 → 12).
        // Put it three windows early, then three late, but keep six of each
        // run on its own side so each law is fitted on its own steps.
        for (given, want) in [(8usize, 11usize), (14, 11), (11, 11)] {
            let mut labels = vec![
                (0..23)
                    .map(|k| if k <= given { 0 } else { 1 })
                    .collect::<Vec<_>>(),
            ];
            // The fitted laws see the mislabelled steps too; with m = 4 the
            // boundary reaches the true one.
            let moved = seg.refine_boundaries(&mut labels, std::slice::from_ref(&z), 1, 4);
            let b = labels[0].iter().position(|&c| c == 1).unwrap() - 1;
            assert_eq!(b, want, "from {given}: {:?}", labels[0]);
            assert_eq!(moved, usize::from(given != want));
        }
        // m = 1 moves it by one window at most.
        let mut labels = vec![
            (0..23)
                .map(|k| if k <= 8 { 0 } else { 1 })
                .collect::<Vec<_>>(),
        ];
        seg.refine_boundaries(&mut labels, std::slice::from_ref(&z), 1, 1);
        assert_eq!(labels[0].iter().position(|&c| c == 1).unwrap() - 1, 9);
        // One cluster only: nothing to move.
        let mut one = vec![vec![3; 23]];
        assert_eq!(
            seg.refine_boundaries(&mut one, std::slice::from_ref(&z), 1, 4),
            0
        );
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

    #[test]
    fn the_union_test_per_demonstration_tells_one_law_from_two() {
        // Five demonstrations in the plane, each turning about the origin
        // at its own rate (one law per demonstration, different across
        // them), labelled in two halves. With `two`, the second half turns
        // the other way: an S-curve, a second law in every demonstration.
        let run = |two: bool, seed: u64| {
            let mut rng = swirl_core::seed::rng(seed);
            let mut noise = || -> f64 {
                rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng)
            };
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
        for bad in [-0.1, 1.5, f64::NAN] {
            let p = SegmentParams {
                merge_opposite_turns: Some(bad),
                ..SegmentParams::default()
            };
            assert!(TscSegmenter::new(p).is_err(), "{bad}");
        }
        for bad in [0.0, -1.0] {
            let p = SegmentParams {
                merge_union_f: Some(bad),
                ..SegmentParams::default()
            };
            assert!(TscSegmenter::new(p).is_err(), "{bad}");
        }
        for bad in [0.0, 1.5, f64::NAN] {
            let p = SegmentParams {
                denoise_prune: Some(bad),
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
}

//! The supervised baseline: a multi-class SVM policy fitted to the
//! demonstrations' (observation, action) pairs, with no further learning.
//!
//! Solvers (no shrinking, random order each epoch from the seed):
//! - one-vs-rest: the dual coordinate descent of Hsieh et al. (2008) for the
//!   L1-loss (hinge) SVM, one binary problem per action present;
//! - Crammer–Singer: the sequential dual method of Keerthi et al. (2008)
//!   (LIBLINEAR's `MCSVM_CS`): each sample's block of `M` dual variables is
//!   optimized exactly by the sorting algorithm of Crammer & Singer.
//!
//! Both run on the linear kernel with explicit weights, or on a Gaussian
//! kernel in dual form (scores of every sample kept up to date; the kernel
//! matrix cached when it has at most 2²⁵ entries, i.e. up to 5792 pairs,
//! 256 MiB; otherwise each row is recomputed, vectorized, when it is
//! needed). The bias is an extra constant input 1 (regularized, as
//! LIBLINEAR), i.e. `K(x, x') + 1`.
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};
use swirl_core::{
    CurvePoint, Demonstration, Env, LearningCurve, Policy, PolicyLearner, PolicyTask, Trained,
    evaluate_episodes, seed,
};

use crate::error::{PolicyError, Result};

/// The kernel of the SVM.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Kernel {
    /// `K(x, x') = x·x'` (explicit weights).
    #[default]
    Linear,
    /// `K(x, x') = exp(−γ‖x − x'‖²)` on standardized inputs; `gamma: None`
    /// means `1 / dim` (scikit-learn's `"scale"` on standardized data).
    Rbf {
        /// γ > 0.
        gamma: Option<f64>,
    },
}

/// How several actions are separated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Multiclass {
    /// One binary SVM per action against the rest; predict the highest score.
    #[default]
    OneVsRest,
    /// The joint multi-class SVM of Crammer & Singer (2001).
    CrammerSinger,
}

/// Parameters of the SVM baseline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SvmParams {
    /// Kernel. Default linear.
    pub kernel: Kernel,
    /// Multi-class scheme. Default one-vs-rest.
    pub multiclass: Multiclass,
    /// Soft-margin penalty `C > 0`. Default 1 (LIBLINEAR / scikit-learn).
    pub c: f64,
    /// Standardize every observation component to zero mean and unit
    /// variance over the training pairs (constant components are only
    /// centred). Default true.
    pub standardize: bool,
    /// Add a constant input 1 (a regularized bias). Default true.
    pub bias: bool,
    /// Stop when the largest dual (projected-gradient) violation of an epoch
    /// is below `tol`. Default 1e-3.
    pub tol: f64,
    /// Epoch limit. Default 1000.
    pub max_epochs: usize,
}

impl Default for SvmParams {
    fn default() -> Self {
        SvmParams {
            kernel: Kernel::Linear,
            multiclass: Multiclass::OneVsRest,
            c: 1.0,
            standardize: true,
            bias: true,
            tol: 1e-3,
            max_epochs: 1000,
        }
    }
}

impl SvmParams {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.c > 0.0) || !self.c.is_finite() {
            return Err(PolicyError::param(
                "c",
                format!("must be positive and finite, got {}", self.c),
            ));
        }
        if !(self.tol > 0.0) || !self.tol.is_finite() {
            return Err(PolicyError::param(
                "tol",
                format!("must be positive, got {}", self.tol),
            ));
        }
        if self.max_epochs == 0 {
            return Err(PolicyError::param("max_epochs", "must be positive"));
        }
        if let Kernel::Rbf { gamma: Some(g) } = self.kernel
            && (!(g > 0.0) || !g.is_finite())
        {
            return Err(PolicyError::param(
                "gamma",
                format!("must be positive, got {g}"),
            ));
        }
        Ok(())
    }
}

/// The fitted scoring function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SvmModel {
    /// `score_m(z) = w_m · [z, 1]` (row-major `classes × (dim + 1)`; the last
    /// column is the bias weight, 0 without bias).
    Linear {
        /// Weights.
        weights: Vec<f64>,
    },
    /// `score_m(z) = Σᵢ coef[m·n_sv + i]·(exp(−γ‖z − svᵢ‖²) + b²)`.
    Kernel {
        /// γ.
        gamma: f64,
        /// Bias input `b` (1 or 0).
        bias: f64,
        /// Support vectors (standardized), row-major.
        support: Vec<f64>,
        /// Dual coefficients, `classes × n_sv`.
        coef: Vec<f64>,
    },
}

/// A fitted SVM policy: standardize, score each action, take the best
/// (lowest action on ties).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SvmPolicy {
    /// Observation dimension.
    pub dim: usize,
    /// Per component mean subtracted before scoring.
    pub mean: Vec<f64>,
    /// Per component factor applied after centring (1/std, or 1).
    pub scale: Vec<f64>,
    /// The action of every class, in class order.
    pub actions: Vec<usize>,
    /// The scoring function.
    pub model: SvmModel,
    #[serde(skip)]
    scratch: Vec<f64>,
}

impl SvmPolicy {
    /// Scores of every class for a raw observation.
    pub fn scores(&self, obs: &[f64]) -> Vec<f64> {
        let mut z = vec![0.0; self.dim];
        self.standardize(obs, &mut z);
        let mut s = vec![0.0; self.actions.len()];
        self.score_into(&z, &mut s);
        s
    }

    /// The predicted action of a raw observation.
    pub fn predict(&self, obs: &[f64]) -> usize {
        let s = self.scores(obs);
        self.actions[crate::qlearn::argmax_first(&s)]
    }

    fn standardize(&self, obs: &[f64], z: &mut [f64]) {
        for j in 0..self.dim {
            z[j] = (obs.get(j).copied().unwrap_or(0.0) - self.mean[j]) * self.scale[j];
        }
    }

    fn score_into(&self, z: &[f64], s: &mut [f64]) {
        let m = self.actions.len();
        match &self.model {
            SvmModel::Linear { weights } => {
                let p = self.dim + 1;
                for c in 0..m {
                    let w = &weights[c * p..(c + 1) * p];
                    s[c] = w[self.dim] + (0..self.dim).map(|j| w[j] * z[j]).sum::<f64>();
                }
            }
            SvmModel::Kernel {
                gamma,
                bias,
                support,
                coef,
            } => {
                let nsv = support.len() / self.dim.max(1);
                s.iter_mut().for_each(|x| *x = 0.0);
                for i in 0..nsv {
                    let sv = &support[i * self.dim..(i + 1) * self.dim];
                    let d2: f64 = sv.iter().zip(z).map(|(a, b)| (a - b) * (a - b)).sum();
                    let k = gauss(-gamma * d2) + bias * bias;
                    for c in 0..m {
                        s[c] += coef[c * nsv + i] * k;
                    }
                }
            }
        }
    }
}

impl Policy for SvmPolicy {
    fn reset(&mut self) {}
    fn act(&mut self, obs: &[f64]) -> usize {
        let m = self.actions.len();
        let mut buf = std::mem::take(&mut self.scratch);
        buf.resize(self.dim + m, 0.0);
        let (z, s) = buf.split_at_mut(self.dim);
        self.standardize(obs, z);
        self.score_into(z, s);
        let a = self.actions[crate::qlearn::argmax_first(s)];
        self.scratch = buf;
        a
    }
}

/// The dual variables' view of the scoring functions.
trait Dual {
    fn qii(&self, i: usize) -> f64;
    fn prepare(&mut self, i: usize);
    fn score(&self, i: usize, m: usize) -> f64;
    fn add(&mut self, i: usize, m: usize, delta: f64);
}

/// Linear kernel with explicit weights `w_m` over `[x, b]`.
struct LinearDual<'a> {
    x: &'a [f64],
    p: usize,
    b: f64,
    w: Vec<f64>,
}

impl Dual for LinearDual<'_> {
    fn qii(&self, i: usize) -> f64 {
        let r = &self.x[i * self.p..(i + 1) * self.p];
        r.iter().map(|v| v * v).sum::<f64>() + self.b * self.b
    }
    fn prepare(&mut self, _i: usize) {}
    fn score(&self, i: usize, m: usize) -> f64 {
        let p = self.p;
        let r = &self.x[i * p..(i + 1) * p];
        let w = &self.w[m * (p + 1)..(m + 1) * (p + 1)];
        w[p] * self.b + r.iter().zip(w).map(|(a, b)| a * b).sum::<f64>()
    }
    fn add(&mut self, i: usize, m: usize, delta: f64) {
        let p = self.p;
        let r = &self.x[i * p..(i + 1) * p];
        let w = &mut self.w[m * (p + 1)..(m + 1) * (p + 1)];
        for j in 0..p {
            w[j] += delta * r[j];
        }
        w[p] += delta * self.b;
    }
}

/// Gaussian kernel in dual form: `f[m·n + j]` = score of sample `j` for class `m`.
struct KernelDual<'a> {
    x: &'a [f64],
    /// `x` column-major (`p × n`), for rows that vectorize over samples.
    xt: Vec<f64>,
    p: usize,
    n: usize,
    gamma: f64,
    b2: f64,
    cache: Option<Vec<f64>>,
    row: Vec<f64>,
    /// The sample whose row `prepare` made current.
    cur: usize,
    f: Vec<f64>,
}

/// `eˣ` for the kernel's `x = −γ‖a − b‖² ≤ 0`: the branch-free polynomial
/// of `swirl_core::stats::exp_nonpositive` (relative error below 1e-14),
/// so a whole kernel row vectorizes. Training and prediction both use it.
#[inline(always)]
fn gauss(x: f64) -> f64 {
    swirl_core::stats::exp_nonpositive(x)
}

/// One kernel row `out[j] = K(a, x_j)` over all samples `x_j` (stored
/// column-major in `xt`), run by [`pulp::Arch::dispatch`] so both passes are compiled for the
/// widest instruction set the CPU has; every variant does the same
/// operations in the same order (no fused multiply-add), so the row is the
/// same bits on every machine.
struct KernelRow<'a> {
    a: &'a [f64],
    /// The samples column-major: `xt[k·n + j]` is coordinate `k` of sample `j`.
    xt: &'a [f64],
    gamma: f64,
    b2: f64,
    out: &'a mut [f64],
}

impl pulp::WithSimd for KernelRow<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let KernelRow {
            a,
            xt,
            gamma,
            b2,
            out,
        } = self;
        // ‖a − x_j‖² summed over the coordinates in order, a coordinate at a
        // time over all samples; then the exponent and one exponential per
        // entry.
        let n = out.len();
        out.iter_mut().for_each(|r| *r = 0.0);
        for (&ak, col) in a.iter().zip(xt.chunks_exact(n)) {
            for (r, &v) in out.iter_mut().zip(col) {
                *r += (ak - v) * (ak - v);
            }
        }
        for r in out.iter_mut() {
            *r = gauss(-gamma * *r) + b2;
        }
    }
}

/// The kernel matrix is cached when it has at most this many entries (256 MiB).
const KERNEL_CACHE_ENTRIES: usize = 1 << 25;

impl KernelDual<'_> {
    /// Kernel row `i` into `out`.
    fn row_into(&self, i: usize, out: &mut [f64]) {
        let p = self.p;
        pulp::Arch::new().dispatch(KernelRow {
            a: &self.x[i * p..(i + 1) * p],
            xt: &self.xt,
            gamma: self.gamma,
            b2: self.b2,
            out,
        });
    }

    /// The whole kernel matrix, when it has at most `max_entries` entries.
    fn build_cache(&mut self, max_entries: usize) {
        let n = self.n;
        if n.checked_mul(n).is_none_or(|e| e > max_entries) {
            return;
        }
        let mut k = vec![0.0; n * n];
        for (i, row) in k.chunks_exact_mut(n).enumerate() {
            self.row_into(i, row);
        }
        self.cache = Some(k);
    }
}

impl Dual for KernelDual<'_> {
    fn qii(&self, _i: usize) -> f64 {
        1.0 + self.b2
    }
    fn prepare(&mut self, i: usize) {
        self.cur = i;
        if self.cache.is_none() {
            let mut row = std::mem::take(&mut self.row);
            self.row_into(i, &mut row);
            self.row = row;
        }
    }
    fn score(&self, i: usize, m: usize) -> f64 {
        self.f[m * self.n + i]
    }
    fn add(&mut self, _i: usize, m: usize, delta: f64) {
        let n = self.n;
        let row = match &self.cache {
            Some(c) => &c[self.cur * n..(self.cur + 1) * n],
            None => &self.row[..],
        };
        let f = &mut self.f[m * n..(m + 1) * n];
        for (fj, &kj) in f.iter_mut().zip(row) {
            *fj += delta * kj;
        }
    }
}

/// One-vs-rest dual coordinate descent. `alpha[m·n + i]` ∈ [0, C]; the
/// scoring function of class `m` is `Σᵢ alpha·yᵢ·φ(xᵢ)`. Returns epochs run.
fn solve_ovr(
    dual: &mut impl Dual,
    labels: &[usize],
    classes: usize,
    params: &SvmParams,
    rng: &mut seed::Rng,
    alpha: &mut [f64],
) -> usize {
    let n = labels.len();
    let c = params.c;
    let mut order: Vec<usize> = (0..n).collect();
    let mut epochs = 0;
    for m in 0..classes {
        for _ in 0..params.max_epochs {
            epochs += 1;
            order.shuffle(rng);
            let mut viol: f64 = 0.0;
            for &i in &order {
                let y = if labels[i] == m { 1.0 } else { -1.0 };
                let q = dual.qii(i);
                if q <= 0.0 {
                    continue;
                }
                let a = alpha[m * n + i];
                let g = y * dual.score(i, m) - 1.0;
                let pg = if a <= 0.0 {
                    g.min(0.0)
                } else if a >= c {
                    g.max(0.0)
                } else {
                    g
                };
                viol = viol.max(pg.abs());
                if pg.abs() > 1e-14 {
                    let na = (a - g / q).clamp(0.0, c);
                    if na != a {
                        dual.prepare(i);
                        dual.add(i, m, (na - a) * y);
                        alpha[m * n + i] = na;
                    }
                }
            }
            if viol < params.tol {
                break;
            }
        }
    }
    epochs
}

/// Crammer & Singer's per-sample sub-problem: minimize
/// `½A‖α‖² + Bᵀα` subject to `αₘ ≤ Cₘ` (`C` at the true class, 0 elsewhere)
/// and `Σₘ αₘ = 0`.
fn cs_subproblem(a: f64, y: usize, c: f64, b: &[f64], d: &mut Vec<f64>, out: &mut [f64]) {
    let m = b.len();
    d.clear();
    d.extend_from_slice(b);
    d[y] += a * c;
    d.sort_by(|u, v| v.total_cmp(u));
    let mut beta = d[0] - a * c;
    let mut r = 1;
    while r < m && beta < r as f64 * d[r] {
        beta += d[r];
        r += 1;
    }
    beta /= r as f64;
    for k in 0..m {
        let cap = if k == y { c } else { 0.0 };
        out[k] = ((beta - b[k]) / a).min(cap);
    }
}

/// Crammer–Singer sequential dual method. `alpha[i·M + m]`; the scoring
/// function of class `m` is `Σᵢ alpha[i,m]·φ(xᵢ)`. Returns epochs run.
fn solve_cs(
    dual: &mut impl Dual,
    labels: &[usize],
    classes: usize,
    params: &SvmParams,
    rng: &mut seed::Rng,
    alpha: &mut [f64],
) -> usize {
    let n = labels.len();
    let c = params.c;
    let mut order: Vec<usize> = (0..n).collect();
    let mut g = vec![0.0; classes];
    let mut b = vec![0.0; classes];
    let mut new = vec![0.0; classes];
    let mut d = Vec::with_capacity(classes);
    let mut epochs = 0;
    for _ in 0..params.max_epochs {
        epochs += 1;
        order.shuffle(rng);
        let mut viol: f64 = 0.0;
        for &i in &order {
            let a = dual.qii(i);
            if a <= 0.0 {
                continue;
            }
            let y = labels[i];
            let al = &alpha[i * classes..(i + 1) * classes];
            let (mut maxg, mut ming) = (f64::NEG_INFINITY, f64::INFINITY);
            for m in 0..classes {
                g[m] = dual.score(i, m) + if m == y { 0.0 } else { 1.0 };
                maxg = maxg.max(g[m]);
                let movable_down = if m == y { al[m] < c } else { al[m] < 0.0 };
                if movable_down {
                    ming = ming.min(g[m]);
                }
            }
            // The true class can always increase while below C, so ming is finite
            // unless alpha[i, y] = C and every other is 0 (then maxg - ming uses g[y]).
            if !ming.is_finite() {
                ming = g[y];
            }
            viol = viol.max(maxg - ming);
            if maxg - ming <= 1e-12 {
                continue;
            }
            for m in 0..classes {
                b[m] = g[m] - a * al[m];
            }
            cs_subproblem(a, y, c, &b, &mut d, &mut new);
            dual.prepare(i);
            for m in 0..classes {
                let delta = new[m] - alpha[i * classes + m];
                if delta.abs() > 1e-14 {
                    dual.add(i, m, delta);
                    alpha[i * classes + m] = new[m];
                }
            }
        }
        if viol < params.tol {
            break;
        }
    }
    epochs
}

/// Diagnostics of a fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SvmFit {
    /// The policy.
    pub policy: SvmPolicy,
    /// Fraction of training pairs predicted correctly.
    pub train_accuracy: f64,
    /// Solver epochs run (summed over the binary problems for one-vs-rest).
    pub epochs: usize,
    /// Primal objective of the solution (summed over binary problems for
    /// one-vs-rest), on standardized inputs.
    pub primal: f64,
    /// Dual objective (same convention, so `primal − dual ≥ 0` is the gap).
    pub dual: f64,
}

/// Fit an SVM to `(observation, action)` pairs (`x` row-major `n × dim`).
/// Actions may be any indices; only those present become classes.
pub fn fit_svm(
    x: &[f64],
    dim: usize,
    actions: &[usize],
    params: &SvmParams,
    seed_value: u64,
) -> Result<SvmFit> {
    fit_svm_cached(x, dim, actions, params, seed_value, KERNEL_CACHE_ENTRIES)
}

/// [`fit_svm`] with the kernel matrix cached up to `cache_entries` entries
/// (the result does not depend on it).
fn fit_svm_cached(
    x: &[f64],
    dim: usize,
    actions: &[usize],
    params: &SvmParams,
    seed_value: u64,
    cache_entries: usize,
) -> Result<SvmFit> {
    params.validate()?;
    let n = actions.len();
    if n == 0 || dim == 0 || x.len() != n * dim {
        return Err(PolicyError::Invalid(format!(
            "the SVM needs at least one pair of a {dim}-dimensional observation and an action"
        )));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(PolicyError::Invalid("an SVM input is not finite".into()));
    }
    let mut classes_sorted: Vec<usize> = actions.to_vec();
    classes_sorted.sort_unstable();
    classes_sorted.dedup();
    let labels: Vec<usize> = actions
        .iter()
        .map(|a| classes_sorted.binary_search(a).unwrap_or(0))
        .collect();
    let mc = classes_sorted.len();
    // Standardization.
    let mut mean = vec![0.0; dim];
    let mut scale = vec![1.0; dim];
    if params.standardize {
        for i in 0..n {
            for j in 0..dim {
                mean[j] += x[i * dim + j];
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        for j in 0..dim {
            let var: f64 = (0..n)
                .map(|i| (x[i * dim + j] - mean[j]).powi(2))
                .sum::<f64>()
                / n as f64;
            let sd = var.sqrt();
            scale[j] = if sd > 1e-12 * (1.0 + mean[j].abs()) {
                1.0 / sd
            } else {
                1.0
            };
        }
    }
    let z: Vec<f64> = (0..n * dim)
        .map(|t| (x[t] - mean[t % dim]) * scale[t % dim])
        .collect();
    let b = if params.bias { 1.0 } else { 0.0 };
    let mut rng = seed::rng(seed::derive_str(seed_value, "svm"));
    let c = params.c;
    let mk_policy = |model: SvmModel| SvmPolicy {
        dim,
        mean: mean.clone(),
        scale: scale.clone(),
        actions: classes_sorted.clone(),
        model,
        scratch: Vec::new(),
    };
    let (policy, epochs, primal, dual_obj) = if mc == 1 {
        let model = SvmModel::Linear {
            weights: vec![0.0; dim + 1],
        };
        (mk_policy(model), 0, 0.0, 0.0)
    } else {
        match params.kernel {
            Kernel::Linear => {
                let mut d = LinearDual {
                    x: &z,
                    p: dim,
                    b,
                    w: vec![0.0; mc * (dim + 1)],
                };
                let (epochs, alpha_sum) = run_solver(&mut d, &labels, mc, params, &mut rng);
                let w = d.w;
                let p1 = dim + 1;
                let norm2: Vec<f64> = (0..mc)
                    .map(|m| w[m * p1..(m + 1) * p1].iter().map(|v| v * v).sum())
                    .collect();
                let scores = |i: usize, m: usize| {
                    let r = &z[i * dim..(i + 1) * dim];
                    let wm = &w[m * p1..(m + 1) * p1];
                    wm[dim] * b + r.iter().zip(wm).map(|(u, v)| u * v).sum::<f64>()
                };
                let (pr, du) = objectives(params, &labels, mc, &norm2, scores, alpha_sum, c);
                (mk_policy(SvmModel::Linear { weights: w }), epochs, pr, du)
            }
            Kernel::Rbf { gamma } => {
                let gamma = gamma.unwrap_or(1.0 / dim as f64);
                let mut xt = vec![0.0; n * dim];
                for (j, r) in z.chunks_exact(dim).enumerate() {
                    for (k, &v) in r.iter().enumerate() {
                        xt[k * n + j] = v;
                    }
                }
                let mut d = KernelDual {
                    x: &z,
                    xt,
                    p: dim,
                    n,
                    gamma,
                    b2: b * b,
                    cache: None,
                    row: vec![0.0; n],
                    cur: 0,
                    f: vec![0.0; mc * n],
                };
                d.build_cache(cache_entries);
                let mut alpha = vec![0.0; mc * n];
                let epochs = match params.multiclass {
                    Multiclass::OneVsRest => {
                        solve_ovr(&mut d, &labels, mc, params, &mut rng, &mut alpha)
                    }
                    Multiclass::CrammerSinger => {
                        solve_cs(&mut d, &labels, mc, params, &mut rng, &mut alpha)
                    }
                };
                // Coefficients per (class, sample).
                let coef_of = |m: usize, i: usize| match params.multiclass {
                    Multiclass::OneVsRest => {
                        alpha[m * n + i] * if labels[i] == m { 1.0 } else { -1.0 }
                    }
                    Multiclass::CrammerSinger => alpha[i * mc + m],
                };
                // ‖w_m‖² = Σᵢ coefᵢ·f_m(xᵢ).
                let norm2: Vec<f64> = (0..mc)
                    .map(|m| (0..n).map(|i| coef_of(m, i) * d.f[m * n + i]).sum())
                    .collect();
                let alpha_sum = alpha_linear_term(&alpha, &labels, mc, params.multiclass);
                let f = &d.f;
                let (pr, du) = objectives(
                    params,
                    &labels,
                    mc,
                    &norm2,
                    |i, m| f[m * n + i],
                    alpha_sum,
                    c,
                );
                let sv: Vec<usize> = (0..n)
                    .filter(|&i| (0..mc).any(|m| coef_of(m, i) != 0.0))
                    .collect();
                let mut support = Vec::with_capacity(sv.len() * dim);
                for &i in &sv {
                    support.extend_from_slice(&z[i * dim..(i + 1) * dim]);
                }
                let mut coef = Vec::with_capacity(mc * sv.len());
                for m in 0..mc {
                    for &i in &sv {
                        coef.push(coef_of(m, i));
                    }
                }
                let model = SvmModel::Kernel {
                    gamma,
                    bias: b,
                    support,
                    coef,
                };
                (mk_policy(model), epochs, pr, du)
            }
        }
    };
    let mut correct = 0usize;
    for i in 0..n {
        if policy.predict(&x[i * dim..(i + 1) * dim]) == actions[i] {
            correct += 1;
        }
    }
    Ok(SvmFit {
        policy,
        train_accuracy: correct as f64 / n as f64,
        epochs,
        primal,
        dual: dual_obj,
    })
}

/// Run the solver of `params.multiclass` on explicit weights; returns
/// (epochs, the linear term of the dual).
fn run_solver(
    d: &mut LinearDual<'_>,
    labels: &[usize],
    mc: usize,
    params: &SvmParams,
    rng: &mut seed::Rng,
) -> (usize, f64) {
    let n = labels.len();
    let mut alpha = vec![0.0; mc * n];
    let epochs = match params.multiclass {
        Multiclass::OneVsRest => solve_ovr(d, labels, mc, params, rng, &mut alpha),
        Multiclass::CrammerSinger => solve_cs(d, labels, mc, params, rng, &mut alpha),
    };
    (
        epochs,
        alpha_linear_term(&alpha, labels, mc, params.multiclass),
    )
}

/// The linear term of the dual: `Σ α` (one-vs-rest) or `Σᵢ Σ_{m≠yᵢ} α[i,m]`
/// (Crammer–Singer, where it is `−Σ` of the non-positive off-class variables).
fn alpha_linear_term(alpha: &[f64], labels: &[usize], mc: usize, mode: Multiclass) -> f64 {
    match mode {
        Multiclass::OneVsRest => alpha.iter().sum(),
        Multiclass::CrammerSinger => {
            let mut s = 0.0;
            for (i, &y) in labels.iter().enumerate() {
                for m in 0..mc {
                    if m != y {
                        s += alpha[i * mc + m];
                    }
                }
            }
            s
        }
    }
}

/// Primal and dual objectives (dual written as a maximization, so that
/// `primal ≥ dual` with equality at the optimum).
fn objectives(
    params: &SvmParams,
    labels: &[usize],
    mc: usize,
    norm2: &[f64],
    score: impl Fn(usize, usize) -> f64,
    alpha_term: f64,
    c: f64,
) -> (f64, f64) {
    let n = labels.len();
    match params.multiclass {
        Multiclass::OneVsRest => {
            let mut primal = 0.0;
            for m in 0..mc {
                primal += 0.5 * norm2[m];
                for i in 0..n {
                    let y = if labels[i] == m { 1.0 } else { -1.0 };
                    primal += c * (1.0 - y * score(i, m)).max(0.0);
                }
            }
            let dual = alpha_term - 0.5 * norm2.iter().sum::<f64>();
            (primal, dual)
        }
        Multiclass::CrammerSinger => {
            let mut primal = 0.5 * norm2.iter().sum::<f64>();
            for i in 0..n {
                let y = labels[i];
                let sy = score(i, y);
                let mut xi: f64 = 0.0;
                for m in 0..mc {
                    if m != y {
                        xi = xi.max(1.0 + score(i, m) - sy);
                    }
                }
                primal += c * xi;
            }
            // Dual (min form) f = ½Σ‖w‖² + Σ e·α with e = 1 off the true class;
            // as a maximization: −f.
            let dual = -(0.5 * norm2.iter().sum::<f64>() + alpha_term);
            (primal, dual)
        }
    }
}

/// The supervised baseline as a [`PolicyLearner`]: fits the SVM to the
/// demonstrations' pairs and does no further learning; its learning curve
/// is the (constant) evaluation of the fitted policy at every evaluation
/// step of the budget.
#[derive(Clone, Debug, Default)]
pub struct SvmLearner {
    /// Parameters.
    pub params: SvmParams,
}

impl SvmLearner {
    /// A learner with the given parameters.
    pub fn new(params: SvmParams) -> Self {
        SvmLearner { params }
    }

    /// Gather `(observation, action)` pairs from demonstrations, checking
    /// dimensions and action ranges.
    pub fn pairs(
        demos: &[&dyn Demonstration],
        dim: usize,
        n_actions: usize,
    ) -> Result<(Vec<f64>, Vec<usize>)> {
        if demos.is_empty() {
            return Err(PolicyError::Invalid(
                "the SVM baseline needs demonstrations (--demos)".into(),
            ));
        }
        let mut x = Vec::new();
        let mut y = Vec::new();
        for (k, d) in demos.iter().enumerate() {
            let name = if d.source().is_empty() {
                format!("demonstration {k}")
            } else {
                d.source().to_string()
            };
            if d.dim() != dim {
                return Err(PolicyError::Input {
                    source_name: name,
                    message: format!("has {} columns but the environment observes {dim}", d.dim()),
                });
            }
            for t in 0..d.len() {
                let a = d.action(t).ok_or_else(|| PolicyError::Input {
                    source_name: name.clone(),
                    message: format!(
                        "step {t} has no action; the SVM baseline needs (state, action) pairs"
                    ),
                })?;
                if a >= n_actions {
                    return Err(PolicyError::Input {
                        source_name: name.clone(),
                        message: format!(
                            "step {t} has action {a}, but the environment has {n_actions} actions"
                        ),
                    });
                }
                x.extend_from_slice(d.state(t));
                y.push(a);
            }
        }
        if y.is_empty() {
            return Err(PolicyError::Invalid(
                "the demonstrations have no steps".into(),
            ));
        }
        Ok((x, y))
    }

    /// Fit and evaluate; returns the concrete fit and the curve.
    pub fn learn_svm(
        &self,
        env: &mut dyn Env,
        task: &PolicyTask<'_>,
    ) -> Result<(SvmFit, LearningCurve)> {
        self.params.validate()?;
        task.budget.validate()?;
        let (x, y) = SvmLearner::pairs(task.demos, env.obs_dim(), env.n_actions())?;
        let fit = fit_svm(&x, env.obs_dim(), &y, &self.params, task.seed)?;
        let mut pol = fit.policy.clone();
        let eval_seed = seed::derive_str(task.seed, "eval");
        let e = evaluate_episodes(env, &mut pol, task.budget.eval_episodes, eval_seed);
        let mut curve = LearningCurve::default();
        for step in eval_steps(task.budget.steps, task.budget.eval_every) {
            curve.points.push(CurvePoint {
                step,
                mean_return: e.mean_return,
                success_rate: e.success_rate,
                ended_early: e.ended_early,
            });
        }
        Ok((fit, curve))
    }
}

/// The evaluation steps of a budget: every multiple of `every` up to
/// `steps`, and `steps` itself.
pub fn eval_steps(steps: u64, every: u64) -> Vec<u64> {
    let mut v: Vec<u64> = (1..=steps / every.max(1)).map(|i| i * every).collect();
    if v.last() != Some(&steps) {
        v.push(steps);
    }
    v
}

impl PolicyLearner for SvmLearner {
    fn learn(&self, env: &mut dyn Env, task: &PolicyTask<'_>) -> swirl_core::Result<Trained> {
        let (fit, curve) = self.learn_svm(env, task)?;
        Ok(Trained {
            policy: Box::new(fit.policy),
            curve,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cached kernel matrix and rows recomputed on demand give the same
    /// fit, bit for bit, for both multi-class schemes.
    #[test]
    fn cached_and_recomputed_kernel_rows_give_the_same_fit() {
        let mut rng = seed::rng(5);
        let n = 300;
        let mut x = Vec::with_capacity(n * 3);
        let mut y = Vec::with_capacity(n);
        for i in 0..n {
            let c = i % 3;
            for k in 0..3 {
                let centre = if k == c { 1.5 } else { 0.0 };
                x.push(centre + rand::RngExt::random_range(&mut rng, -1.0..1.0));
            }
            y.push(c);
        }
        for multiclass in [Multiclass::OneVsRest, Multiclass::CrammerSinger] {
            let params = SvmParams {
                kernel: Kernel::Rbf { gamma: None },
                multiclass,
                ..Default::default()
            };
            let cached = fit_svm_cached(&x, 3, &y, &params, 9, usize::MAX).unwrap();
            let fresh = fit_svm_cached(&x, 3, &y, &params, 9, 0).unwrap();
            assert_eq!(cached.epochs, fresh.epochs, "{multiclass:?}");
            let (SvmModel::Kernel { coef: a, .. }, SvmModel::Kernel { coef: b, .. }) =
                (&cached.policy.model, &fresh.policy.model)
            else {
                panic!("a kernel fit");
            };
            let bits = |v: &[f64]| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b), "{multiclass:?}");
            assert!(a.iter().any(|&c| c != 0.0));
        }
    }
}

//! Variational Dirichlet-process Gaussian mixture (DP-GMM).
//!
//! The model is the truncated stick-breaking mixture of Blei & Jordan (2006):
//!
//! - concentration `α ~ Gamma(a, b)` (shape/rate), re-estimated each
//!   iteration as its own variational factor `q(α) = Gamma(a', b')`;
//! - sticks `v_k ~ Beta(1, α)` for `k < T`, `v_T = 1` (truncation `T`),
//!   weights `π_k = v_k Π_{j<k} (1 − v_j)`;
//! - per component a Normal-Wishart prior (the Normal-inverse-Wishart on the
//!   covariance): `Λ_k ~ W(W₀, ν₀)`, `μ_k | Λ_k ~ N(m₀, (β₀ Λ_k)⁻¹)`, with
//!   `m₀` the data mean and `W₀⁻¹ = s · Cov(data)` (scikit-learn's
//!   convention), or, for [`CovarianceType::Spherical`],
//!   `Λ_k = λ_k I`, `λ_k ~ Gamma(ν₀ d/2, s σ̄² d/2)`.
//!
//! Coordinate ascent updates `q(z)`, then `q(v)`, `q(μ, Λ)` and `q(α)`; the
//! evidence lower bound (ELBO) is computed in full (all constants included)
//! after every sweep, so it is the exact quantity the updates increase and
//! the tests assert that it never decreases. Convergence: the ELBO gain per
//! data point falls below `tol`.
//!
//! Initialization is deterministic given the seed: k-means++ seeding with
//! `min(T, n)` centres, a few Lloyd iterations, hard responsibilities.
//!
//! Everything runs sequentially in a fixed order (no thread-dependent
//! reductions), so results do not depend on the number of threads.
//! Speed comes from dropping dead components (soft count below
//! `dead_mass · n`) from the E-step for good, from leaving
//! responsibilities below 1e-10 out of the sufficient statistics, and from
//! how one sweep is computed: the E-step evaluates the live components four
//! points at a time (each SIMD lane doing exactly the one-point arithmetic),
//! with loops unrolled per dimension up to 16, one exponential per point and
//! component, and the sufficient statistics accumulated in the same pass;
//! components without data share one factor and one set of ELBO terms.
use rand::RngExt;
use rayon::prelude::*;

use serde::{Deserialize, Serialize};
use swirl_core::linalg::Cholesky;
use swirl_core::stats::{digamma, exp_nonpositive, ln_at_least_one, ln_gamma};

use crate::error::{Result, SegmentError};

const LN_2PI: f64 = 1.837_877_066_409_345_5;
const CHUNK: usize = 512;
const RESP_FLOOR: f64 = 1e-10;
/// Points evaluated together in the E-step (one SIMD lane each).
const LANES: usize = 4;

/// Shape of the component covariances.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CovarianceType {
    /// A full covariance per component (Normal-Wishart prior).
    #[default]
    Full,
    /// `σ_k² I` per component (Normal-Gamma prior).
    Spherical,
}

/// Parameters of the DP-GMM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DpGmmParams {
    /// Truncation level `T` (maximum number of components).
    pub truncation: usize,
    /// Initial (or, when not re-estimated, fixed) concentration `α`.
    pub concentration: f64,
    /// Re-estimate `α` each iteration under its Gamma hyperprior.
    pub estimate_concentration: bool,
    /// Shape `a` of the Gamma hyperprior on `α`.
    pub concentration_shape: f64,
    /// Rate `b` of the Gamma hyperprior on `α`.
    pub concentration_rate: f64,
    /// Prior degrees of freedom `ν₀`; `None` means `d + 2`.
    pub dof: Option<f64>,
    /// Prior mean precision `β₀`.
    pub mean_precision: f64,
    /// Scale `s` of the covariance prior, `W₀⁻¹ = s · Cov(data)`.
    pub covariance_prior_scale: f64,
    /// An absolute prior variance `v` instead: `W₀⁻¹ = ν₀ v I`, so the prior
    /// expected precision is `I / v` (spherical: `E[λ] = 1/v`). Use it when the data's own spread is no guide to a
    /// cluster's size (a few points of one cluster).
    pub prior_variance: Option<f64>,
    /// Full or spherical covariances.
    pub covariance: CovarianceType,
    /// Relative ridge added to the empirical covariance used by the prior.
    pub reg_covar: f64,
    /// Convergence threshold on the ELBO gain per data point.
    pub tol: f64,
    /// Maximum number of variational sweeps.
    pub max_iter: usize,
    /// Lloyd iterations of the k-means initialization.
    pub kmeans_iter: usize,
    /// Initialize by leader clustering at this radius instead of k-means++
    /// with `T` centres: points visited in a seeded order join the nearest
    /// leader within the radius or become leaders. Suits a few points whose
    /// cluster scale is known (transition states); k-means++ with `T`
    /// centres would start every point in its own component.
    pub leader_radius: Option<f64>,
    /// Components whose soft count falls below this share of the points
    /// leave the E-step for good (their responsibilities are then exactly 0).
    pub dead_mass: f64,
    /// Seed of the initialization.
    pub seed: u64,
}

impl Default for DpGmmParams {
    fn default() -> Self {
        DpGmmParams {
            truncation: 20,
            concentration: 1.0,
            estimate_concentration: true,
            concentration_shape: 1.0,
            concentration_rate: 1.0,
            dof: None,
            mean_precision: 1.0,
            covariance_prior_scale: 1.0,
            prior_variance: None,
            covariance: CovarianceType::Full,
            reg_covar: 1e-6,
            tol: 1e-5,
            max_iter: 300,
            kmeans_iter: 10,
            leader_radius: None,
            dead_mass: 1e-9,
            seed: 0,
        }
    }
}

impl DpGmmParams {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        let pos = SegmentError::require_positive;
        if self.truncation == 0 {
            return Err(SegmentError::param("truncation", "must be at least 1"));
        }
        pos("concentration", self.concentration)?;
        pos("concentration_shape", self.concentration_shape)?;
        pos("concentration_rate", self.concentration_rate)?;
        pos("mean_precision", self.mean_precision)?;
        pos("covariance_prior_scale", self.covariance_prior_scale)?;
        pos("tol", self.tol)?;
        if let Some(v) = self.prior_variance {
            pos("prior_variance", v)?;
        }
        if !(self.reg_covar >= 0.0 && self.reg_covar.is_finite()) {
            return Err(SegmentError::param("reg_covar", "must be >= 0 and finite"));
        }
        if let Some(nu) = self.dof
            && !nu.is_finite()
        {
            return Err(SegmentError::param("dof", "must be finite"));
        }
        if self.max_iter == 0 {
            return Err(SegmentError::param("max_iter", "must be at least 1"));
        }
        if !(self.dead_mass >= 0.0 && self.dead_mass < 1.0) {
            return Err(SegmentError::param("dead_mass", "must be in [0, 1)"));
        }
        Ok(())
    }
}

/// A validated DP-GMM, ready to fit data.
#[derive(Clone, Debug)]
pub struct DpGmm {
    params: DpGmmParams,
}

/// The result of a DP-GMM fit.
#[derive(Clone, Debug, Serialize)]
pub struct DpGmmFit {
    /// Data dimension `d`.
    pub dim: usize,
    /// Number of components `K = min(T, n)` actually used.
    pub components: usize,
    /// Most responsible component of every point.
    pub labels: Vec<usize>,
    /// Responsibilities, row-major `n × K`.
    pub responsibilities: Vec<f64>,
    /// Expected mixture weights `E[π_k]`.
    pub weights: Vec<f64>,
    /// Posterior means `m_k`, row-major `K × d`.
    pub means: Vec<f64>,
    /// Expected covariances `(ν_k W_k)⁻¹`, `K` row-major `d × d` blocks.
    pub covariances: Vec<f64>,
    /// Soft counts `N_k`.
    pub counts: Vec<f64>,
    /// The ELBO after every sweep (the first entry after the initialization).
    pub elbo: Vec<f64>,
    /// Whether the ELBO gain fell below `tol` before `max_iter`.
    pub converged: bool,
    /// Final `E[α]`.
    pub concentration: f64,
    /// Number of distinct labels (components that are the most responsible for some point).
    pub effective_components: usize,
}

impl DpGmmFit {
    /// Labels restricted to the largest components that together hold at
    /// least `mass` of the weight: every point goes to the most responsible
    /// of them.
    pub fn labels_within_mass(&self, mass: f64) -> Vec<usize> {
        let k = self.components;
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| self.counts[b].total_cmp(&self.counts[a]).then(a.cmp(&b)));
        let total: f64 = self.counts.iter().sum();
        let mut keep = vec![false; k];
        let mut acc = 0.0;
        for &c in &order {
            keep[c] = true;
            acc += self.counts[c];
            if acc >= mass * total {
                break;
            }
        }
        self.responsibilities
            .chunks_exact(k)
            .map(|r| {
                (0..k)
                    .filter(|&c| keep[c])
                    .max_by(|&a, &b| r[a].total_cmp(&r[b]).then(b.cmp(&a)))
                    .unwrap_or(0)
            })
            .collect()
    }
}

/// The inputs of one E-step (see [`DpGmm::e_step`]).
struct EStep<'a> {
    data: &'a [f64],
    blocks: &'a [f64],
    k: usize,
    full: bool,
    comps: &'a [Comp],
    consts: &'a [f64],
    live: &'a [usize],
}

impl EStep<'_> {
    /// Responsibilities and statistics of the points of chunk `ci` (points
    /// `ci·CHUNK ..`, `resp` holding their rows), summed from zero: the
    /// chunks are independent, so they may run on any thread and their sums
    /// are added in chunk order. Always inlined, so a constant `d` unrolls
    /// the loops.
    #[inline(always)]
    fn chunk(&self, d: usize, ci: usize, resp: &mut [f64]) -> Stats {
        let (k, full, live) = (self.k, self.full, self.live);
        let n = self.data.len() / d;
        let i_start = ci * CHUNK;
        let i_end = (i_start + CHUNK).min(n);
        let nl = live.len();
        // Scratch on the stack up to 16 dimensions (a heap `Vec` here made
        // both Phase I benchmarks measurably slower), on the heap above.
        let mut diff = [[0.0; LANES]; MAX_FIXED_DIM];
        let diff = &mut diff[..d.min(MAX_FIXED_DIM)];
        let mut big = Vec::new();
        let diff: &mut [[f64; LANES]] = if d <= MAX_FIXED_DIM {
            diff
        } else {
            big.resize(d, [0.0; LANES]);
            &mut big
        };
        // logp[li * LANES + lane]: log-density of live component li.
        let mut logp = vec![0.0; nl * LANES];
        let mut expo = vec![0.0; nl * LANES];
        let mut part = Stats::zeros(k, d, full);
        let mut part_rlnr = -0.0;
        let blocks = &self.blocks[i_start * d..i_end.div_ceil(LANES) * LANES * d];
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let i0 = i_start + b * LANES;
            for (li, &c) in live.iter().enumerate() {
                let cp = &self.comps[c];
                for (j, dj) in diff.iter_mut().enumerate() {
                    let mj = cp.mean[j];
                    for (l, v) in dj.iter_mut().enumerate() {
                        *v = xb[j * LANES + l] - mj;
                    }
                }
                let q = if full {
                    let q = tri_norm_sq_lanes(&cp.linv, diff, d);
                    q.map(|v| cp.nu * v)
                } else {
                    let mut s = [-0.0; LANES];
                    for dj in diff.iter() {
                        for l in 0..LANES {
                            s[l] += dj[l] * dj[l];
                        }
                    }
                    s.map(|v| cp.aux * v)
                };
                for l in 0..LANES {
                    logp[li * LANES + l] = self.consts[c] - 0.5 * q[l];
                }
            }
            // One exponential per pair, all lanes at once: r = e / Σ e with
            // e = exp(ln p − max), and ln r = ln p − lse from the log domain.
            let mut max = [f64::NEG_INFINITY; LANES];
            for lp in logp.chunks_exact(LANES) {
                for l in 0..LANES {
                    max[l] = max[l].max(lp[l]);
                }
            }
            let mut sum = [-0.0; LANES];
            for (lp, ex) in logp.chunks_exact(LANES).zip(expo.chunks_exact_mut(LANES)) {
                for l in 0..LANES {
                    let e = exp_or_zero(lp[l] - max[l]);
                    ex[l] = e;
                    sum[l] += e;
                }
            }
            // Σ e ≥ 1 (the maximum's own term is 1).
            let lse: [f64; LANES] = std::array::from_fn(|l| max[l] + ln_at_least_one(sum[l]));
            for l in 0..LANES.min(i_end - i0) {
                let i = i0 + l;
                let xi = &self.data[i * d..(i + 1) * d];
                let ri = &mut resp[(i - i_start) * k..(i - i_start + 1) * k];
                ri.iter_mut().for_each(|v| *v = 0.0);
                for (li, &c) in live.iter().enumerate() {
                    let v = expo[li * LANES + l] / sum[l];
                    ri[c] = v;
                    if v > 0.0 {
                        part_rlnr += v * (logp[li * LANES + l] - lse[l]);
                    }
                    part.add_point(xi, c, v, d, full);
                }
            }
        }
        part.rlnr = part_rlnr;
        part
    }
}

/// The largest dimension whose scratch lives on the stack.
const MAX_FIXED_DIM: usize = 16;

/// From this many points on, the E-step's chunks run in parallel (below it,
/// the hand-off to other threads costs more than it saves). The result is
/// the same bits either way and for any number of threads.
const PARALLEL_MIN_POINTS: usize = 4096;

/// Chunk `ci` of an E-step, run by [`pulp::Arch::dispatch`] so the lane
/// loops are compiled for the widest instruction set the CPU has. Every
/// variant does the same floating-point operations in the same order (Rust
/// never fuses a multiply and an add), so the results are the same bits on
/// every machine.
struct EChunk<'a, 'b> {
    e: &'a EStep<'b>,
    d: usize,
    ci: usize,
    resp: &'a mut [f64],
}

impl pulp::WithSimd for EChunk<'_, '_> {
    type Output = Stats;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Stats {
        let EChunk { e, d, ci, resp } = self;
        macro_rules! fixed {
            ($($v:literal)*) => {
                match d {
                    $($v => e.chunk($v, ci, resp),)*
                    _ => e.chunk(d, ci, resp),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }
}

/// The variational factor of a component without data (all statistics
/// exactly 0) and its four ELBO terms: the same for every such component and
/// every sweep, so computed once per fit. Dropped components stay in this
/// state, so most of the M-step and ELBO work for them is skipped.
#[derive(Default)]
struct EmptyCache {
    comp: Option<Comp>,
    terms: Option<[f64; 4]>,
}

/// Per-component variational state.
#[derive(Clone)]
struct Comp {
    beta: f64,
    nu: f64,
    mean: Vec<f64>,
    /// Full: `Ψ_k = W_k⁻¹`; spherical: `[b_k]` (rate of the precision's Gamma).
    psi: Vec<f64>,
    /// Full: inverse of the Cholesky factor of `Ψ_k` (lower, row-major);
    /// spherical: unused.
    linv: Vec<f64>,
    /// `E[ln |Λ_k|]`.
    ln_det_prec: f64,
    /// Full: `ln |W_k|`; spherical: `E[λ_k]`.
    aux: f64,
}

struct Stats {
    n: Vec<f64>,
    /// Σ r x, `K × d`.
    sx: Vec<f64>,
    /// Σ r x xᵀ, `K × d × d` (full) or Σ r |x|², `K` (spherical).
    sxx: Vec<f64>,
    /// Σ r ln r.
    rlnr: f64,
}

impl Stats {
    fn zeros(k: usize, d: usize, full: bool) -> Stats {
        Stats {
            n: vec![0.0; k],
            sx: vec![0.0; k * d],
            sxx: vec![0.0; if full { k * d * d } else { k }],
            rlnr: 0.0,
        }
    }

    /// Add point `x` with responsibility `w` to component `c`. Negligible
    /// responsibilities (below `RESP_FLOOR`) are left out: a relative change
    /// of the bound far below the convergence threshold, and most of the cost.
    #[inline(always)]
    fn add_point(&mut self, x: &[f64], c: usize, w: f64, d: usize, full: bool) {
        if w < RESP_FLOOR {
            return;
        }
        assert!(x.len() >= d);
        self.n[c] += w;
        let sx = &mut self.sx[c * d..(c + 1) * d];
        for j in 0..d {
            sx[j] += w * x[j];
        }
        if full {
            // The lower triangle (mirrored in `finish`).
            let sxx = &mut self.sxx[c * d * d..(c + 1) * d * d];
            for a in 0..d {
                let wa = w * x[a];
                let row = &mut sxx[a * d..a * d + a + 1];
                for (r, &xb) in row.iter_mut().zip(&x[..=a]) {
                    *r += wa * xb;
                }
            }
        } else {
            self.sxx[c] += w * x.iter().map(|v| v * v).sum::<f64>();
        }
    }

    /// Whether component `c` holds exactly nothing.
    fn is_empty(&self, c: usize, d: usize, full: bool) -> bool {
        let sxx = if full {
            &self.sxx[c * d * d..(c + 1) * d * d]
        } else {
            &self.sxx[c..c + 1]
        };
        self.n[c] == 0.0
            && self.sx[c * d..(c + 1) * d].iter().all(|&v| v == 0.0)
            && sxx.iter().all(|&v| v == 0.0)
    }

    fn add(&mut self, o: &Stats) {
        self.n.iter_mut().zip(&o.n).for_each(|(a, b)| *a += b);
        self.sx.iter_mut().zip(&o.sx).for_each(|(a, b)| *a += b);
        self.sxx.iter_mut().zip(&o.sxx).for_each(|(a, b)| *a += b);
    }

    /// Mirror the lower triangles of the scatter matrices.
    fn finish(&mut self, k: usize, d: usize, full: bool) {
        if full {
            for c in 0..k {
                let m = &mut self.sxx[c * d * d..(c + 1) * d * d];
                for a in 0..d {
                    for b in 0..a {
                        m[b * d + a] = m[a * d + b];
                    }
                }
            }
        }
    }
}

impl DpGmm {
    /// Validate the parameters.
    pub fn new(params: DpGmmParams) -> Result<DpGmm> {
        params.validate()?;
        Ok(DpGmm { params })
    }

    /// The parameters.
    pub fn params(&self) -> &DpGmmParams {
        &self.params
    }

    /// Fit `n` row-major points of dimension `dim`.
    pub fn fit(&self, data: &[f64], dim: usize) -> Result<DpGmmFit> {
        self.fit_with(data, dim, PARALLEL_MIN_POINTS)
    }

    /// [`DpGmm::fit`], with the E-step's chunks run in parallel from
    /// `parallel_min` points on.
    fn fit_with(&self, data: &[f64], dim: usize, parallel_min: usize) -> Result<DpGmmFit> {
        let p = &self.params;
        if dim == 0 {
            return Err(SegmentError::input("", "DP-GMM data has dimension 0"));
        }
        if !data.len().is_multiple_of(dim) || data.is_empty() {
            return Err(SegmentError::input(
                "",
                format!("DP-GMM data of {} values is not n × {dim}", data.len()),
            ));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(SegmentError::Numeric("DP-GMM data is not finite".into()));
        }
        let n = data.len() / dim;
        let d = dim;
        let k = p.truncation.min(n);
        let df = d as f64;
        let nu0 = p.dof.unwrap_or(df + 2.0);
        let nu_min = match p.covariance {
            CovarianceType::Full => df - 1.0,
            CovarianceType::Spherical => 0.0,
        };
        if nu0 <= nu_min {
            return Err(SegmentError::param(
                "dof",
                format!("must exceed {nu_min} for dimension {d}, got {nu0}"),
            ));
        }
        // Prior.
        let m0 = swirl_core::stats::mean(data, d);
        let mut cov = swirl_core::stats::covariance(data, d);
        let tr = (0..d).map(|i| cov[i * d + i]).sum::<f64>() / df;
        let floor = p.reg_covar * tr.max(1e-300) + 1e-300;
        for i in 0..d {
            cov[i * d + i] += floor.max(p.reg_covar);
        }
        let prior = Prior::new(p, &cov, d, nu0, m0)?;

        // Initialization: k-means++ and Lloyd, hard responsibilities.
        let labels0 = match p.leader_radius {
            Some(r) => leader(data, d, k, r, p.seed),
            None => kmeans(data, d, k, p.kmeans_iter, p.seed),
        };
        let mut resp = vec![0.0; n * k];
        for (i, &l) in labels0.iter().enumerate() {
            resp[i * k + l] = 1.0;
        }
        let mut stats = self.stats(data, d, k, &resp, 0.0);
        let mut empty = EmptyCache::default();
        let mut alpha = AlphaState {
            a: p.concentration_shape,
            b: p.concentration_rate,
            mean: p.concentration,
        };
        let mut sticks = vec![(1.0, 1.0); k.saturating_sub(1)];
        let mut comps: Vec<Comp> = Vec::with_capacity(k);
        self.m_step(
            &prior,
            &stats,
            d,
            k,
            &mut sticks,
            &mut comps,
            &mut alpha,
            &mut empty,
        )?;
        let mut elbo = vec![self.elbo(&prior, &stats, d, k, &sticks, &comps, &alpha, &mut empty)];
        let mut converged = false;
        let mut active = vec![true; k];
        let blocks = lane_blocks(data, d);
        for _ in 0..p.max_iter {
            // Components holding (numerically) nothing leave the E-step for good.
            for c in 0..k {
                if stats.n[c] < p.dead_mass * n as f64 {
                    active[c] = false;
                }
            }
            let eln_pi = expected_ln_pi(&sticks, k);
            stats = self.e_step(
                data,
                &blocks,
                d,
                k,
                &comps,
                &eln_pi,
                &active,
                &mut resp,
                n >= parallel_min,
            );
            self.m_step(
                &prior,
                &stats,
                d,
                k,
                &mut sticks,
                &mut comps,
                &mut alpha,
                &mut empty,
            )?;
            let l = self.elbo(&prior, &stats, d, k, &sticks, &comps, &alpha, &mut empty);
            if !l.is_finite() {
                return Err(SegmentError::Numeric(
                    "DP-GMM lower bound is not finite".into(),
                ));
            }
            let prev = *elbo.last().unwrap();
            elbo.push(l);
            if (l - prev).abs() < p.tol * n as f64 {
                converged = true;
                break;
            }
        }
        let labels: Vec<usize> = resp.chunks_exact(k).map(argmax).collect();
        let mut used = vec![false; k];
        labels.iter().for_each(|&l| used[l] = true);
        let eln_pi = expected_ln_pi(&sticks, k);
        let _ = eln_pi;
        let weights = expected_pi(&sticks, k);
        let mut means = Vec::with_capacity(k * d);
        let mut covariances = Vec::with_capacity(k * d * d);
        for c in &comps {
            means.extend_from_slice(&c.mean);
            match p.covariance {
                CovarianceType::Full => {
                    covariances.extend(c.psi.iter().map(|v| v / c.nu));
                }
                CovarianceType::Spherical => {
                    let var = 1.0 / c.aux;
                    for i in 0..d {
                        for j in 0..d {
                            covariances.push(if i == j { var } else { 0.0 });
                        }
                    }
                }
            }
        }
        Ok(DpGmmFit {
            dim: d,
            components: k,
            labels,
            responsibilities: resp,
            weights,
            means,
            covariances,
            counts: stats.n.clone(),
            elbo,
            converged,
            concentration: alpha.mean,
            effective_components: used.iter().filter(|&&u| u).count(),
        })
    }

    fn stats(&self, data: &[f64], d: usize, k: usize, resp: &[f64], rlnr: f64) -> Stats {
        let full = self.params.covariance == CovarianceType::Full;
        let mut tot = Stats::zeros(k, d, full);
        for (x, r) in data.chunks(CHUNK * d).zip(resp.chunks(CHUNK * k)) {
            let mut s = Stats::zeros(k, d, full);
            for (xi, ri) in x.chunks_exact(d).zip(r.chunks_exact(k)) {
                for c in 0..k {
                    s.add_point(xi, c, ri[c], d, full);
                }
            }
            tot.add(&s);
        }
        tot.rlnr = rlnr;
        tot.finish(k, d, full);
        tot
    }

    #[allow(clippy::too_many_arguments)]
    fn m_step(
        &self,
        prior: &Prior,
        st: &Stats,
        d: usize,
        k: usize,
        sticks: &mut [(f64, f64)],
        comps: &mut Vec<Comp>,
        alpha: &mut AlphaState,
        empty: &mut EmptyCache,
    ) -> Result<()> {
        let p = &self.params;
        // Sticks.
        let mut tail: f64 = st.n.iter().sum();
        for (c, s) in sticks.iter_mut().enumerate() {
            tail -= st.n[c];
            *s = (1.0 + st.n[c], alpha.mean + tail.max(0.0));
        }
        // Components.
        comps.clear();
        let df = d as f64;
        let full = p.covariance == CovarianceType::Full;
        for c in 0..k {
            let is_empty = st.is_empty(c, d, full);
            if is_empty && let Some(e) = &empty.comp {
                comps.push(e.clone());
                continue;
            }
            let nk = st.n[c];
            let beta = prior.beta0 + nk;
            let nu = prior.nu0 + nk;
            let sx = &st.sx[c * d..(c + 1) * d];
            let mean: Vec<f64> = (0..d)
                .map(|j| (prior.beta0 * prior.m0[j] + sx[j]) / beta)
                .collect();
            // Σ r (x − m0)(x − m0)ᵀ − β_k (m − m0)(m − m0)ᵀ + β0 ... : use the
            // identity Ψ_k = Ψ0 + Σ r x xᵀ + β0 m0 m0ᵀ − β_k m_k m_kᵀ.
            match p.covariance {
                CovarianceType::Full => {
                    let sxx = &st.sxx[c * d * d..(c + 1) * d * d];
                    let mut psi = prior.psi0.clone();
                    for a in 0..d {
                        for b in 0..d {
                            psi[a * d + b] += sxx[a * d + b]
                                + prior.beta0 * prior.m0[a] * prior.m0[b]
                                - beta * mean[a] * mean[b];
                        }
                    }
                    for a in 0..d {
                        for b in 0..a {
                            let v = 0.5 * (psi[a * d + b] + psi[b * d + a]);
                            psi[a * d + b] = v;
                            psi[b * d + a] = v;
                        }
                    }
                    let chol = match Cholesky::new(&psi, d) {
                        Ok(ch) => ch,
                        Err(_) => {
                            // Round-off in the identity above: rebuild from the
                            // prior plus a tiny ridge.
                            Cholesky::with_ridge(&psi, d, prior.ridge).map_err(|e| {
                                SegmentError::Numeric(format!("DP-GMM scale matrix: {e}"))
                            })?
                        }
                    };
                    let ln_det_psi = chol.log_det();
                    let linv = lower_inverse(chol.factor(), d);
                    let mut eld = df * std::f64::consts::LN_2 - ln_det_psi;
                    for i in 0..d {
                        eld += digamma(0.5 * (nu - i as f64));
                    }
                    comps.push(Comp {
                        beta,
                        nu,
                        mean,
                        psi,
                        linv,
                        ln_det_prec: eld,
                        aux: -ln_det_psi,
                    });
                }
                CovarianceType::Spherical => {
                    let sq: f64 = st.sxx[c];
                    let m0sq: f64 = prior.m0.iter().map(|v| v * v).sum();
                    let msq: f64 = mean.iter().map(|v| v * v).sum();
                    let scatter = (sq + prior.beta0 * m0sq - beta * msq).max(0.0);
                    let a_k = prior.a0 + 0.5 * nk * df;
                    let b_k = prior.b0 + 0.5 * scatter;
                    let eln = digamma(a_k) - b_k.ln();
                    comps.push(Comp {
                        beta,
                        nu,
                        mean,
                        psi: vec![b_k],
                        linv: vec![],
                        ln_det_prec: df * eln,
                        aux: a_k / b_k,
                    });
                }
            }
        }
        // Concentration.
        if p.estimate_concentration && k > 1 {
            let s: f64 = sticks
                .iter()
                .map(|&(g1, g2)| digamma(g2) - digamma(g1 + g2))
                .sum();
            alpha.a = p.concentration_shape + (k - 1) as f64;
            alpha.b = p.concentration_rate - s;
            alpha.mean = alpha.a / alpha.b;
        }
        Ok(())
    }

    /// Responsibilities of every point and their sufficient statistics
    /// (with `Σ r ln r`), in one pass.
    ///
    /// `blocks` holds the points transposed in blocks of [`LANES`] (see
    /// [`lane_blocks`]): the quadratic forms of one component are computed
    /// for `LANES` points at once, each lane with exactly the operations of
    /// the one-point form, so the compiler's SIMD code gives the same bits.
    /// Inactive components get exactly 0 and take no part in the
    /// log-sum-exp. One exponential per live pair: `r = e / Σ e` with
    /// `e = exp(ln p − max)`, and `ln r = ln p − lse` is taken from the log
    /// domain (no logarithm per pair). The statistics are accumulated point
    /// by point in the order [`DpGmm::stats`] uses (within chunks of `CHUNK`
    /// points, then over the chunks), so they are the same bits as a separate
    /// pass over `resp`. The body is instantiated for every dimension up to
    /// 16, where the compiler unrolls the small loops. With `parallel` the
    /// chunks run on the rayon pool; each chunk's sums start from zero and
    /// are added in chunk order, so the result is the same bits for any
    /// number of threads and with or without `parallel`.
    #[allow(clippy::too_many_arguments)]
    fn e_step(
        &self,
        data: &[f64],
        blocks: &[f64],
        d: usize,
        k: usize,
        comps: &[Comp],
        eln_pi: &[f64],
        active: &[bool],
        resp: &mut [f64],
        parallel: bool,
    ) -> Stats {
        let full = self.params.covariance == CovarianceType::Full;
        let df = d as f64;
        let live: Vec<usize> = (0..k).filter(|&c| active[c]).collect();
        let consts: Vec<f64> = comps
            .iter()
            .enumerate()
            .map(|(c, cp)| {
                eln_pi[c] + 0.5 * cp.ln_det_prec - 0.5 * df * LN_2PI - 0.5 * df / cp.beta
            })
            .collect();
        let e = EStep {
            data,
            blocks,
            k,
            full,
            comps,
            consts: &consts,
            live: &live,
        };
        let arch = pulp::Arch::new();
        let run = |(ci, r): (usize, &mut [f64])| {
            arch.dispatch(EChunk {
                e: &e,
                d,
                ci,
                resp: r,
            })
        };
        let parts: Vec<Stats> = if parallel {
            resp.par_chunks_mut(CHUNK * k)
                .enumerate()
                .map(run)
                .collect()
        } else {
            resp.chunks_mut(CHUNK * k).enumerate().map(run).collect()
        };
        // Summed in chunk order from zero: the same bits for any schedule.
        let mut tot = Stats::zeros(k, d, full);
        let mut rlnr = -0.0;
        for part in &parts {
            rlnr += part.rlnr;
            tot.add(part);
        }
        tot.rlnr = rlnr;
        tot.finish(k, d, full);
        tot
    }

    #[allow(clippy::too_many_arguments)]
    fn elbo(
        &self,
        prior: &Prior,
        st: &Stats,
        d: usize,
        k: usize,
        sticks: &[(f64, f64)],
        comps: &[Comp],
        alpha: &AlphaState,
        empty: &mut EmptyCache,
    ) -> f64 {
        let p = &self.params;
        let eln_pi = expected_ln_pi(sticks, k);
        let mut l = 0.0;
        // E[ln p(z|v)] − E[ln q(z)].
        for c in 0..k {
            l += st.n[c] * eln_pi[c];
        }
        l -= st.rlnr;
        // Sticks: E[ln p(v|α)] − E[ln q(v)].
        let (eln_alpha, e_alpha) = if p.estimate_concentration && k > 1 {
            (digamma(alpha.a) - alpha.b.ln(), alpha.mean)
        } else {
            (alpha.mean.ln(), alpha.mean)
        };
        for &(g1, g2) in sticks {
            let dg = digamma(g1 + g2);
            let elv = digamma(g1) - dg;
            let el1v = digamma(g2) - dg;
            l += eln_alpha + (e_alpha - 1.0) * el1v;
            l -= ln_gamma(g1 + g2) - ln_gamma(g1) - ln_gamma(g2)
                + (g1 - 1.0) * elv
                + (g2 - 1.0) * el1v;
        }
        // α: E[ln p(α)] − E[ln q(α)].
        if p.estimate_concentration && k > 1 {
            let (a0, b0) = (p.concentration_shape, p.concentration_rate);
            l += a0 * b0.ln() - ln_gamma(a0) + (a0 - 1.0) * eln_alpha - b0 * e_alpha;
            l -= alpha.a * alpha.b.ln() - ln_gamma(alpha.a) + (alpha.a - 1.0) * eln_alpha
                - alpha.b * e_alpha;
        }
        // Components.
        let full = p.covariance == CovarianceType::Full;
        for (c, cp) in comps.iter().enumerate() {
            let is_empty = st.is_empty(c, d, full);
            let cached = if is_empty { empty.terms } else { None };
            let t = if let Some(t) = cached {
                t
            } else {
                let t = self.elbo_terms(prior, st, d, c, cp);
                if is_empty {
                    empty.terms = Some(t);
                }
                t
            };
            l += t[0];
            l += t[1];
            l += t[2];
            l -= t[3];
        }
        l
    }

    /// The four ELBO terms of component `c`: `E[ln p(x|z, μ, Λ)]`,
    /// `E[ln p(μ|Λ)]`, `E[ln p(Λ)]` and `E[ln q(μ, Λ)]` (added, added, added,
    /// subtracted in this order).
    fn elbo_terms(&self, prior: &Prior, st: &Stats, d: usize, c: usize, cp: &Comp) -> [f64; 4] {
        let p = &self.params;
        let df = d as f64;
        {
            let nk = st.n[c];
            let sx = &st.sx[c * d..(c + 1) * d];
            match p.covariance {
                CovarianceType::Full => {
                    // Σ r (x − m)(x − m)ᵀ = Sxx − sx mᵀ − m sxᵀ + N m mᵀ.
                    let sxx = &st.sxx[c * d * d..(c + 1) * d * d];
                    let mut scat = vec![0.0; d * d];
                    for a in 0..d {
                        for b in 0..d {
                            scat[a * d + b] =
                                sxx[a * d + b] - sx[a] * cp.mean[b] - cp.mean[a] * sx[b]
                                    + nk * cp.mean[a] * cp.mean[b];
                        }
                    }
                    let w = linv_gram(&cp.linv, d); // W_k = Ψ_k⁻¹
                    let tr_scat = trace_prod(&w, &scat, d);
                    let dm: Vec<f64> = (0..d).map(|j| cp.mean[j] - prior.m0[j]).collect();
                    let q0 = swirl_core::linalg::quad_form(&w, &dm);
                    let tr0 = trace_prod(&w, &prior.psi0, d);
                    // Likelihood.
                    let t0 = 0.5
                        * (nk * (cp.ln_det_prec - df / cp.beta - df * LN_2PI) - cp.nu * tr_scat);
                    // Prior on (μ, Λ).
                    let t1 = 0.5
                        * (df * (prior.beta0 / (2.0 * std::f64::consts::PI)).ln() + cp.ln_det_prec
                            - df * prior.beta0 / cp.beta
                            - prior.beta0 * cp.nu * q0);
                    let t2 = prior.ln_b0 + 0.5 * (prior.nu0 - df - 1.0) * cp.ln_det_prec
                        - 0.5 * cp.nu * tr0;
                    // − E[ln q(μ, Λ)].
                    let ln_b = wishart_ln_b(cp.aux, cp.nu, d);
                    let entropy =
                        -ln_b - 0.5 * (cp.nu - df - 1.0) * cp.ln_det_prec + 0.5 * cp.nu * df;
                    let t3 = 0.5 * cp.ln_det_prec
                        + 0.5 * df * (cp.beta / (2.0 * std::f64::consts::PI)).ln()
                        - 0.5 * df
                        - entropy;
                    [t0, t1, t2, t3]
                }
                CovarianceType::Spherical => {
                    let e_lam = cp.aux;
                    let eln_lam = cp.ln_det_prec / df;
                    let sxx = st.sxx[c];
                    let msq: f64 = cp.mean.iter().map(|v| v * v).sum();
                    let sxm: f64 = sx.iter().zip(&cp.mean).map(|(a, b)| a * b).sum();
                    let scat = sxx - 2.0 * sxm + nk * msq;
                    let dm2: f64 = (0..d).map(|j| (cp.mean[j] - prior.m0[j]).powi(2)).sum();
                    let t0 =
                        0.5 * (nk * (df * eln_lam - df / cp.beta - df * LN_2PI) - e_lam * scat);
                    let t1 = 0.5
                        * (df * (prior.beta0 / (2.0 * std::f64::consts::PI)).ln() + df * eln_lam
                            - df * prior.beta0 / cp.beta
                            - prior.beta0 * e_lam * dm2);
                    let t2 = prior.a0 * prior.b0.ln() - ln_gamma(prior.a0)
                        + (prior.a0 - 1.0) * eln_lam
                        - prior.b0 * e_lam;
                    let (ak, bk) = (e_lam * cp.psi[0], cp.psi[0]);
                    let t3 = 0.5 * df * eln_lam
                        + 0.5 * df * (cp.beta / (2.0 * std::f64::consts::PI)).ln()
                        - 0.5 * df
                        + ak * bk.ln()
                        - ln_gamma(ak)
                        + (ak - 1.0) * eln_lam
                        - bk * e_lam;
                    [t0, t1, t2, t3]
                }
            }
        }
    }
}
struct AlphaState {
    a: f64,
    b: f64,
    mean: f64,
}

struct Prior {
    m0: Vec<f64>,
    beta0: f64,
    nu0: f64,
    /// Full: `Ψ₀ = W₀⁻¹`.
    psi0: Vec<f64>,
    /// Full: `ln B(W₀, ν₀)`.
    ln_b0: f64,
    /// Spherical Gamma prior on the precision.
    a0: f64,
    b0: f64,
    ridge: f64,
}

impl Prior {
    fn new(p: &DpGmmParams, cov: &[f64], d: usize, nu0: f64, m0: Vec<f64>) -> Result<Prior> {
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
fn wishart_ln_b(ln_det_w: f64, nu: f64, d: usize) -> f64 {
    let df = d as f64;
    let mut s = -0.5 * nu * ln_det_w
        - 0.5 * nu * df * std::f64::consts::LN_2
        - 0.25 * df * (df - 1.0) * std::f64::consts::PI.ln();
    for i in 0..d {
        s -= ln_gamma(0.5 * (nu - i as f64));
    }
    s
}

fn expected_ln_pi(sticks: &[(f64, f64)], k: usize) -> Vec<f64> {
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

fn expected_pi(sticks: &[(f64, f64)], k: usize) -> Vec<f64> {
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
fn dot(a: &[f64], b: &[f64]) -> f64 {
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
const EXP_UNDERFLOW: f64 = -708.0;

/// `eˣ` for `x ≤ 0` with relative error below 1e-14
/// ([`swirl_core::stats::exp_nonpositive`]), and exactly 0 below
/// [`EXP_UNDERFLOW`] (most pairs of a point and a far component). Branch-free,
/// so the E-step's lanes vectorize.
#[inline(always)]
fn exp_or_zero(x: f64) -> f64 {
    let e = exp_nonpositive(x);
    if x < EXP_UNDERFLOW { 0.0 } else { e }
}

/// The points transposed in blocks of [`LANES`]: element
/// `[b·d·LANES + j·LANES + l]` is coordinate `j` of point `b·LANES + l`; the
/// last block is padded with copies of the last point.
fn lane_blocks(data: &[f64], d: usize) -> Vec<f64> {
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
fn tri_norm_sq_lanes(linv: &[f64], x: &[[f64; LANES]], d: usize) -> [f64; LANES] {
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

fn argmax(r: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in r.iter().enumerate() {
        if v > r[best] {
            best = i;
        }
    }
    best
}

/// Inverse of a lower-triangular row-major matrix.
fn lower_inverse(l: &[f64], d: usize) -> Vec<f64> {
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
fn linv_gram(linv: &[f64], d: usize) -> Vec<f64> {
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

fn trace_prod(a: &[f64], b: &[f64], d: usize) -> f64 {
    // tr(A B) for symmetric A, B.
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>() * if d > 0 { 1.0 } else { 0.0 }
}

/// Squared distances of the [`LANES`] points of one block (see
/// [`lane_blocks`]) to `c`, each summed over the coordinates in order.
#[inline]
fn dist2_lanes(block: &[f64], c: &[f64], d: usize) -> [f64; LANES] {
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

/// Deterministic seeded k-means++ with Lloyd refinement; returns labels in `0..k`.
///
/// Distances are computed four points at a time, each in coordinate
/// order (the same bits as one point at a time).
pub fn kmeans(data: &[f64], d: usize, k: usize, iters: usize, seed: u64) -> Vec<usize> {
    let n = data.len() / d;
    let mut rng = swirl_core::seed::rng(seed);
    let row = |i: usize| &data[i * d..(i + 1) * d];
    let blocks = lane_blocks(data, d);
    // `f(i, dist2(point i, c))` for every point, in order.
    fn each_dist(blocks: &[f64], n: usize, d: usize, c: &[f64], mut f: impl FnMut(usize, f64)) {
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let v = dist2_lanes(xb, c, d);
            for l in 0..LANES.min(n - b * LANES) {
                f(b * LANES + l, v[l]);
            }
        }
    }
    let mut centers: Vec<f64> = Vec::with_capacity(k * d);
    let first = rng.random_range(0..n);
    centers.extend_from_slice(row(first));
    let mut best = vec![0.0; n];
    each_dist(&blocks, n, d, row(first), |i, v| best[i] = v);
    while centers.len() < k * d {
        let total: f64 = best.iter().sum();
        let pick = if total > 0.0 {
            let mut u = rng.random::<f64>() * total;
            let mut pick = n - 1;
            for (i, &b) in best.iter().enumerate() {
                if u < b {
                    pick = i;
                    break;
                }
                u -= b;
            }
            pick
        } else {
            rng.random_range(0..n)
        };
        let c = row(pick).to_vec();
        each_dist(&blocks, n, d, &c, |i, v| {
            if v < best[i] {
                best[i] = v;
            }
        });
        centers.extend_from_slice(&c);
    }
    // Nearest centre of every point (the first of equals).
    let assign = |centers: &[f64]| -> Vec<usize> {
        let mut out = vec![0; n];
        for (b, xb) in blocks.chunks_exact(d * LANES).enumerate() {
            let mut bv = [f64::INFINITY; LANES];
            let mut bi = [0; LANES];
            for c in 0..k {
                let v = dist2_lanes(xb, &centers[c * d..(c + 1) * d], d);
                for l in 0..LANES {
                    if v[l] < bv[l] {
                        bv[l] = v[l];
                        bi[l] = c;
                    }
                }
            }
            let m = LANES.min(n - b * LANES);
            out[b * LANES..b * LANES + m].copy_from_slice(&bi[..m]);
        }
        out
    };
    let mut labels = assign(&centers);
    for _ in 0..iters {
        let mut sums = vec![0.0; k * d];
        let mut counts = vec![0usize; k];
        for (i, &l) in labels.iter().enumerate() {
            counts[l] += 1;
            for j in 0..d {
                sums[l * d + j] += data[i * d + j];
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..d {
                    centers[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
            }
        }
        let new = assign(&centers);
        if new == labels {
            break;
        }
        labels = new;
    }
    labels
}

/// Seeded leader clustering: labels in `0..min(k, leaders)`; once `k`
/// leaders exist, points join the nearest one.
pub fn leader(data: &[f64], d: usize, k: usize, radius: f64, seed: u64) -> Vec<usize> {
    use rand::seq::SliceRandom;
    let n = data.len() / d;
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut swirl_core::seed::rng(seed));
    let row = |i: usize| &data[i * d..(i + 1) * d];
    let r2 = radius * radius;
    let mut leaders: Vec<usize> = Vec::new();
    let mut labels = vec![0; n];
    for &i in &order {
        let mut best = (f64::INFINITY, 0);
        for (c, &l) in leaders.iter().enumerate() {
            let v: f64 = row(i)
                .iter()
                .zip(row(l))
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            if v < best.0 {
                best = (v, c);
            }
        }
        if best.0 <= r2 || leaders.len() >= k {
            labels[i] = best.1;
        } else {
            labels[i] = leaders.len();
            leaders.push(i);
        }
    }
    labels
}

/// Adjusted Rand index of two labelings of the same points.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> f64 {
    assert_eq!(a.len(), b.len());
    let n = a.len();
    let ka = a.iter().max().map_or(0, |m| m + 1);
    let kb = b.iter().max().map_or(0, |m| m + 1);
    let mut table = vec![0u64; ka * kb];
    for (&x, &y) in a.iter().zip(b) {
        table[x * kb + y] += 1;
    }
    let c2 = |v: u64| (v * v.saturating_sub(1)) as f64 / 2.0;
    let sum_ij: f64 = table.iter().map(|&v| c2(v)).sum();
    let sum_a: f64 = (0..ka)
        .map(|i| c2((0..kb).map(|j| table[i * kb + j]).sum()))
        .sum();
    let sum_b: f64 = (0..kb)
        .map(|j| c2((0..ka).map(|i| table[i * kb + j]).sum()))
        .sum();
    let total = c2(n as u64);
    let expected = sum_a * sum_b / total.max(1.0);
    let max = 0.5 * (sum_a + sum_b);
    if (max - expected).abs() < 1e-12 {
        return 1.0;
    }
    (sum_ij - expected) / (max - expected)
}

#[cfg(test)]
mod tests {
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
}

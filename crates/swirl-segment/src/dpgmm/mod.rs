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

mod estep;

mod fit;

mod math;
use math::*;
mod init;
pub use init::*;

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

#[cfg(test)]
mod tests;

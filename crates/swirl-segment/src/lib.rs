//! # swirl-segment: Phase I of SWIRL (sequence learning)
//!
//! Given a few demonstrations of a sequential task, find the ordered
//! sub-goal regions `ρ₁..ρₖ` and, for every demonstration, the step at which
//! it reaches each of them. This is the Transition State Clustering (TSC)
//! pipeline of the paper's Phase 1, with measured improvements
//! (`docs/SEGMENTATION.md` gives the numbers):
//!
//! 1. **Column screening** ([`SegmentParams::drop_velocity_columns`],
//!    [`SegmentParams::drop_white_columns`]): constant columns, columns that
//!    are a linear function of the others at `t` and `t − 1` (finite-difference
//!    velocities) and temporally white columns (pure noise) are left out of
//!    the clustering, each with a warning in the diagnostics. The regions
//!    still live in the full feature space.
//! 2. **Standardization** (on by default): every kept column to zero mean and
//!    unit variance over the pooled states.
//! 3. **Windows** of `w` states ([`SegmentParams::window`]), ending at `t`
//!    by default ([`WindowAnchor`]), represented as the state and its one-step
//!    differences ([`Representation::Differences`]) or stacked.
//! 4. Optional **RBF kernel PCA** ([`kpca`]): exact eigendecomposition up to
//!    [`SegmentParams::kpca_exact_max`] pooled windows, Nyström beyond.
//! 5. A **variational DP-GMM** ([`dpgmm`]) over the pooled windows.
//! 6. **Transitions**: single-step label flips smoothed, adjacent clusters
//!    whose local affine laws agree where their runs meet merged, a
//!    transition wherever the label changes, plus the last step of each
//!    demonstration.
//! 7. **State-then-time clustering** of the transition states (a DP-GMM in
//!    state space, then a DP-GMM over times inside a state cluster that a
//!    demonstration revisits), **pruning** of clusters held by too few
//!    demonstrations, one **representative** transition per demonstration.
//! 8. **Regions**: a Gaussian per surviving cluster in the original feature
//!    space (regularized covariance, chi-square threshold, time interval),
//!    ordered by median normalized time; per-demonstration times are the
//!    demonstration's own transition, else its first entry into the region.
//! 9. A **seed ensemble** ([`SegmentParams::seed_ensemble`], 3): the whole
//!    pipeline at three seeds, in parallel (the third only when the first
//!    two disagree); the first run whose number of regions most runs found
//!    is returned (one run on lattice states).
//!
//! Everything random (k-means++ initializations, Nyström landmarks, time
//! jitter) derives from [`SegmentParams::seed`]; results do not depend on
//! the thread count.
//!
//! [`synthetic`] generates demonstrations with known switch times and
//! [`score`] measures detected against true switch times.
#![deny(missing_docs)]

pub mod dpgmm;
pub mod error;
pub mod kpca;
pub mod params;
pub mod score;
pub mod synthetic;
mod tsc;

pub use error::SegmentError;
pub use params::{
    DenoiseEdges, Dof, Kernel, MergeVariance, Representation, SegmentParams, TimeSplit,
    WindowAnchor,
};
pub use tsc::{DroppedColumn, TscSegmenter, UNSTABLE_COUNT};

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

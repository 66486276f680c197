//! # swirl-segment: Phase I of SWIRL (sequence learning)
//!
//! Given a few demonstrations of a sequential task, find the ordered
//! sub-goal regions `ρ₁..ρₖ` and, for every demonstration, the step at which
//! it reaches each of them. This is the Transition State Clustering (TSC)
//! pipeline of the paper's Phase 1, with measured improvements
//! (`docs/SEGMENTATION.md` gives the numbers).
//!
//! ## Stages
//!
//! [`TscSegmenter::run`] runs the seed ensemble; each member runs the stages
//! below in this order over one context value (`pipeline::Context`). A
//! stage reads the parameters named in its row and records its diagnostics
//! under the keys named there (in `Segmentation::diagnostics`).
//!
//! | # | stage | module · function | parameters | diagnostics key |
//! |---|---|---|---|---|
//! | 0 | input checks, exact holds stripped, canonical order | `input` · `check_input`, `exact_hold`, `canonical_order` | `window` | |
//! | 1 | column screening and standardization | `columns` · `screen_columns` | `drop_white_columns`, `white_autocorrelation`, `drop_velocity_columns`, `velocity_r2`, `standardize` | `dropped_columns`, `kept_columns`, `warnings` |
//! | 2 | dwells left out, end arrival | `dwell` · `trim` | `trim_dwell`, `dwell_*`, `arrival_radius`, `arrival_noise`, `end_arrival_*`, `denoise_dwell*` | `kept_steps` |
//! | 2b | noise ratio, smoothing of high noise | `noise` · `denoise` | `denoise_ratio`, `denoise_width`, `denoise_wide` | `denoised` |
//! | 3–5 | window features, kernel PCA, window DP-GMM | `windows` · `cluster` | `window`, `anchor`, `representation`, `denoise_features`, `kernel`, `kpca_*`, `truncation`, `dof`, `concentration*`, `weight_mass`, `tol`, `max_iter` | `kpca`, `window_dpgmm` |
//! | 6 | labels: flips smoothed, merge, short runs | `labels` · `clean`; `merge` · `TscSegmenter::merge` | `smooth_single_flips`, `merge`, `merge_*`, `denoise_merge`, `denoise_min_segment` | `merges`, `window_clusters` |
//! | 7 | transitions | `transitions` · `detect` | `end_transitions` | `transitions_detected` |
//! | 8 | state-then-time clustering, pruning | `cluster` · `cluster` | `transition_*`, `time_split*`, `prune` | `state_clusters`, `time_splits`, `prune_fraction`, `prune_min_demos`, `pruned`, `end_cluster_restored` |
//! | 9 | representatives, order, region filters | `regions::representatives` · `representatives` | `end_representative*`, `slow_representative_1d`, `arrival_slowdown_*`, `ordered_representatives` | `not_slowing`, `region_support` |
//! | 10 | regions | `regions` · `build` | `region_probability`, `region_ridge`, `representative` | |
//! | 11 | times | `timing` · `times` (`pause`, `ramp`, `two_law`) | `own_transitions`, `entry_kept_columns`, `pause_min_steps`, `pause_after_ramp*`, `two_law_*` | |
//! | 12 | diagnostics | `diagnostics` · `finish` | | `params` |
//! | — | seed ensemble | `ensemble` · `TscSegmenter::run` | `seed_ensemble`, `seed_ensemble_lattice`, `seed` | `seed_ensemble` |
//!
//! Shared helpers: `laws` (local affine laws, fixed points), `geometry`
//! (turns, slowdowns and still runs of a path at one step).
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

mod cluster;
mod columns;
mod diagnostics;
mod dwell;
mod ensemble;
mod geometry;
mod input;
mod labels;
mod laws;
mod merge;
mod noise;
mod pipeline;
mod regions;
#[cfg(test)]
mod tests;
mod timing;
mod transitions;
mod windows;

pub use columns::DroppedColumn;
pub use ensemble::UNSTABLE_COUNT;
pub use error::SegmentError;
pub use params::{
    Dof, Kernel, MergeVariance, Representation, SegmentParams, TimeSplit, WindowAnchor,
};
pub use pipeline::TscSegmenter;

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

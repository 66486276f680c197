//! # swirl-policy: Phase III of SWIRL and the supervised baseline
//!
//! SWIRL's third phase learns a policy for the sequential task from the
//! ordered sub-goal regions `ρ₁..ρₖ` and local rewards `R₁..Rₖ` of Phase II
//! (a [`swirl_core::RewardSeq`]). The history the task depends on is
//! summarized by the stage `v` ([`swirl_core::Stage`]: the sub-goals
//! reached, in order), and Q-learning runs on the augmented state `(s, v)`.
//!
//! - [`QLearner`] (a [`swirl_core::PolicyLearner`]): TD(0) Q-learning with an
//!   ε-greedy behaviour policy and RLPy's learning-rate schedule, over a
//!   [`ValueRep`]: a table over (state, stage) ([`TabularRep`]) or Gaussian
//!   RBF features over the joint `(s, v)` ([`RbfRep`], with the stage
//!   concatenated to the state or as per-stage weight blocks,
//!   [`StageEncoding`]). The learning signal is the current segment's local
//!   reward ([`RewardMode::Replace`], the paper) or the true reward shaped by
//!   a potential built from the local rewards ([`RewardMode::Shaping`],
//!   policy-invariant). With no rewards it is plain Q-learning on the true
//!   reward, the paper's baseline.
//! - [`QPolicy`]: the greedy policy of a learned Q-function; it keeps the
//!   stage itself and holds the rewards' regions to track it.
//! - [`SvmLearner`] / [`SvmPolicy`]: the supervised baseline, a multi-class
//!   SVM (linear or Gaussian kernel, one-vs-rest or Crammer–Singer, dual
//!   coordinate descent) from the demonstrations' (observation, action)
//!   pairs, with no further learning.
//!
//! Every learning curve is measured with greedy rollouts
//! ([`swirl_core::evaluate`]) on the environment's TRUE reward, on a clone
//! of the environment, at every `budget.eval_every` steps (and at the last
//! step), with episode seeds derived from `seed::derive_str(task.seed,
//! "eval")` — the same evaluation episodes at every point and for every
//! method of a seed. All randomness (exploration, episode starts, RBF
//! centres, SVM visiting order) derives from `task.seed`, so the same seed
//! gives the same curve.
//!
//! The learning loop allocates nothing per step: features are written into
//! reused sparse buffers, and the Gaussian features are found through a
//! uniform grid over the centres (only centres within `cutoff` widths
//! contribute). See `docs/POLICY.md` for every parameter, its default and
//! its reason.
#![deny(missing_docs)]

pub mod error;
pub mod features;
pub mod params;
pub mod qlearn;
pub mod svm;

pub use error::{PolicyError, Result};
pub use features::{RbfRecord, RbfRep, SparseFeatures, TabularRep, ValueRep};
pub use params::{
    LearningRate, QParams, RateClock, RbfParams, Representation, RewardMode, StageEncoding,
};
pub use qlearn::{
    ObsIndex, QLearner, QModel, QPolicy, RepModel, argmax_first, behaviour_action, potential,
};
pub use svm::{
    Kernel, Multiclass, SvmFit, SvmLearner, SvmModel, SvmParams, SvmPolicy, eval_steps, fit_svm,
};

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

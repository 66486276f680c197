//! # swirl-reward: Phase II of SWIRL, local rewards per segment
//!
//! Given demonstrations and their [`Segmentation`](swirl_core::Segmentation)
//! (ordered sub-goal regions and when each demonstration reached them),
//! learn one local reward `R_j` per segment, in either of the paper's
//! variants:
//!
//! - **Model-free** ([`QuadraticLearner`]): `R_j(x) = −(x − μ_j)ᵀ (Q_j + λI)⁻¹ (x − μ_j)`,
//!   μ_j the centre of the segment's region and `Q_j` the covariance of the
//!   segment's states. The paper prints equation (1) without the minus sign;
//!   as a reward it must be the negative distance, largest (zero) at the target.
//! - **Model-based** ([`MaxEntLearner`]): maximum-entropy IRL (Ziebart et
//!   al. 2008, in its causal form) with a linear reward `θᵀ f(x)` on each
//!   segment's sub-trajectories, from that segment's start distribution.
//!   The algorithm itself ([`maxent`]) works on any [`TabularMdp`](swirl_core::TabularMdp)
//!   and is usable on its own. Tabular domains use their exact model
//!   (`Model::tabular`); continuous domains a grid discretization
//!   ([`discretize`](fn@discretize)) of their `Model`. The reward is defined through a
//!   [`FeatureMap`] of observations, so a reward learned on grid cells is
//!   evaluated on continuous observations through the same features.
//!
//! Whole-demonstration MaxEnt-IRL, the paper's baseline, is the same
//! learner given [`swirl_core::SingleSegment`]'s one-region segmentation.
//!
//! Both learners return [`LearnedRewards`], which implements
//! [`RewardSeq`](swirl_core::RewardSeq) and serializes (JSON, RON) with its
//! regions, so Phase II's output can be inspected, edited and fed to Phase
//! III from the command line.
//!
//! # Design
//! - The MaxEnt passes are written against a compressed sparse row copy of
//!   the transitions ([`maxent::Dynamics`]) with time-indexed (steps-to-go)
//!   policies, so demonstrations of different lengths are matched exactly
//!   in one backward and one forward sweep.
//! - Correctness is checked against brute-force enumeration of every
//!   trajectory on tiny MDPs, against finite differences of the objective,
//!   and by property tests of the invariants (visitation sums to the
//!   horizon, soft ≥ hard value ≥ soft − T ln|A|, policies unchanged by a
//!   constant reward shift, the quadratic reward's maximum and sign).
//! - Every failure is one line ([`RewardError`], converted into
//!   [`swirl_core::Error`]); no reward is ever NaN: inputs, parameters,
//!   models and deserialized reward files are checked before use.
#![deny(missing_docs)]

pub mod discretize;
pub mod error;
pub mod features;
pub mod learner;
pub mod maxent;
pub mod quadratic;
pub mod quality;
pub mod rewards;

pub use discretize::{
    Discretized, Grid, GridFit, GridParams, StateLocator, angle_dims, copied_dims, discretize,
    discretize_for, fitted_grid,
};
pub use error::{Result, RewardError};
pub use features::{FeatureKind, FeatureMap};
pub use learner::{LearnModel, MaxEntLearner, MaxEntParams, tabular_model};
pub use maxent::{
    Dynamics, FeatureLayout, FeatureMatrix, FitOptions, MaxEntFit, MaxEntProblem, Occupancy,
    Optimizer, SoftPolicy, StartMass, StatePath, occupancy, soft_backward, visitation,
};
pub use quadratic::{QuadraticLearner, QuadraticParams, quadratic_reward};
pub use quality::{
    Locate, QualityParams, ReachQuality, SegmentStart, greedy_values, reach_quality,
};
pub use rewards::{
    CONSTANT_REWARD_TOLERANCE, FitSummary, LearnedRewards, LearnedRewardsRecord, LocalReward,
    RewardScale, SegmentReward,
};

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

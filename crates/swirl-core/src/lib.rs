//! # swirl-core: the shared vocabulary of the SWIRL toolkit
//!
//! SWIRL (Sequential Windowed Inverse Reinforcement Learning) learns a policy
//! for a sequential task with a delayed reward from a handful of
//! demonstrations, in three phases:
//!
//! 1. **Sequence learning** ([`Segmenter`]): demonstrations → ordered
//!    sub-goal regions ([`Segmentation`], made of [`EllipsoidRegion`]s).
//! 2. **Reward learning** ([`RewardLearner`]): demonstrations + regions →
//!    a sequence of local rewards ([`RewardSeq`]).
//! 3. **Policy learning** ([`PolicyLearner`]): an environment ([`Env`]) +
//!    the rewards → a [`Policy`] and its [`LearningCurve`].
//!
//! This crate holds only the vocabulary those phases share, the generic
//! pipeline [`Swirl`] composing them, and small numeric helpers
//! ([`linalg`], [`stats`]) every phase needs. It depends on no other swirl
//! crate; each phase crate depends on it and on nothing of its siblings.
//!
//! Every random choice in the toolkit is driven by an explicit seed; see
//! [`seed`] for how sub-seeds are derived so results do not depend on the
//! order in which parallel work is scheduled.
#![deny(missing_docs)]

pub mod demo;
pub mod env;
pub mod error;
pub mod io;
pub mod linalg;
pub mod pipeline;
pub mod policy;
pub mod region;
pub mod reward;
pub mod seed;
pub mod segmentation;
pub mod stats;

pub use demo::{Demonstration, Trajectory, as_dyn};
pub use env::{Env, Model, StepOutcome, TabularMdp};
pub use error::{Error, Result};
pub use pipeline::{
    NoSegments, PolicyLearner, PolicyTask, RewardLearner, Segmenter, SingleSegment,
    StationaryLearner, Swirl, SwirlRun, TaskReward, Trained,
};
pub use policy::{
    CurvePoint, Evaluation, LearningCurve, Policy, TrainBudget, evaluate, evaluate_episodes,
};
pub use region::{EllipsoidRegion, TransitionRegion};
pub use reward::{RewardSeq, Stage, Stationary};
pub use segmentation::Segmentation;

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

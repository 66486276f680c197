//! # swirl-envs: the domains of the SWIRL paper
//!
//! Every domain implements [`swirl_core::Env`] (Gymnasium-shaped: seeded
//! reset, step returning reward / terminated / truncated, `success()`), with
//! the task's true *delayed* reward, all parameters in a serde params struct
//! whose defaults are the paper's, and — where the paper treats the
//! dynamics as known — [`swirl_core::Model`]:
//!
//! - [`grid`]: GridWorld (the paper's Figure 1), GridWorld-2, Two-Bridges,
//!   maps as text files in the crate's `maps/` (built in); exact tabular model.
//! - [`parking`]: Parallel Parking (PP-FO, PP-PO, transfer) on noisy
//!   bicycle dynamics, with the kinodynamic RRT demonstrator in [`rrt`].
//! - [`acrobot`]: Gymnasium's Acrobot-v1 (bit-for-bit in spirit: same
//!   operation order, checked against a committed Gymnasium fixture) with
//!   torque noise and a second-link length parameter.
//! - [`cutting`]: line following for the cutting task of Table 2.
//!
//! [`config::DomainConfig`] is the serde entry point used by the command
//! line and the experiment runner: one variant per domain, `--set
//! key=value` overrides, builders for the environment, the model, the
//! demonstrations and an SVG drawing ([`render`]).
//!
//! Design notes. Stepping is allocation-free (observations live in fixed
//! arrays inside the environment), so the learners can take tens of
//! millions of steps per second. Every random choice comes from a seeded
//! [`swirl_core::seed::Rng`] owned by the environment or passed in.
//! This crate depends on `swirl-core` only: the Acrobot demonstrator takes
//! any [`swirl_core::Policy`] ([`demos::rollout_demos`]) instead of
//! depending on the Q-learning crate.
#![deny(missing_docs)]

pub mod error;
pub mod grid;

pub use error::{EnvError, Result};
pub use grid::{GridDemoParams, GridMap, GridModel, GridParams, GridWorld};
pub mod demos;
pub mod parking;
pub mod rrt;
pub mod search;

pub use parking::{Parking, ParkingModel, ParkingParams, ParkingVariant};
pub use rrt::RrtParams;
pub mod config;
pub mod render;

pub use config::{DomainConfig, names};
pub mod acrobot;
pub use acrobot::{Acrobot, AcrobotModel, AcrobotParams};
pub mod cutting;
pub mod vector;
pub use cutting::{CutLine, Cutting, CuttingErrors, CuttingParams, cutting_errors};
pub use vector::{VecBuffers, VecEnv, VecOut, VecSnapshot};

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

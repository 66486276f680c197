//! Seeded synthetic demonstrations with known switch times.
//!
//! A point in the plane (or in `position_dims` dimensions) visits `subgoals`
//! waypoints in order. Two families:
//!
//! - [`Dynamics::Linear`]: in segment `i` the point follows its own linear
//!   feedback law `x_{t+1} = x_t + K_i (g_i − x_t) + σ ε_t`, with
//!   `K_i = k_i [[1, c_i], [−c_i, 1]]` (a gain and a rotation, different per
//!   segment), so it slows down as it approaches each waypoint.
//! - [`Dynamics::Arc`]: in segment `i` the point moves at constant angular
//!   speed along a circular arc from where it is to `g_i` (centre on the
//!   perpendicular bisector), with a radial correction toward the circle:
//!   a nonlinear law, no slow-down at the waypoints. Consecutive arcs bend
//!   opposite ways (an S-curve at every waypoint): two arcs of nearly one
//!   circle would leave no trace of the switch in the dynamics, so no
//!   segmentation could recover it.
//!
//! The segment switches at the first step `τ_i` where the point is within
//! `radius` of `g_i` (linear) or has swept the arc (arc); `τ_i` is the true
//! switch time, the last one is the arrival at the final waypoint, after
//! which the demonstration holds for `hold` steps and ends.
//!
//! - [`Dynamics::MinJerk`]: in segment `i` the point follows a planned
//!   minimum-jerk reach `a + (g_i − a)(10s³ − 15s⁴ + 6s⁵)` from where it is
//!   to `g_i`, the path bowed sideways by `b_i sin²(πs)` in the plane of the
//!   first two dimensions, a bell-shaped speed that is zero at both ends;
//!   the state is the plan plus a tracking error `e_t = 0.6 e_{t−1} + σ ε_t`
//!   (correlated, unlike the other families' process noise). The switch is
//!   the first step within `radius` of `g_i`, as for linear feedback. This
//!   family is not in the development suites; [`minjerk_suite`] uses it.
//!
//! Options add awkward columns: pure-noise columns (i.i.d. normal), constant
//! columns, velocity columns (finite differences of the positions divided by
//! `dt`), and a time warp (each demonstration runs at its own speed factor).
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use swirl_core::Trajectory;

use crate::error::{Result, SegmentError};

mod generate;
pub use generate::*;
mod suites;
pub use suites::*;

/// Family of segment dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// Linear feedback toward each waypoint.
    Linear,
    /// Constant-speed circular arcs between waypoints.
    Arc,
    /// Minimum-jerk reaches between waypoints: from rest to rest along a
    /// bowed path, with a correlated tracking error (`MinJerk` below).
    MinJerk,
}

impl Dynamics {
    /// The short name a suite case's tag gives it (`lin`, `arc`, `mj`).
    pub fn short_name(self) -> &'static str {
        match self {
            Dynamics::Arc => "arc",
            Dynamics::Linear => "lin",
            Dynamics::MinJerk => "mj",
        }
    }
}

/// The optional parts of a spec, in the order of a suite case's tag: the
/// tag's letters and what each stands for ([`SyntheticSpec::parts`]).
pub const SPEC_PARTS: [(&str, &str); 10] = [
    ("n", "pure-noise columns"),
    ("c", "constant columns"),
    ("v", "velocity columns"),
    ("w", "time warp"),
    ("ds", "start dwell"),
    ("de", "end dwell"),
    ("p", "pauses"),
    ("sc", "speed changes"),
    ("g", "gains"),
    ("r", "rotations"),
];

/// What to generate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SyntheticSpec {
    /// Number of demonstrations.
    pub demos: usize,
    /// Number of waypoints (sub-goals).
    pub subgoals: usize,
    /// Position dimensions (≥ 2).
    pub position_dims: usize,
    /// Segment dynamics.
    pub dynamics: Dynamics,
    /// Process noise standard deviation per step.
    pub noise: f64,
    /// Number of pure-noise columns.
    pub noise_columns: usize,
    /// Number of constant columns.
    pub constant_columns: usize,
    /// Add a velocity column per position dimension.
    pub velocity_columns: bool,
    /// Time warp: each demonstration's speed factor is drawn from `[1 − w, 1 + w]`.
    pub time_warp: f64,
    /// Explicit speed factors per demonstration (overrides `time_warp`).
    pub speeds: Option<Vec<f64>>,
    /// Base gain (linear) of a segment; the per-segment gain is drawn in `[0.8, 1.25] ×` this.
    pub gain: f64,
    /// Switch radius around a waypoint (linear dynamics).
    pub radius: f64,
    /// Per-demonstration jitter of the waypoints and the start.
    pub jitter: f64,
    /// Steps held at the last waypoint.
    pub hold: usize,
    /// Extra steps held at the last waypoint, drawn per demonstration in `0..=hold_spread`.
    pub hold_spread: usize,
    /// Gain of the hold toward the reached waypoint (`x ← x + h (g − x) + σε`;
    /// 1 is a still point with noise).
    pub hold_gain: f64,
    /// Steps held still at the start, drawn per demonstration in
    /// `start_hold ..= start_hold + start_hold_spread`.
    pub start_hold: usize,
    /// See `start_hold`.
    pub start_hold_spread: usize,
    /// Probability that a demonstration pauses at an intermediate waypoint.
    pub pause_probability: f64,
    /// Longest such pause (steps, drawn in `1..=pause_max`).
    pub pause_max: usize,
    /// Speed change inside a segment: at a random point of every segment
    /// (its own per demonstration) the speed is multiplied by a factor drawn
    /// in `[1/(1+a), 1+a]` (0: none).
    pub speed_change: f64,
    /// Per-demonstration gain factor drawn in `[1 − a, 1 + a]` (on top of the time warp).
    pub demo_gain_spread: f64,
    /// Per-demonstration rotation offset drawn in `[−a, a]` (linear dynamics).
    pub demo_rotation_spread: f64,
    /// Time step used for velocity columns.
    pub dt: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for SyntheticSpec {
    fn default() -> Self {
        SyntheticSpec {
            demos: 5,
            subgoals: 3,
            position_dims: 2,
            dynamics: Dynamics::Linear,
            noise: 0.005,
            noise_columns: 0,
            constant_columns: 0,
            velocity_columns: false,
            time_warp: 0.0,
            speeds: None,
            gain: 0.12,
            radius: 0.06,
            jitter: 0.02,
            hold: 0,
            hold_spread: 0,
            hold_gain: 0.3,
            start_hold: 0,
            start_hold_spread: 0,
            pause_probability: 0.0,
            pause_max: 0,
            speed_change: 0.0,
            demo_gain_spread: 0.0,
            demo_rotation_spread: 0.0,
            dt: 0.1,
            seed: 0,
        }
    }
}

/// Generated demonstrations and their ground truth.
#[derive(Clone, Debug)]
pub struct SyntheticCase {
    /// The demonstrations (column names `x0.., n0.., c0.., v0..`).
    pub demos: Vec<Trajectory>,
    /// Per demonstration, the true switch times (one per sub-goal).
    pub switches: Vec<Vec<usize>>,
    /// The nominal waypoints, row-major `subgoals × position_dims`.
    pub waypoints: Vec<f64>,
}

/// Ground truth as written next to fixture demonstrations (`truth.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    /// Number of sub-goals.
    pub subgoals: usize,
    /// Per demonstration file (in name order), the true switch times.
    pub switches: Vec<Vec<usize>>,
    /// Whether the case is meant for the RBF kernel (nonlinear dynamics).
    #[serde(default)]
    pub nonlinear: bool,
    /// The spec that generated the case.
    #[serde(default)]
    pub spec: Option<SyntheticSpec>,
}

impl SyntheticSpec {
    /// The optional parts this spec generates, as entries of
    /// [`SPEC_PARTS`] in its order.
    pub fn parts(&self) -> Vec<(&'static str, &'static str)> {
        let on = [
            self.noise_columns > 0,
            self.constant_columns > 0,
            self.velocity_columns,
            self.time_warp > 0.0,
            self.start_hold_spread > 0,
            self.hold + self.hold_spread > 0,
            self.pause_probability > 0.0,
            self.speed_change > 0.0,
            self.demo_gain_spread > 0.0,
            self.demo_rotation_spread > 0.0,
        ];
        SPEC_PARTS
            .into_iter()
            .zip(on)
            .filter_map(|(p, on)| on.then_some(p))
            .collect()
    }

    /// Check the spec.
    pub fn validate(&self) -> Result<()> {
        if self.demos == 0 {
            return Err(SegmentError::param("demos", "must be at least 1"));
        }
        if self.subgoals == 0 {
            return Err(SegmentError::param("subgoals", "must be at least 1"));
        }
        if self.position_dims < 1 {
            return Err(SegmentError::param("position_dims", "must be at least 1"));
        }
        if self.position_dims < 2 && self.dynamics == Dynamics::Arc {
            return Err(SegmentError::param(
                "position_dims",
                "arcs need at least 2 position dimensions",
            ));
        }
        if !(self.hold_gain > 0.0 && self.hold_gain <= 1.0) {
            return Err(SegmentError::param("hold_gain", "must be in (0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.pause_probability) {
            return Err(SegmentError::param(
                "pause_probability",
                "must be in [0, 1]",
            ));
        }
        for (name, v) in [
            ("speed_change", self.speed_change),
            ("demo_rotation_spread", self.demo_rotation_spread),
        ] {
            if !(0.0..=2.0).contains(&v) {
                return Err(SegmentError::param(name, "must be in [0, 2]"));
            }
        }
        if !(self.demo_gain_spread >= 0.0 && self.demo_gain_spread < 0.9) {
            return Err(SegmentError::param(
                "demo_gain_spread",
                "must be in [0, 0.9)",
            ));
        }
        for (name, v) in [
            ("noise", self.noise),
            ("time_warp", self.time_warp),
            ("jitter", self.jitter),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SegmentError::param(name, "must be >= 0 and finite"));
            }
        }
        if !(self.time_warp < 0.9) {
            return Err(SegmentError::param("time_warp", "must be below 0.9"));
        }
        for (name, v) in [
            ("gain", self.gain),
            ("radius", self.radius),
            ("dt", self.dt),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SegmentError::param(name, "must be positive and finite"));
            }
        }
        if self.gain >= 0.5 {
            return Err(SegmentError::param("gain", "must be below 0.5"));
        }
        if let Some(s) = &self.speeds
            && (s.len() != self.demos || s.iter().any(|v| !(*v > 0.1 && *v < 5.0)))
        {
            return Err(SegmentError::param(
                "speeds",
                "one factor in (0.1, 5) per demonstration",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;

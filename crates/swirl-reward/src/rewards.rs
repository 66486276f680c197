//! The output of Phase II: per segment, its region and its local reward.
use std::path::Path;

use serde::{Deserialize, Serialize};
use swirl_core::io::{Format, read_value, write_value};
use swirl_core::{EllipsoidRegion, RewardSeq, TransitionRegion};

use crate::error::{Result, RewardError};
use crate::features::FeatureMap;
use crate::quality::ReachQuality;

/// The local reward of one segment, a function of the observation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LocalReward {
    /// The model-free reward `R(x) = −(x − μ)ᵀ P (x − μ)`, `P = (Q + λI)⁻¹`
    /// (equation (1) of the paper with the sign that makes it a reward).
    Quadratic {
        /// Target μ (the centre of the segment's region).
        mean: Vec<f64>,
        /// Precision `P`, one row per feature (symmetric positive definite).
        precision: Vec<Vec<f64>>,
    },
    /// The MaxEnt-IRL reward `R(x) = θᵀ f(x)`.
    Linear {
        /// Weights θ.
        theta: Vec<f64>,
        /// Features f.
        features: FeatureMap,
    },
}

impl LocalReward {
    /// Observation dimension the reward reads.
    pub fn input_dim(&self) -> usize {
        match self {
            LocalReward::Quadratic { mean, .. } => mean.len(),
            LocalReward::Linear { features, .. } => features.input_dim(),
        }
    }

    /// Check shapes, finiteness, and that a precision is symmetric positive definite.
    pub fn validate(&self) -> Result<()> {
        match self {
            LocalReward::Quadratic { mean, precision } => {
                let d = mean.len();
                if d == 0 || precision.len() != d || precision.iter().any(|r| r.len() != d) {
                    return Err(RewardError::Invalid(format!(
                        "a quadratic reward needs a {d}×{d} precision to match its mean"
                    )));
                }
                let flat: Vec<f64> = precision.iter().flatten().copied().collect();
                if mean.iter().chain(&flat).any(|v| !v.is_finite()) {
                    return Err(RewardError::Invalid(
                        "a quadratic reward has a non-finite mean or precision".into(),
                    ));
                }
                for i in 0..d {
                    for j in 0..i {
                        let (a, b) = (flat[i * d + j], flat[j * d + i]);
                        if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                            return Err(RewardError::Invalid(
                                "a quadratic reward's precision is not symmetric".into(),
                            ));
                        }
                    }
                }
                swirl_core::linalg::Cholesky::new(&flat, d).map_err(|_| {
                    RewardError::Numeric(
                        "a quadratic reward's precision is not positive definite".into(),
                    )
                })?;
                Ok(())
            }
            LocalReward::Linear { theta, features } => {
                features.validate()?;
                if theta.len() != features.len() || theta.iter().any(|v| !v.is_finite()) {
                    return Err(RewardError::Invalid(format!(
                        "a linear reward has {} weights for {} features, or a non-finite weight",
                        theta.len(),
                        features.len()
                    )));
                }
                Ok(())
            }
        }
    }

    /// `R(x)`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            LocalReward::Quadratic { mean, precision } => {
                let mut q = 0.0;
                for (i, row) in precision.iter().enumerate() {
                    let di = x[i] - mean[i];
                    let mut r = 0.0;
                    for (j, p) in row.iter().enumerate() {
                        r += p * (x[j] - mean[j]);
                    }
                    q += di * r;
                }
                // The precision is positive definite: q ≥ 0 up to round-off.
                -q.max(0.0)
            }
            LocalReward::Linear { theta, features } => features.dot(theta, x),
        }
    }
}

/// How a segment's reward was fitted (MaxEnt-IRL).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSummary {
    /// Number of demonstration states in the segment.
    pub states: usize,
    /// Horizon of the fit (the segment's longest sub-trajectory).
    pub horizon: usize,
    /// States of the tabular model.
    pub model_states: usize,
    /// Optimizer iterations.
    pub iterations: usize,
    /// Whether the feature-matching tolerance was reached.
    pub converged: bool,
    /// Final per-step feature mismatch.
    pub gap: f64,
    /// Feature-expectation gap relative to the demonstrations' spread:
    /// `max_i |f̄_i − E_θ[f_i]| / (T̄ σ_i)`, `σ_i` the standard deviation of
    /// feature `i` over the segment's (located) demonstration states.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_rel: Option<f64>,
    /// The L2 penalty's share of that gap, on the same scale:
    /// `max_i λ|θ_i| / σ_i` (at the optimum `f̄ − E_θ[f] = λT̄θ`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slack_rel: Option<f64>,
    /// Share of the segment's demonstration steps whose model state (grid
    /// cell) changes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_moves: Option<f64>,
    /// Share of the segment's demonstration states located in terminal
    /// (absorbing) model states.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal_share: Option<f64>,
}

/// The scale of a segment's local reward over its own demonstration states:
/// what potential-based shaping standardizes the reward by
/// ([`RewardSeq::potential_scale`], docs/POLICY.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardScale {
    /// Mean of `Rⱼ` over the segment's demonstration states.
    pub mean: f64,
    /// Standard deviation of `Rⱼ` there (positive; 1 when `Rⱼ` is constant
    /// there).
    pub sd: f64,
}

/// Relative spread below which a reward counts as constant over a segment's
/// states ([`RewardScale::of`]).
pub const CONSTANT_REWARD_TOLERANCE: f64 = 1e-12;

impl RewardScale {
    /// Mean and (population) standard deviation of `values`; `sd` is 1 when
    /// it is at most [`CONSTANT_REWARD_TOLERANCE`]`·max(1, |mean|)`. `None`
    /// for no value or a non-finite one.
    pub fn of(values: &[f64]) -> Option<RewardScale> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let sd = var.sqrt();
        let sd = if sd > CONSTANT_REWARD_TOLERANCE * mean.abs().max(1.0) {
            sd
        } else {
            1.0
        };
        (mean.is_finite() && sd.is_finite()).then_some(RewardScale { mean, sd })
    }

    /// The scale of `reward` over the states `states` (row-major, `d` each).
    pub fn over_states(reward: &LocalReward, states: &[f64], d: usize) -> Option<RewardScale> {
        if d == 0 {
            return None;
        }
        let values: Vec<f64> = states.chunks_exact(d).map(|x| reward.eval(x)).collect();
        RewardScale::of(&values)
    }
}

/// One segment: the region ending it and its local reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentReward {
    /// The region ρⱼ whose arrival ends the segment.
    pub region: EllipsoidRegion,
    /// The local reward Rⱼ.
    pub reward: LocalReward,
    /// Fit diagnostics (MaxEnt-IRL only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitSummary>,
    /// The reward's scale over the segment's demonstration states (both
    /// learners write it; files written without it keep the unscaled
    /// shaping potential).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<RewardScale>,
    /// Whether the reward's greedy policy reaches the region in the real
    /// environment ([`crate::quality`]; `swirl reward` with a model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quality: Option<ReachQuality>,
}

/// The learned reward sequence: what `swirl reward` writes and Phase III reads.
///
/// JSON shape: `{"method": "quadratic"|"maxent", "columns": [..],
/// "segments": [{"region": {..}, "reward": {"Quadratic": {"mean", "precision"}}
/// | {"Linear": {"theta", "features"}}, "fit": {..}?}, ..]}`. Reading a file
/// checks it ([`LearnedRewards::new`]), so a hand-edited file cannot yield
/// a NaN reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LearnedRewardsRecord", into = "LearnedRewardsRecord")]
pub struct LearnedRewards {
    method: String,
    columns: Vec<String>,
    segments: Vec<SegmentReward>,
}

/// Serialized shape of [`LearnedRewards`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedRewardsRecord {
    /// Which learner produced the rewards.
    pub method: String,
    /// Feature names.
    #[serde(default)]
    pub columns: Vec<String>,
    /// The segments in task order.
    pub segments: Vec<SegmentReward>,
}

impl TryFrom<LearnedRewardsRecord> for LearnedRewards {
    type Error = RewardError;
    fn try_from(r: LearnedRewardsRecord) -> Result<Self> {
        LearnedRewards::new(r.method, r.columns, r.segments)
    }
}

impl From<LearnedRewards> for LearnedRewardsRecord {
    fn from(r: LearnedRewards) -> Self {
        LearnedRewardsRecord {
            method: r.method,
            columns: r.columns,
            segments: r.segments,
        }
    }
}

impl LearnedRewards {
    /// Check and assemble: at least one segment, every reward valid and of
    /// the regions' dimension.
    pub fn new(
        method: impl Into<String>,
        columns: Vec<String>,
        segments: Vec<SegmentReward>,
    ) -> Result<Self> {
        if segments.is_empty() {
            return Err(RewardError::Invalid(
                "a reward sequence needs at least one segment".into(),
            ));
        }
        let d = segments[0].region.dim();
        if !columns.is_empty() && columns.len() != d {
            return Err(RewardError::Invalid(format!(
                "{} column names for regions of dimension {d}",
                columns.len()
            )));
        }
        for (j, s) in segments.iter().enumerate() {
            s.reward
                .validate()
                .map_err(|e| RewardError::segment(j, e.to_string()))?;
            if let Some(sc) = &s.scale
                && !(sc.mean.is_finite() && sc.sd.is_finite() && sc.sd > 0.0)
            {
                return Err(RewardError::segment(
                    j,
                    format!(
                        "scale needs a finite mean and a positive finite sd, not mean {} and sd {}",
                        sc.mean, sc.sd
                    ),
                ));
            }
            if s.region.dim() != d || s.reward.input_dim() != d {
                return Err(RewardError::segment(
                    j,
                    format!(
                        "region of dimension {} and reward of dimension {}, expected {d}",
                        s.region.dim(),
                        s.reward.input_dim()
                    ),
                ));
            }
        }
        Ok(LearnedRewards {
            method: method.into(),
            columns,
            segments,
        })
    }

    /// Which learner produced the rewards (`"quadratic"`, `"maxent"`).
    pub fn method(&self) -> &str {
        &self.method
    }
    /// Feature names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }
    /// The segments.
    pub fn segments(&self) -> &[SegmentReward] {
        &self.segments
    }
    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.segments[0].region.dim()
    }

    /// Read from a `.json` or `.ron` file.
    pub fn read(path: &Path) -> Result<Self> {
        Ok(read_value(path)?)
    }
    /// Write atomically (format from `format`, else the extension).
    pub fn write(&self, path: &Path, format: Option<Format>) -> Result<()> {
        Ok(write_value(path, self, format)?)
    }
}

impl RewardSeq for LearnedRewards {
    fn len(&self) -> usize {
        self.segments.len()
    }
    /// Segment indices past the last read the last segment.
    fn region(&self, segment: usize) -> &dyn TransitionRegion {
        &self.segments[segment.min(self.segments.len() - 1)].region
    }
    /// The local reward reads the observation only; the action is ignored.
    /// Segment indices past the last read the last segment.
    fn reward(&self, segment: usize, x: &[f64], _action: usize) -> f64 {
        self.segments[segment.min(self.segments.len() - 1)]
            .reward
            .eval(x)
    }
    fn potential_scale(&self, segment: usize) -> Option<(f64, f64)> {
        self.segments[segment.min(self.segments.len() - 1)]
            .scale
            .map(|s| (s.mean, s.sd))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean and population standard deviation against the closed form
    /// (1, 2, 3, 4: mean 2.5, variance 1.25), to 1e-15.
    #[test]
    fn reward_scale_is_the_mean_and_the_standard_deviation() {
        let s = RewardScale::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!((s.mean - 2.5).abs() < 1e-15);
        assert!((s.sd - 1.25f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_constant_or_empty_or_non_finite_reward_has_no_spread_to_scale_by() {
        let c = RewardScale::of(&[-7.0; 5]).unwrap();
        assert_eq!((c.mean, c.sd), (-7.0, 1.0));
        assert!(RewardScale::of(&[]).is_none());
        assert!(RewardScale::of(&[1.0, f64::NAN]).is_none());
        assert!(RewardScale::of(&[1.0, f64::INFINITY]).is_none());
    }

    #[test]
    fn a_file_with_a_bad_scale_is_refused() {
        let seg = |sd: f64| SegmentReward {
            region: EllipsoidRegion::new(vec![0.0], vec![1.0], [0.0, 1.0], None).unwrap(),
            reward: LocalReward::Quadratic {
                mean: vec![0.0],
                precision: vec![vec![1.0]],
            },
            fit: None,
            scale: Some(RewardScale { mean: 0.0, sd }),
            quality: None,
        };
        assert!(LearnedRewards::new("quadratic", vec![], vec![seg(0.5)]).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = LearnedRewards::new("quadratic", vec![], vec![seg(bad)]).unwrap_err();
            assert!(e.to_string().contains("scale"), "{e}");
        }
    }

    #[test]
    fn a_bad_scale_in_a_file_is_one_line_naming_the_file_without_a_false_position() {
        let dir = std::env::temp_dir().join(format!("swirl-scale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.json");
        std::fs::write(
            &path,
            r#"{"method": "quadratic", "segments": [{"region": {"mean": [0.0], "covariance": [[1.0]], "time": [0, 1]},
               "reward": {"Quadratic": {"mean": [0.0], "precision": [[1.0]]}}, "scale": {"mean": 0.0, "sd": 0.0}}]}"#,
        )
        .unwrap();
        let e = LearnedRewards::read(&path).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            e.contains("bad.json") && e.contains("segment 0: scale"),
            "{e}"
        );
        assert!(!e.contains(":0:") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn potential_scale_reads_the_segment_and_clamps_past_the_last() {
        let seg = |m: f64| SegmentReward {
            region: EllipsoidRegion::new(vec![m], vec![1.0], [0.0, 1.0], None).unwrap(),
            reward: LocalReward::Quadratic {
                mean: vec![m],
                precision: vec![vec![1.0]],
            },
            fit: None,
            scale: Some(RewardScale { mean: m, sd: 2.0 }),
            quality: None,
        };
        let r = LearnedRewards::new("quadratic", vec![], vec![seg(1.0), seg(3.0)]).unwrap();
        assert_eq!(r.potential_scale(0), Some((1.0, 2.0)));
        assert_eq!(r.potential_scale(1), Some((3.0, 2.0)));
        assert_eq!(r.potential_scale(5), Some((3.0, 2.0)));
    }
}

//! The model-free local reward: the negative Mahalanobis distance to the
//! segment's target (equation (1) of the paper, with its sign fixed).
use serde::{Deserialize, Serialize};
use swirl_core::linalg::Cholesky;
use swirl_core::{Demonstration, Model, RewardLearner, RewardSeq, Segmentation, TransitionRegion};

use crate::error::{Result, RewardError};
use crate::rewards::{LearnedRewards, LocalReward, RewardScale, SegmentReward};

/// Parameters of the model-free quadratic reward.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadraticParams {
    /// λ added to the diagonal of each segment's covariance `Q_i` before
    /// inverting it, so a feature constant within a segment (variance 0)
    /// gets the large but finite weight `1/λ` instead of a singular matrix.
    /// In the units of the squared features; default 1e-3 (the domains'
    /// features are metres, radians and their rates, of order 1).
    pub ridge: f64,
}

impl Default for QuadraticParams {
    fn default() -> Self {
        QuadraticParams { ridge: 1e-3 }
    }
}

impl QuadraticParams {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.ridge >= 0.0) || !self.ridge.is_finite() {
            return Err(RewardError::param("ridge", "must be finite and ≥ 0"));
        }
        Ok(())
    }
}

/// Relative size below which a Cholesky pivot counts as singular.
const SINGULAR_PIVOT: f64 = 1e-12;

/// The quadratic reward of one segment from its states (row-major,
/// dimension `d`) and its target `mean`:
/// `R(x) = −(x − μ)ᵀ (Q + λI)⁻¹ (x − μ)`, `Q` the (maximum-likelihood)
/// covariance of the states.
pub fn quadratic_reward(states: &[f64], d: usize, mean: &[f64], ridge: f64) -> Result<LocalReward> {
    if d == 0 || mean.len() != d || !states.len().is_multiple_of(d) {
        return Err(RewardError::Invalid(
            "segment states and target have different dimensions".into(),
        ));
    }
    let n = states.len() / d;
    if n < d {
        return Err(RewardError::Invalid(format!(
            "{n} states, fewer than its {d} features: its covariance cannot be estimated"
        )));
    }
    let mut q = swirl_core::stats::covariance(states, d);
    let scale = (0..d).map(|i| q[i * d + i]).fold(0.0f64, f64::max);
    for i in 0..d {
        q[i * d + i] += ridge;
    }
    let singular = || {
        RewardError::Numeric(
            "the covariance of its states is singular (use a positive `ridge`)".into(),
        )
    };
    let chol = Cholesky::new(&q, d).map_err(|_| singular())?;
    let l = chol.factor();
    let min_pivot = (0..d)
        .map(|i| l[i * d + i] * l[i * d + i])
        .fold(f64::INFINITY, f64::min);
    if min_pivot <= SINGULAR_PIVOT * (scale + ridge) {
        return Err(singular());
    }
    let p = chol.inverse();
    if p.iter().any(|v| !v.is_finite()) {
        return Err(singular());
    }
    Ok(LocalReward::Quadratic {
        mean: mean.to_vec(),
        precision: p.chunks_exact(d).map(|r| r.to_vec()).collect(),
    })
}

/// The model-free reward learner: per segment, the centroid μ of its region
/// and the regularized covariance of its states.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QuadraticLearner {
    params: QuadraticParams,
}

impl QuadraticLearner {
    /// A learner with checked parameters.
    pub fn new(params: QuadraticParams) -> Result<Self> {
        params.validate()?;
        Ok(QuadraticLearner { params })
    }

    /// The parameters.
    pub fn params(&self) -> &QuadraticParams {
        &self.params
    }

    /// Learn the reward of every segment of `segmentation` from `demos`.
    pub fn learn_rewards(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
    ) -> Result<LearnedRewards> {
        check_segmentation(demos, segmentation)?;
        let d = demos[0].dim();
        let mut segments = Vec::with_capacity(segmentation.len());
        for (j, region) in segmentation.regions.iter().enumerate() {
            let states = segment_states(demos, segmentation, j);
            let reward =
                quadratic_reward(&states, d, region.center(), self.params.ridge).map_err(|e| {
                    match e {
                        RewardError::Invalid(m) | RewardError::Numeric(m) => {
                            RewardError::segment(j, m)
                        }
                        other => other,
                    }
                })?;
            let scale = RewardScale::over_states(&reward, &states, d);
            segments.push(SegmentReward {
                region: region.clone(),
                reward,
                fit: None,
                scale,
                quality: None,
            });
        }
        LearnedRewards::new("quadratic", columns_of(demos, segmentation), segments)
    }
}

/// Check that `segmentation` belongs to `demos` and has at least one region.
pub(crate) fn check_segmentation(
    demos: &[&dyn Demonstration],
    segmentation: &Segmentation,
) -> Result<()> {
    if demos.is_empty() {
        return Err(RewardError::Invalid("no demonstration given".into()));
    }
    segmentation.check_against(demos)?;
    if segmentation.is_empty() {
        return Err(RewardError::Invalid(
            "the segmentation has no regions: there is no segment to learn a reward for".into(),
        ));
    }
    Ok(())
}

/// The states of segment `j`, pooled over the demonstrations (row-major).
pub(crate) fn segment_states(
    demos: &[&dyn Demonstration],
    segmentation: &Segmentation,
    j: usize,
) -> Vec<f64> {
    let mut states = Vec::new();
    for (i, demo) in demos.iter().enumerate() {
        for t in segmentation.segment_ranges(i)[j].clone() {
            states.extend_from_slice(demo.state(t));
        }
    }
    states
}

pub(crate) fn columns_of(demos: &[&dyn Demonstration], segmentation: &Segmentation) -> Vec<String> {
    if segmentation.columns.len() == demos[0].dim() {
        segmentation.columns.clone()
    } else {
        demos[0].columns().map(|c| c.to_vec()).unwrap_or_default()
    }
}

impl RewardLearner for QuadraticLearner {
    fn learn(
        &self,
        demos: &[&dyn Demonstration],
        segmentation: &Segmentation,
        _model: Option<&dyn Model>,
    ) -> swirl_core::Result<Option<Box<dyn RewardSeq>>> {
        Ok(Some(Box::new(self.learn_rewards(demos, segmentation)?)))
    }
}

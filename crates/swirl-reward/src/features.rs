//! Feature maps of observations, shared by the MaxEnt learner (on the
//! states of a tabular model) and by the learned reward (on continuous
//! observations), so a linear reward learned on a grid is evaluated on the
//! real observations through exactly the same features.
use serde::{Deserialize, Serialize};

use crate::error::{Result, RewardError};

/// A map from an observation `x ∈ ℝᵈ` to features `f(x) ∈ ℝᵏ`.
///
/// Every map first standardizes the observation, `z_j = (x_j − c_j)/σ_j`,
/// with the centre `c` and scale `σ` stored in the map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FeatureMap {
    /// `f(x) = z` (`k = d`). A linear reward in `z` is a constant push in
    /// one direction: it cannot say "stop at this point".
    Linear {
        /// Centre `c`.
        center: Vec<f64>,
        /// Scale `σ` (positive).
        scale: Vec<f64>,
    },
    /// `f(x) = [z₁..z_d, z₁²..z_d²]` (`k = 2d`). The linear reward
    /// `Σ_j θ_j z_j + θ_{d+j} z_j²` with `θ_{d+j} < 0` is an axis-aligned
    /// concave bowl with its top at `z_j = −θ_j / (2θ_{d+j})`: it can express
    /// "go to this sub-goal".
    Quadratic {
        /// Centre `c`.
        center: Vec<f64>,
        /// Scale `σ` (positive).
        scale: Vec<f64>,
        /// Angle components (radians): their two features are
        /// `(sin x_j, cos x_j)` instead of `(z_j, z_j²)`, so the reward
        /// `a sin x_j + b cos x_j` peaks at one angle and is continuous
        /// across ±π.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        angles: Vec<usize>,
    },
    /// One segment's goal: `f = [−(x − μ)ᵀ P (x − μ), z₁..z_d]` (`k = d + 1`),
    /// μ the centre of the segment's region and `P = (Q + λI)⁻¹` the
    /// precision of the segment's states (the model-free reward's), angle
    /// differences wrapped. The reward `θ₀ f₀ + Σ θ_j z_j` is a concave
    /// bowl in the full vector whenever `θ₀ > 0`, the linear terms moving
    /// its peak away from μ.
    Goal {
        /// Target μ.
        mean: Vec<f64>,
        /// Precision `P` (symmetric positive definite), one row per component.
        precision: Vec<Vec<f64>>,
        /// Centre `c` of the linear terms' standardization.
        center: Vec<f64>,
        /// Scale `σ` of the linear terms' standardization.
        scale: Vec<f64>,
        /// Angle components (wrapped differences to μ).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        angles: Vec<usize>,
    },
    /// Gaussian radial basis functions `f_i(x) = exp(−½‖z − zᵢ‖²/w²)` on
    /// centres `zᵢ` given in standardized coordinates.
    Rbf {
        /// Centre `c` of the standardization.
        center: Vec<f64>,
        /// Scale `σ` of the standardization.
        scale: Vec<f64>,
        /// RBF centres (standardized coordinates), one row each.
        centers: Vec<Vec<f64>>,
        /// RBF width `w` (standardized units).
        width: f64,
        /// Angle components: their difference to a centre is wrapped into
        /// `[−π, π)` before standardizing.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        angles: Vec<usize>,
    },
}

impl FeatureMap {
    /// The goal map of one segment: `f = [−(x − μ)ᵀ P (x − μ), z₁..z_d]`
    /// (`k = d + 1`), standardized by `center`/`scale`.
    pub fn goal(
        mean: Vec<f64>,
        precision: Vec<Vec<f64>>,
        center: Vec<f64>,
        scale: Vec<f64>,
        angles: Vec<usize>,
    ) -> Result<FeatureMap> {
        let m = FeatureMap::Goal {
            mean,
            precision,
            center,
            scale,
            angles,
        };
        m.validate()?;
        Ok(m)
    }
}

/// `x` wrapped into `[−π, π)`.
fn wrap(x: f64) -> f64 {
    use std::f64::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl FeatureMap {
    /// Observation dimension `d`.
    pub fn input_dim(&self) -> usize {
        match self {
            FeatureMap::Linear { center, .. }
            | FeatureMap::Quadratic { center, .. }
            | FeatureMap::Rbf { center, .. }
            | FeatureMap::Goal { center, .. } => center.len(),
        }
    }

    /// Number of features `k`.
    pub fn len(&self) -> usize {
        match self {
            FeatureMap::Linear { center, .. } => center.len(),
            FeatureMap::Quadratic { center, .. } => 2 * center.len(),
            FeatureMap::Rbf { centers, .. } => centers.len(),
            FeatureMap::Goal { center, .. } => center.len() + 1,
        }
    }

    /// Whether the map has no feature.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Check shapes and values.
    pub fn validate(&self) -> Result<()> {
        let (center, scale) = match self {
            FeatureMap::Linear { center, scale }
            | FeatureMap::Quadratic { center, scale, .. }
            | FeatureMap::Rbf { center, scale, .. }
            | FeatureMap::Goal { center, scale, .. } => (center, scale),
        };
        if center.is_empty() || center.len() != scale.len() {
            return Err(RewardError::Invalid(
                "feature map centre and scale must be non-empty and of equal length".into(),
            ));
        }
        if center.iter().any(|v| !v.is_finite())
            || scale.iter().any(|v| !(*v > 0.0) || !v.is_finite())
        {
            return Err(RewardError::Invalid(
                "feature map centre must be finite and its scale positive".into(),
            ));
        }
        if let FeatureMap::Goal {
            mean, precision, ..
        } = self
        {
            let d = center.len();
            if mean.len() != d || precision.len() != d || precision.iter().any(|r| r.len() != d) {
                return Err(RewardError::Invalid(
                    "a goal feature map needs a mean and a square precision of the observation dimension".into(),
                ));
            }
            let flat: Vec<f64> = precision.iter().flatten().copied().collect();
            if mean.iter().chain(&flat).any(|v| !v.is_finite())
                || swirl_core::linalg::Cholesky::new(&flat, d).is_err()
            {
                return Err(RewardError::Invalid(
                    "a goal feature map's mean must be finite and its precision positive definite"
                        .into(),
                ));
            }
        }
        if let FeatureMap::Quadratic { angles, .. }
        | FeatureMap::Rbf { angles, .. }
        | FeatureMap::Goal { angles, .. } = self
            && angles.iter().any(|&j| j >= center.len())
        {
            return Err(RewardError::Invalid(
                "a feature map's angle component is out of range".into(),
            ));
        }
        if let FeatureMap::Rbf { centers, width, .. } = self {
            if centers.is_empty()
                || centers
                    .iter()
                    .any(|c| c.len() != center.len() || c.iter().any(|v| !v.is_finite()))
            {
                return Err(RewardError::Invalid(
                    "RBF centres must be non-empty rows of the observation dimension".into(),
                ));
            }
            if !(*width > 0.0) || !width.is_finite() {
                return Err(RewardError::Invalid("RBF width must be positive".into()));
            }
        }
        Ok(())
    }

    /// Write `f(x)` into `out` (resized to [`len`](Self::len)).
    pub fn eval_into(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        match self {
            FeatureMap::Linear { center, scale } => {
                out.extend(
                    x.iter()
                        .zip(center)
                        .zip(scale)
                        .map(|((x, c), s)| (x - c) / s),
                );
            }
            FeatureMap::Quadratic {
                center,
                scale,
                angles,
            } => {
                out.extend(
                    x.iter()
                        .zip(center)
                        .zip(scale)
                        .map(|((x, c), s)| (x - c) / s),
                );
                let d = out.len();
                for j in 0..d {
                    let z = out[j];
                    out.push(z * z);
                }
                for &j in angles {
                    out[j] = x[j].sin();
                    out[d + j] = x[j].cos();
                }
            }
            FeatureMap::Goal {
                mean,
                precision,
                center,
                scale,
                angles,
            } => {
                out.push(-goal_distance(x, mean, precision, angles));
                out.extend(
                    x.iter()
                        .zip(center)
                        .zip(scale)
                        .map(|((x, c), s)| (x - c) / s),
                );
            }
            FeatureMap::Rbf {
                center,
                scale,
                centers,
                width,
                angles,
            } => {
                let inv = 0.5 / (width * width);
                for c in centers {
                    let d2 = rbf_d2(x, center, scale, c, angles);
                    out.push((-d2 * inv).exp());
                }
            }
        }
    }

    /// `f(x)`.
    pub fn eval(&self, x: &[f64]) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.len());
        self.eval_into(x, &mut v);
        v
    }

    /// `θᵀ f(x)` without allocating.
    pub fn dot(&self, theta: &[f64], x: &[f64]) -> f64 {
        match self {
            FeatureMap::Linear { center, scale } => x
                .iter()
                .zip(center)
                .zip(scale)
                .zip(theta)
                .map(|(((x, c), s), t)| t * (x - c) / s)
                .sum(),
            FeatureMap::Quadratic {
                center,
                scale,
                angles,
            } => {
                let d = center.len();
                let mut r = 0.0;
                for j in 0..d.min(x.len()) {
                    if angles.contains(&j) {
                        r += theta[j] * x[j].sin() + theta[d + j] * x[j].cos();
                    } else {
                        let z = (x[j] - center[j]) / scale[j];
                        r += theta[j] * z + theta[d + j] * z * z;
                    }
                }
                r
            }
            FeatureMap::Rbf {
                center,
                scale,
                centers,
                width,
                angles,
            } => {
                let inv = 0.5 / (width * width);
                let mut r = 0.0;
                for (c, t) in centers.iter().zip(theta) {
                    r += t * (-rbf_d2(x, center, scale, c, angles) * inv).exp();
                }
                r
            }
            FeatureMap::Goal {
                mean,
                precision,
                center,
                scale,
                angles,
            } => {
                let mut r = -theta[0] * goal_distance(x, mean, precision, angles);
                for j in 0..center.len().min(x.len()) {
                    r += theta[j + 1] * (x[j] - center[j]) / scale[j];
                }
                r
            }
        }
    }
}

/// `(x − μ)ᵀ P (x − μ)`, angle differences wrapped (clamped at 0 against
/// round-off).
fn goal_distance(x: &[f64], mean: &[f64], precision: &[Vec<f64>], angles: &[usize]) -> f64 {
    let d = mean.len().min(x.len());
    let diff: Vec<f64> = (0..d)
        .map(|j| {
            let v = x[j] - mean[j];
            if angles.contains(&j) { wrap(v) } else { v }
        })
        .collect();
    let mut q = 0.0;
    for i in 0..d {
        for j in 0..d {
            q += diff[i] * precision[i][j] * diff[j];
        }
    }
    q.max(0.0)
}

/// Squared standardized distance from `x` to the RBF centre `c`
/// (standardized coordinates), angle differences wrapped.
fn rbf_d2(x: &[f64], center: &[f64], scale: &[f64], c: &[f64], angles: &[usize]) -> f64 {
    let mut d2 = 0.0;
    for j in 0..center.len().min(x.len()) {
        let z = if angles.contains(&j) {
            wrap(x[j] - (center[j] + scale[j] * c[j])) / scale[j]
        } else {
            (x[j] - center[j]) / scale[j] - c[j]
        };
        d2 += z * z;
    }
    d2
}

/// Which feature map the MaxEnt learner builds; the centre and scale of the
/// standardization are the mean and standard deviation of all the
/// demonstrations' observations (a constant column gets scale 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(Default)]
pub enum FeatureKind {
    /// [`FeatureMap::Linear`].
    Linear,
    /// [`FeatureMap::Quadratic`].
    Quadratic,
    /// [`FeatureMap::Goal`], one per segment (its region's centre and the
    /// precision of its states with ridge 1e-3, the model-free reward's);
    /// the default.
    #[default]
    Goal,
    /// [`FeatureMap::Rbf`] with `per_dim` centres per observation dimension
    /// on a regular grid over ±2 standard deviations, width = the grid
    /// spacing.
    Rbf {
        /// Centres per dimension (`≥ 2`); the map has `per_dim^d` features.
        per_dim: usize,
    },
}

/// Most RBF features a map may have.
pub const MAX_RBF_FEATURES: usize = 4096;

impl FeatureKind {
    /// Check the kind for observations of dimension `d`.
    pub fn validate(&self, d: usize) -> Result<()> {
        if let FeatureKind::Rbf { per_dim } = *self {
            if per_dim < 2 {
                return Err(RewardError::param("features.per_dim", "must be at least 2"));
            }
            let n = (per_dim as f64).powi(d as i32);
            if n > MAX_RBF_FEATURES as f64 {
                return Err(RewardError::param(
                    "features.per_dim",
                    format!("{per_dim}^{d} RBF features exceed the limit {MAX_RBF_FEATURES}"),
                ));
            }
        }
        Ok(())
    }

    /// Build the map standardized on the row-major observations `rows`
    /// (dimension `d`, at least one row).
    pub fn build(&self, rows: &[f64], d: usize) -> Result<FeatureMap> {
        self.build_with(rows, d, &[])
    }

    /// [`build`](Self::build) with the observation components `angles`
    /// read as angles (radians): (sin, cos) features in the quadratic map,
    /// wrapped differences in the RBF map; ignored by the linear map.
    pub fn build_with(&self, rows: &[f64], d: usize, angles: &[usize]) -> Result<FeatureMap> {
        self.validate(d)?;
        if d == 0 || rows.is_empty() || !rows.len().is_multiple_of(d) {
            return Err(RewardError::Invalid(
                "no observations to standardize the features on".into(),
            ));
        }
        let center = swirl_core::stats::mean(rows, d);
        let cov = swirl_core::stats::covariance(rows, d);
        let scale: Vec<f64> = (0..d)
            .map(|j| {
                let s = cov[j * d + j].sqrt();
                if s > 1e-9 * (1.0 + center[j].abs()) {
                    s
                } else {
                    1.0
                }
            })
            .collect();
        let map = match *self {
            FeatureKind::Linear => FeatureMap::Linear { center, scale },
            FeatureKind::Goal => {
                return Err(RewardError::Invalid(
                    "the goal feature map is built per segment (FeatureMap::goal)".into(),
                ));
            }
            FeatureKind::Quadratic => FeatureMap::Quadratic {
                center,
                scale,
                angles: angles.to_vec(),
            },
            FeatureKind::Rbf { per_dim } => {
                let ticks: Vec<f64> = (0..per_dim)
                    .map(|i| -2.0 + 4.0 * i as f64 / (per_dim - 1) as f64)
                    .collect();
                let n = per_dim.pow(d as u32);
                let centers = (0..n)
                    .map(|mut i| {
                        (0..d)
                            .map(|_| {
                                let t = ticks[i % per_dim];
                                i /= per_dim;
                                t
                            })
                            .collect()
                    })
                    .collect();
                FeatureMap::Rbf {
                    center,
                    scale,
                    centers,
                    width: 4.0 / (per_dim - 1) as f64,
                    angles: angles.to_vec(),
                }
            }
        };
        map.validate()?;
        Ok(map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_matches_eval() {
        let rows = [0.0, 1.0, 2.0, 5.0, 4.0, 3.0];
        for kind in [
            FeatureKind::Linear,
            FeatureKind::Quadratic,
            FeatureKind::Rbf { per_dim: 3 },
        ] {
            let m = kind.build(&rows, 2).unwrap();
            let theta: Vec<f64> = (0..m.len()).map(|i| 0.3 * i as f64 - 0.7).collect();
            let x = [1.3, -0.4];
            let f = m.eval(&x);
            assert_eq!(f.len(), m.len());
            let want: f64 = f.iter().zip(&theta).map(|(a, b)| a * b).sum();
            assert!((m.dot(&theta, &x) - want).abs() < 1e-12, "{kind:?}");
        }
    }

    #[test]
    fn quadratic_bowl_peaks_at_its_target() {
        let m = FeatureMap::Quadratic {
            center: vec![1.0],
            scale: vec![2.0],
            angles: vec![],
        };
        // -(z - 0.5)^2 = -z^2 + z - 0.25 → θ = [1, -1]; peak at z = 0.5 → x = 2.
        let theta = [1.0, -1.0];
        assert!(m.dot(&theta, &[2.0]) > m.dot(&theta, &[1.9]));
        assert!(m.dot(&theta, &[2.0]) > m.dot(&theta, &[2.1]));
    }

    #[test]
    fn constant_column_gets_unit_scale() {
        let m = FeatureKind::Linear.build(&[3.0, 3.0, 3.0], 1).unwrap();
        assert_eq!(
            m,
            FeatureMap::Linear {
                center: vec![3.0],
                scale: vec![1.0]
            }
        );
        assert!(FeatureKind::Rbf { per_dim: 100 }.validate(3).is_err());
    }
}

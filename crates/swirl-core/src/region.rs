//! Transition regions: the sub-goals ρ₁..ρₖ of a sequential task.
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::linalg::Cholesky;
use crate::stats::chi2_quantile;

/// A sub-goal region ρ of feature space, optionally with a time interval.
///
/// Phase III advances the task stage when the current state lies in the
/// current segment's region; Phase II's model-free reward measures the
/// distance to its centre.
pub trait TransitionRegion: Send + Sync {
    /// Feature dimension.
    fn dim(&self) -> usize;
    /// The centre μ of the region.
    fn center(&self) -> &[f64];
    /// Squared distance of `x` from the centre in the region's own metric
    /// (for the default ellipsoid, the squared Mahalanobis distance).
    fn distance(&self, x: &[f64]) -> f64;
    /// Whether `x` lies in the region (ignoring time).
    fn contains(&self, x: &[f64]) -> bool;
    /// The time interval `[lo, hi]` of the region, when it has one.
    fn time_interval(&self) -> Option<(f64, f64)> {
        None
    }
    /// Whether `x` at time `t` lies in the region, time interval included.
    fn contains_at(&self, x: &[f64], t: usize) -> bool {
        self.contains(x)
            && self
                .time_interval()
                .is_none_or(|(lo, hi)| (t as f64) >= lo && (t as f64) <= hi)
    }
}

/// The default region: the ellipsoid `{x : (x−μ)ᵀ Σ⁻¹ (x−μ) ≤ τ}` of a
/// Gaussian fitted to a cluster of transition states, with the time
/// interval in which the demonstrations reached it.
///
/// Serialized as `{mean: [..], covariance: [[..]], time: [lo, hi], threshold: τ}`;
/// when `threshold` is absent it is the 95% chi-square quantile for the
/// dimension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RegionRecord", into = "RegionRecord")]
pub struct EllipsoidRegion {
    mean: Vec<f64>,
    covariance: Vec<f64>,
    time: [f64; 2],
    threshold: f64,
    chol: Cholesky,
}

/// Serialized shape of an [`EllipsoidRegion`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionRecord {
    /// Centre μ.
    pub mean: Vec<f64>,
    /// Covariance Σ, one row per feature.
    pub covariance: Vec<Vec<f64>>,
    /// Time interval `[lo, hi]` in steps.
    pub time: [f64; 2],
    /// Membership threshold τ on the squared Mahalanobis distance.
    #[serde(default)]
    pub threshold: Option<f64>,
}

impl TryFrom<RegionRecord> for EllipsoidRegion {
    type Error = Error;
    fn try_from(r: RegionRecord) -> Result<Self> {
        let d = r.mean.len();
        if r.covariance.len() != d || r.covariance.iter().any(|row| row.len() != d) {
            return Err(Error::Invalid(format!(
                "region covariance must be {d}×{d} to match its mean"
            )));
        }
        let cov: Vec<f64> = r.covariance.into_iter().flatten().collect();
        EllipsoidRegion::new(r.mean, cov, r.time, r.threshold)
    }
}

impl From<EllipsoidRegion> for RegionRecord {
    fn from(e: EllipsoidRegion) -> Self {
        let d = e.mean.len();
        RegionRecord {
            covariance: e
                .covariance
                .chunks_exact(d.max(1))
                .map(|r| r.to_vec())
                .collect(),
            mean: e.mean,
            time: e.time,
            threshold: Some(e.threshold),
        }
    }
}

/// Default membership probability of a region: the 95% ellipsoid.
pub const DEFAULT_REGION_PROBABILITY: f64 = 0.95;

impl EllipsoidRegion {
    /// Build a region from its mean, row-major covariance, time interval and
    /// threshold (default: the 95% chi-square quantile). The covariance must
    /// be symmetric positive definite: regularize it before.
    pub fn new(
        mean: Vec<f64>,
        covariance: Vec<f64>,
        time: [f64; 2],
        threshold: Option<f64>,
    ) -> Result<Self> {
        let d = mean.len();
        if d == 0 {
            return Err(Error::Invalid(
                "a region needs at least one dimension".into(),
            ));
        }
        if mean
            .iter()
            .chain(&covariance)
            .chain(&time)
            .any(|v| !v.is_finite())
        {
            return Err(Error::Invalid(
                "region has a non-finite mean, covariance or time".into(),
            ));
        }
        if time[0] > time[1] {
            return Err(Error::Invalid(format!(
                "region time interval [{}, {}] is reversed",
                time[0], time[1]
            )));
        }
        for i in 0..d {
            for j in 0..i {
                let (a, b) = (covariance[i * d + j], covariance[j * d + i]);
                if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                    return Err(Error::Invalid("region covariance is not symmetric".into()));
                }
            }
        }
        let chol = Cholesky::new(&covariance, d)
            .map_err(|_| Error::Numeric("region covariance is not positive definite".into()))?;
        let threshold = threshold.unwrap_or_else(|| chi2_quantile(DEFAULT_REGION_PROBABILITY, d));
        if !(threshold > 0.0) || !threshold.is_finite() {
            return Err(Error::Invalid(format!(
                "region threshold must be positive, got {threshold}"
            )));
        }
        Ok(EllipsoidRegion {
            mean,
            covariance,
            time,
            threshold,
            chol,
        })
    }

    /// The marginal of this (Gaussian) region on the columns `idx`: the
    /// sub-vector of the mean and the sub-block of the covariance (exact for
    /// Gaussians), the same time interval, and the threshold that keeps the
    /// region's probability (the chi-square quantile, in the smaller
    /// dimension, of the probability the current threshold holds). Fails
    /// when an index is out of range or `idx` is empty.
    pub fn marginal(&self, idx: &[usize]) -> Result<EllipsoidRegion> {
        let d = self.mean.len();
        if let Some(&bad) = idx.iter().find(|&&i| i >= d) {
            return Err(Error::Invalid(format!(
                "column {bad} is out of range for a region of dimension {d}"
            )));
        }
        let mean = idx.iter().map(|&i| self.mean[i]).collect();
        let mut cov = Vec::with_capacity(idx.len() * idx.len());
        for &i in idx {
            for &j in idx {
                cov.push(self.covariance[i * d + j]);
            }
        }
        let p = crate::stats::gamma_p(d as f64 / 2.0, self.threshold / 2.0).clamp(1e-9, 1.0 - 1e-9);
        let threshold = chi2_quantile(p, idx.len());
        EllipsoidRegion::new(mean, cov, self.time, Some(threshold))
    }

    /// Row-major covariance.
    pub fn covariance(&self) -> &[f64] {
        &self.covariance
    }
    /// Time interval `[lo, hi]`.
    pub fn time(&self) -> [f64; 2] {
        self.time
    }
    /// Membership threshold τ.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }
    /// The Cholesky factor of the covariance.
    pub fn cholesky(&self) -> &Cholesky {
        &self.chol
    }
}

impl TransitionRegion for EllipsoidRegion {
    fn dim(&self) -> usize {
        self.mean.len()
    }
    fn center(&self) -> &[f64] {
        &self.mean
    }
    fn distance(&self, x: &[f64]) -> f64 {
        // Stack buffer for the usual small dimensions: this runs once per
        // learning step in Phase III.
        const STACK: usize = 16;
        let d = self.mean.len();
        if d <= STACK {
            let mut buf = [0.0; STACK];
            for i in 0..d {
                buf[i] = x[i] - self.mean[i];
            }
            self.chol.mahalanobis_sq_in_place(&mut buf[..d])
        } else {
            let mut diff: Vec<f64> = x.iter().zip(&self.mean).map(|(a, b)| a - b).collect();
            self.chol.mahalanobis_sq_in_place(&mut diff)
        }
    }
    fn contains(&self, x: &[f64]) -> bool {
        self.distance(x) <= self.threshold
    }
    fn time_interval(&self) -> Option<(f64, f64)> {
        Some((self.time[0], self.time[1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn membership_follows_mahalanobis_threshold() {
        let r = EllipsoidRegion::new(
            vec![1.0, 2.0],
            vec![4.0, 0.0, 0.0, 1.0],
            [3.0, 7.0],
            Some(1.0),
        )
        .unwrap();
        assert!(r.contains(&[1.0, 2.0]));
        assert!(r.contains(&[2.9, 2.0])); // (1.9)²/4 < 1
        assert!(!r.contains(&[1.0, 3.1])); // 1.1² > 1
        assert!((r.distance(&[3.0, 2.0]) - 1.0).abs() < 1e-12);
        assert!(r.contains_at(&[1.0, 2.0], 5));
        assert!(!r.contains_at(&[1.0, 2.0], 8));
    }

    #[test]
    fn json_shape_is_the_documented_one() {
        let r = EllipsoidRegion::new(vec![0.0], vec![1.0], [0.0, 1.0], None).unwrap();
        let s = serde_json::to_string(&r).unwrap();
        assert!(
            s.starts_with("{\"mean\":[0.0],\"covariance\":[[1.0]],\"time\":[0.0,1.0]"),
            "{s}"
        );
        let back: EllipsoidRegion = serde_json::from_str(&s).unwrap();
        assert_eq!(back, r);
        assert!((r.threshold() - 3.841_458_820_694_124).abs() < 1e-8);
    }

    #[test]
    fn invalid_regions_are_rejected() {
        assert!(
            EllipsoidRegion::new(vec![0.0, 0.0], vec![1.0, 1.0, 1.0, 1.0], [0.0, 1.0], None)
                .is_err()
        );
        assert!(EllipsoidRegion::new(vec![0.0], vec![1.0], [2.0, 1.0], None).is_err());
        assert!(
            serde_json::from_str::<EllipsoidRegion>(
                "{\"mean\":[0.0],\"covariance\":[[1.0,0.0]],\"time\":[0,1]}"
            )
            .is_err()
        );
    }
}

//! Stage 10, the regions: a Gaussian per surviving cluster in the original
//! feature space (`region_probability`, `region_ridge`, `representative`),
//! in task order; [`representatives`] chooses the transitions each is made of.
pub(crate) mod representatives;

pub(crate) use representatives::{Draft, representatives};

use swirl_core::{Demonstration, EllipsoidRegion};

use crate::error::{Result, SegmentError};
use crate::pipeline::Context;
use crate::transitions::Transition;

/// The regions of the drafts, in their order: each the mean and the
/// regularized covariance of its representatives' states (or all its
/// members' with `representative` off), with a chi-square threshold and
/// the interval of their times.
pub(crate) fn build(
    cx: &Context<'_>,
    trans: &[Transition],
    drafts: &[Draft],
) -> Result<Vec<EllipsoidRegion>> {
    let (prm, p_all) = (cx.prm, cx.p_all);
    let (lens, off) = (&cx.lens, &cx.off);
    let demos = &swirl_core::as_dyn(&cx.demos);
    // The pooled mean and variance of every column (the covariances' ridge).
    let mut pooled_mean = vec![0.0; p_all];
    let mut pooled_var = vec![0.0; p_all];
    {
        let total: usize = lens.iter().sum();
        for d in demos {
            for t in 0..d.len() {
                for (j, v) in d.state(t).iter().enumerate() {
                    pooled_mean[j] += v / total as f64;
                }
            }
        }
        for d in demos {
            for t in 0..d.len() {
                for (j, v) in d.state(t).iter().enumerate() {
                    pooled_var[j] += (v - pooled_mean[j]).powi(2) / total as f64;
                }
            }
        }
    }
    // Regions in the original feature space.
    let chi = swirl_core::stats::chi2_quantile(prm.region_probability, p_all);
    let mut regions = Vec::with_capacity(drafts.len());
    for dr in drafts {
        let shapes: Vec<usize> = if prm.representative {
            dr.reps.iter().flatten().cloned().collect()
        } else {
            dr.members.clone()
        };
        let rows: Vec<f64> = shapes
            .iter()
            .flat_map(|&m| demos[trans[m].demo].state(trans[m].t).to_vec())
            .collect();
        let mean = swirl_core::stats::mean(&rows, p_all);
        let mut cov = swirl_core::stats::covariance(&rows, p_all);
        for j in 0..p_all {
            cov[j * p_all + j] += prm.region_ridge * pooled_var[j]
                + 1e-9 * (pooled_var[j] + pooled_mean[j].powi(2)).max(1e-12);
        }
        let times: Vec<f64> = shapes
            .iter()
            .map(|&m| (trans[m].t + off[trans[m].demo]) as f64)
            .collect();
        let lo = times.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = times.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let r = EllipsoidRegion::new(mean, cov, [lo, hi], Some(chi))
            .map_err(|e| SegmentError::Numeric(e.to_string()))?;
        regions.push(r);
    }
    Ok(regions)
}

//! Noise: the noise ratio and step-noise variance of the kept columns,
//! lattice detection, and the moving average that smooths high noise
//! ([`SegmentParams::denoise_ratio`]).
use serde_json::json;
use swirl_core::Demonstration;

use crate::geometry::row_dist2;
use crate::pipeline::Context;

/// The median of a χ²₁ variable.
pub(crate) const CHI2_1_MEDIAN: f64 = 0.454_936_423_119_572_8;

/// Whether every kept column of every demonstration is integer-valued
/// (lattice states, such as a grid world's cells): a moving average of
/// lattice moves is no denoising (`denoise_ratio`).
pub(crate) fn on_lattice(demos: &[&dyn Demonstration], kept: &[usize]) -> bool {
    demos.iter().all(|d| {
        (0..d.len()).all(|t| {
            let x = d.state(t);
            kept.iter().all(|&j| (x[j] - x[j].round()).abs() <= 1e-9)
        })
    })
}

/// The noise ratio `√q σ̂ / median ‖Δz‖` of the standardized kept columns
/// `z` (per demonstration, `q` per step): `σ̂²` from [`step_noise_variance`],
/// the median over every step of every demonstration. For steps that are
/// pure noise it is `√q / median‖ε/σ‖` (1.48 in one column, 1.20 in two),
/// near 0 without noise; 0 when nothing moves.
pub(crate) fn noise_ratio(z: &[Vec<f64>], q: usize) -> f64 {
    noise_stats(z, q).0
}

/// [`noise_ratio`] and [`step_noise_variance`] of `z`, the variance computed
/// once.
pub(crate) fn noise_stats(z: &[Vec<f64>], q: usize) -> (f64, f64) {
    let mut steps: Vec<f64> = Vec::new();
    for zd in z {
        let n = zd.len().checked_div(q).unwrap_or(0);
        for t in 1..n {
            steps.push(row_dist2(zd, q, t, &zd[(t - 1) * q..t * q]).sqrt());
        }
    }
    let s2 = step_noise_variance(z, q);
    if steps.is_empty() {
        return (0.0, s2);
    }
    let mid = steps.len() / 2;
    let (_, m, _) = steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let m = *m;
    (
        if m > 0.0 {
            (q as f64 * s2).sqrt() / m
        } else {
            0.0
        },
        s2,
    )
}

/// A centred moving average of `width` steps of each of the `q` columns of
/// `z` (one row of `q` per step); near the ends the window is cut to the
/// steps that exist.
pub(crate) fn moving_average(z: &[f64], q: usize, width: usize) -> Vec<f64> {
    let n = z.len().checked_div(q).unwrap_or(0);
    let h = width / 2;
    let mut out = vec![0.0; z.len()];
    for t in 0..n {
        let (a, b) = (t.saturating_sub(h), (t + h).min(n - 1));
        for j in 0..q {
            out[t * q + j] = (a..=b).map(|u| z[u * q + j]).sum::<f64>() / (b + 1 - a) as f64;
        }
    }
    out
}

/// A robust estimate of the per-step noise variance of the standardized
/// kept columns `z` (one row of `q` per step, per demonstration): for a step
/// noise `ε`, the second difference `Δ²z_t ≈ ε_t − ε_{t−1}` where the law
/// changes slowly, of variance `2σ²`, so `σ̂² = median((Δ²z)²) / (2 ·
/// 0.455)` over every demonstration and column. `0` without three steps.
pub(crate) fn step_noise_variance(z: &[Vec<f64>], q: usize) -> f64 {
    let mut d2: Vec<f64> = Vec::new();
    for zd in z {
        let n = zd.len().checked_div(q).unwrap_or(0);
        for t in 1..n.saturating_sub(1) {
            for j in 0..q {
                let v = zd[(t + 1) * q + j] - 2.0 * zd[t * q + j] + zd[(t - 1) * q + j];
                d2.push(v * v);
            }
        }
    }
    if d2.is_empty() {
        return 0.0;
    }
    let mid = d2.len() / 2;
    let (_, m, _) = d2.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m / (2.0 * CHI2_1_MEDIAN)
}

/// Stage 2b: the noise ratio of the kept columns (continuous states only,
/// when an option reads it) and, above `denoise_ratio`, the kept columns
/// smoothed by a moving average (`denoise_width`, `denoise_wide`);
/// diagnostics key `denoised`.
pub(crate) fn denoise(cx: &mut Context<'_>) {
    let prm = cx.prm;
    let q = cx.q;
    let cols = &cx.cols;
    // The noise ratio of the kept columns (continuous states only).
    let rho = (q > 0
        && !cx.lattice
        && (prm.denoise_ratio.is_some() || prm.merge_union_each_ratio.is_some()))
    .then(|| noise_ratio(&cols.z, q));
    if let (Some(r0), Some(rho)) = (prm.denoise_ratio, rho)
        && rho > r0
    {
        let width = match prm.denoise_wide {
            Some((r1, w1)) if rho > r1 => w1,
            _ => prm.denoise_width,
        };
        cx.diag.insert(
            "denoised".into(),
            json!({"noise_ratio": rho, "width": width}),
        );
        cx.smoothed = Some(cols.z.iter().map(|z| moving_average(z, q, width)).collect());
    }
    cx.rho = rho;
}

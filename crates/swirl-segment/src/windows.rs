//! Stages 3 to 5, windows and their clustering: the window features
//! ([`SegmentParams::window`], [`SegmentParams::anchor`],
//! [`SegmentParams::representation`]), the optional kernel PCA
//! ([`SegmentParams::kernel`]) and the window DP-GMM.
use serde_json::json;

use crate::dpgmm::{CovarianceType, DpGmm, DpGmmParams};
use crate::error::Result;
use crate::kpca;
use crate::params::{Kernel, Representation, WindowAnchor};
use crate::pipeline::{Context, TscSegmenter};

impl TscSegmenter {
    /// Window offsets `(left, right)`: the window of `t` covers `t−left ..= t+right`.
    pub(crate) fn offsets(&self) -> (usize, usize) {
        let w = self.params.window;
        match self.params.anchor {
            WindowAnchor::End => (w - 1, 0),
            WindowAnchor::Centre => ((w - 1) / 2, w / 2),
        }
    }

    pub(crate) fn features(&self, z: &[Vec<f64>], q: usize, lens: &[usize]) -> (Vec<f64>, usize) {
        let w = self.params.window;
        let (left, right) = self.offsets();
        let dim = q * w;
        // Pooled std of one-step differences, per column.
        let mut dsd = vec![1.0; q];
        if self.params.standardize && self.params.representation == Representation::Differences {
            let mut s = vec![0.0; q];
            let mut s2 = vec![0.0; q];
            let mut n = 0.0;
            for (zd, &len) in z.iter().zip(lens) {
                for t in 1..len {
                    for j in 0..q {
                        let v = zd[t * q + j] - zd[(t - 1) * q + j];
                        s[j] += v;
                        s2[j] += v * v;
                    }
                    n += 1.0;
                }
            }
            for j in 0..q {
                let m = s[j] / n;
                let v = (s2[j] / n - m * m).max(0.0).sqrt();
                dsd[j] = if v > 1e-12 { v } else { 1.0 };
            }
        }
        let mut f = Vec::new();
        for (zd, &len) in z.iter().zip(lens) {
            for t in left..len - right {
                let s = t - left;
                let e = t + right;
                match self.params.representation {
                    Representation::Stacked => {
                        for u in s..=e {
                            f.extend_from_slice(&zd[u * q..(u + 1) * q]);
                        }
                    }
                    Representation::Differences => {
                        f.extend_from_slice(&zd[t * q..(t + 1) * q]);
                        for u in s + 1..=e {
                            for j in 0..q {
                                f.push((zd[u * q + j] - zd[(u - 1) * q + j]) / dsd[j]);
                            }
                        }
                    }
                }
            }
        }
        (f, dim)
    }

    pub(crate) fn dpgmm(
        &self,
        truncation: usize,
        cov: CovarianceType,
        dof: Option<f64>,
        tag: u64,
    ) -> Result<DpGmm> {
        self.dpgmm_with(truncation, cov, dof, tag, None, 1.0)
    }

    pub(crate) fn dpgmm_with(
        &self,
        truncation: usize,
        cov: CovarianceType,
        dof: Option<f64>,
        tag: u64,
        prior_variance: Option<f64>,
        mean_precision: f64,
    ) -> Result<DpGmm> {
        let p = &self.params;
        let leader_radius = match (prior_variance, p.transition_leader_init) {
            (Some(v), Some(f)) => Some(f * v.sqrt()),
            _ => None,
        };
        DpGmm::new(DpGmmParams {
            leader_radius,
            prior_variance,
            mean_precision,
            truncation,
            concentration: p.concentration,
            estimate_concentration: p.estimate_concentration,
            concentration_shape: p.concentration_shape,
            concentration_rate: p.concentration_rate,
            dof,
            covariance: cov,
            tol: p.tol,
            max_iter: p.max_iter,
            seed: swirl_core::seed::derive(p.seed, tag),
            ..Default::default()
        })
    }
}

/// Stages 3 to 5: the window features, the kernel PCA (diagnostics key
/// `kpca`) and the window DP-GMM (`window_dpgmm`); returns each
/// demonstration's window labels (window index `i` ↔ time `t = i + left`).
pub(crate) fn cluster(cx: &mut Context<'_>) -> Result<Vec<Vec<usize>>> {
    let (seg, prm, q, n_demos) = (cx.seg, cx.prm, cx.q, cx.n_demos);
    let (left, right) = (cx.left, cx.right);
    let (cols, zf, lens) = (&cx.cols, cx.zf(), &cx.lens);
    let mut diag = serde_json::Map::new();
    let mut warnings = Vec::new();
    // Per-demo window labels (window index i ↔ time t = i + left).
    let mut labels: Vec<Vec<usize>> = Vec::with_capacity(n_demos);
    if q == 0 {
        warnings.push(
            "no informative column: only the ends of the demonstrations are transitions".into(),
        );
        for &len in lens {
            labels.push(vec![0; len - left - right]);
        }
    } else {
        let (mut feats, mut fdim) =
            seg.features(if prm.denoise_features { zf } else { &cols.z }, q, lens);
        if let Kernel::Rbf { gamma } = prm.kernel {
            let e = kpca::embed(
                &feats,
                fdim,
                &kpca::KpcaParams {
                    gamma,
                    components: prm.kpca_components.unwrap_or(fdim),
                    exact_max: prm.kpca_exact_max,
                    landmarks: prm.kpca_landmarks,
                    seed: swirl_core::seed::derive_str(prm.seed, "kpca"),
                },
            )?;
            diag.insert(
                "kpca".into(),
                json!({"method": e.method, "gamma": e.gamma, "components": e.components, "eigenvalues": e.eigenvalues}),
            );
            feats = e.data;
            fdim = e.components;
        }
        let gm = seg.dpgmm(
            prm.truncation,
            CovarianceType::Full,
            Some(prm.dof.value(fdim)),
            1,
        )?;
        let fit = gm.fit(&feats, fdim)?;
        let flat = if prm.weight_mass < 1.0 {
            fit.labels_within_mass(prm.weight_mass)
        } else {
            fit.labels.clone()
        };
        diag.insert(
            "window_dpgmm".into(),
            json!({
                "windows": fit.labels.len(),
                "feature_dim": fdim,
                "effective_components": fit.effective_components,
                "iterations": fit.elbo.len() - 1,
                "converged": fit.converged,
                "concentration": fit.concentration,
                "elbo": fit.elbo.last(),
            }),
        );
        let mut off = 0;
        for &len in lens {
            let nw = len - left - right;
            labels.push(flat[off..off + nw].to_vec());
            off += nw;
        }
    }
    cx.diag.append(&mut diag);
    cx.warnings.append(&mut warnings);
    Ok(labels)
}

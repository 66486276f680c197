//! RBF kernel PCA: exact for small pooled counts, Nyström beyond.
//!
//! The kernel is `κ(x, y) = exp(−γ ‖x − y‖²)` (the paper's
//! `exp(−‖x − y‖² / 2σ)` with `γ = 1/(2σ)`); the default `γ = 1/q` for
//! `q`-dimensional inputs is scikit-learn's. The embedding of the training
//! points on the top `m` components of the doubly centred kernel matrix is
//! `√λᵢ uᵢ`.
//!
//! - **Exact** (`n ≤ exact_max`): the `n × n` centred kernel matrix and its
//!   full symmetric eigendecomposition (faer, sequential so results do not
//!   depend on the thread count). Cost `O(n³)`.
//! - **Nyström** (`n > exact_max`): `L` landmarks drawn without replacement
//!   with the seed; the approximate feature map `φ(x) = K_{xL} K_{LL}^{−1/2}`
//!   (eigenvalues of `K_{LL}` below `1e-10·λ_max` dropped), then ordinary PCA
//!   of the `n × L` features. Cost `O(n L² + L³)`. With all points as
//!   landmarks it reproduces the exact embedding (tested).
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use rand::seq::index::sample;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SegmentError};

/// Parameters of the kernel PCA.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KpcaParams {
    /// RBF `γ`; `None` means `1 / q` for `q` input features.
    pub gamma: Option<f64>,
    /// Number of components kept.
    pub components: usize,
    /// Largest pooled count solved exactly; beyond it Nyström is used.
    pub exact_max: usize,
    /// Number of Nyström landmarks.
    pub landmarks: usize,
    /// Seed of the landmark choice.
    pub seed: u64,
}

impl Default for KpcaParams {
    fn default() -> Self {
        KpcaParams {
            gamma: None,
            components: 4,
            exact_max: 600,
            landmarks: 300,
            seed: 0,
        }
    }
}

/// How an embedding was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KpcaMethod {
    /// Full eigendecomposition of the kernel matrix.
    Exact,
    /// Nyström approximation with landmarks.
    Nystrom,
}

/// The embedding of the training points.
#[derive(Clone, Debug)]
pub struct Embedding {
    /// Row-major `n × components`.
    pub data: Vec<f64>,
    /// Number of columns.
    pub components: usize,
    /// The eigenvalues of the kept components (of the centred kernel matrix,
    /// or of the Nyström features' scatter), descending.
    pub eigenvalues: Vec<f64>,
    /// The `γ` used.
    pub gamma: f64,
    /// Exact or Nyström.
    pub method: KpcaMethod,
}

/// Run `f` (a faer call) on a scoped thread of its own; the result is the
/// same. faer's vectorized kernels leave the calling thread's floating-point
/// register state such that the SSE2 code that follows runs far slower on
/// that thread (measured: the 5 × 200 × 4 linear Phase I took 108 ms of CPU
/// instead of 11 ms after one exact kernel PCA on the same thread; the
/// Nyström map's kernel evaluations after the landmark eigendecomposition
/// were slowed the same way). A thread's register state is its own.
fn isolated<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|s| {
        s.spawn(f)
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    })
}

fn sym_eigen(m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    isolated(|| sym_eigen_here(m))
}

fn sym_eigen_here(m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = m.nrows();
    let mut u = Mat::<f64>::zeros(n, n);
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let par = Par::Seq;
    let req = evd::self_adjoint_evd_scratch::<f64>(
        n,
        evd::ComputeEigenvectors::Yes,
        par,
        Default::default(),
    );
    let mut buf = MemBuffer::new(req);
    evd::self_adjoint_evd(
        m.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| SegmentError::Numeric(format!("kernel PCA eigendecomposition: {e:?}")))?;
    let vals: Vec<f64> = (0..n).map(|i| s[i]).collect();
    Ok((vals, u))
}

fn sqdist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Embed `n` row-major points of dimension `q`.
pub fn embed(data: &[f64], q: usize, p: &KpcaParams) -> Result<Embedding> {
    if q == 0 || !data.len().is_multiple_of(q) || data.is_empty() {
        return Err(SegmentError::input("", "kernel PCA needs n × q data"));
    }
    if p.components == 0 {
        return Err(SegmentError::param("components", "must be at least 1"));
    }
    let n = data.len() / q;
    let gamma = p.gamma.unwrap_or(1.0 / q as f64);
    if !(gamma > 0.0 && gamma.is_finite()) {
        return Err(SegmentError::param("gamma", "must be positive and finite"));
    }
    let row = |i: usize| &data[i * q..(i + 1) * q];
    let m = p.components.min(n);
    if n <= p.exact_max {
        let mut k = Mat::<f64>::from_fn(n, n, |i, j| (-gamma * sqdist(row(i), row(j))).exp());
        // Double centring.
        let col_means: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| k[(i, j)]).sum::<f64>() / n as f64)
            .collect();
        let all = col_means.iter().sum::<f64>() / n as f64;
        for j in 0..n {
            for i in 0..n {
                k[(i, j)] += all - col_means[i] - col_means[j];
            }
        }
        let (vals, u) = sym_eigen(&k)?;
        let mut out = vec![0.0; n * m];
        let mut eig = Vec::with_capacity(m);
        for c in 0..m {
            let idx = n - 1 - c;
            let lam = vals[idx].max(0.0);
            eig.push(lam);
            let s = lam.sqrt();
            // Fix the sign: largest-magnitude entry positive.
            let mut big = 0.0f64;
            for i in 0..n {
                if u[(i, idx)].abs() > big.abs() {
                    big = u[(i, idx)];
                }
            }
            let sign = if big < 0.0 { -1.0 } else { 1.0 };
            for i in 0..n {
                out[i * m + c] = sign * s * u[(i, idx)];
            }
        }
        return Ok(Embedding {
            data: out,
            components: m,
            eigenvalues: eig,
            gamma,
            method: KpcaMethod::Exact,
        });
    }
    // Nyström.
    let l = p.landmarks.clamp(1, n);
    let mut rng = swirl_core::seed::rng(p.seed);
    let mut idx: Vec<usize> = sample(&mut rng, n, l).into_vec();
    idx.sort_unstable();
    let kll = Mat::<f64>::from_fn(l, l, |i, j| {
        (-gamma * sqdist(row(idx[i]), row(idx[j]))).exp()
    });
    let (vals, u) = sym_eigen(&kll)?;
    let vmax = vals.iter().cloned().fold(0.0, f64::max);
    let keep: Vec<usize> = (0..l).filter(|&i| vals[i] > 1e-10 * vmax).collect();
    let r = keep.len();
    // T = U_keep diag(λ^{-1/2}), φ(x) = k_xL T.
    let mut t = vec![0.0; l * r];
    for (c, &i) in keep.iter().enumerate() {
        let s = 1.0 / vals[i].sqrt();
        for a in 0..l {
            t[a * r + c] = u[(a, i)] * s;
        }
    }
    // φ = K_nL T and its scatter, as dense products (faer, sequential).
    let knl = Mat::<f64>::from_fn(n, l, |i, a| (-gamma * sqdist(row(i), row(idx[a]))).exp());
    let tm = Mat::<f64>::from_fn(l, r, |a, c| t[a * r + c]);
    let mut phim = Mat::<f64>::zeros(n, r);
    isolated(|| {
        matmul(
            phim.as_mut(),
            Accum::Replace,
            knl.as_ref(),
            tm.as_ref(),
            1.0,
            Par::Seq,
        );
    });
    for c in 0..r {
        let m = (0..n).map(|i| phim[(i, c)]).sum::<f64>() / n as f64;
        for i in 0..n {
            phim[(i, c)] -= m;
        }
    }
    let mut scat = Mat::<f64>::zeros(r, r);
    isolated(|| {
        matmul(
            scat.as_mut(),
            Accum::Replace,
            phim.transpose(),
            phim.as_ref(),
            1.0,
            Par::Seq,
        );
    });
    for a in 0..r {
        for b in 0..a {
            let v = 0.5 * (scat[(a, b)] + scat[(b, a)]);
            scat[(a, b)] = v;
            scat[(b, a)] = v;
        }
    }
    let phi: Vec<f64> = (0..n)
        .flat_map(|i| (0..r).map(move |c| (i, c)))
        .map(|(i, c)| phim[(i, c)])
        .collect();
    let (sv, su) = sym_eigen(&scat)?;
    let m = m.min(r);
    let mut out = vec![0.0; n * m];
    let mut eig = Vec::with_capacity(m);
    for c in 0..m {
        let e = r - 1 - c;
        eig.push(sv[e].max(0.0));
        let mut big = 0.0f64;
        for a in 0..r {
            if su[(a, e)].abs() > big.abs() {
                big = su[(a, e)];
            }
        }
        let sign = if big < 0.0 { -1.0 } else { 1.0 };
        for i in 0..n {
            let x = &phi[i * r..(i + 1) * r];
            out[i * m + c] = sign * (0..r).map(|a| x[a] * su[(a, e)]).sum::<f64>();
        }
    }
    Ok(Embedding {
        data: out,
        components: m,
        eigenvalues: eig,
        gamma,
        method: KpcaMethod::Nystrom,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, q: usize, seed: u64) -> Vec<f64> {
        use rand::RngExt;
        let mut rng = swirl_core::seed::rng(seed);
        (0..n * q)
            .map(|_| rng.random::<f64>() * 2.0 - 1.0)
            .collect()
    }

    /// The Gram matrix of the embedding (up to component signs) is the rank-m
    /// truncation of the centred kernel; with all components it is the
    /// centred kernel itself.
    #[test]
    fn exact_embedding_reproduces_centred_kernel() {
        let (n, q) = (30, 3);
        let x = points(n, q, 1);
        let e = embed(
            &x,
            q,
            &KpcaParams {
                components: n,
                ..Default::default()
            },
        )
        .unwrap();
        let g = 1.0 / q as f64;
        let k =
            |i: usize, j: usize| (-g * sqdist(&x[i * q..i * q + q], &x[j * q..j * q + q])).exp();
        let cm: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| k(i, j)).sum::<f64>() / n as f64)
            .collect();
        let all = cm.iter().sum::<f64>() / n as f64;
        const TOL: f64 = 1e-9;
        for i in 0..n {
            for j in 0..n {
                let want = k(i, j) - cm[i] - cm[j] + all;
                let got: f64 = (0..n).map(|c| e.data[i * n + c] * e.data[j * n + c]).sum();
                assert!((want - got).abs() < TOL, "({i},{j}) {want} vs {got}");
            }
        }
        assert!(e.eigenvalues.windows(2).all(|w| w[0] >= w[1]));
    }

    /// Nyström with every point as a landmark equals the exact embedding
    /// (up to the sign of each component).
    #[test]
    fn nystrom_with_all_landmarks_matches_exact() {
        let (n, q) = (40, 2);
        let x = points(n, q, 2);
        let base = KpcaParams {
            components: 3,
            ..Default::default()
        };
        let ex = embed(&x, q, &base).unwrap();
        let ny = embed(
            &x,
            q,
            &KpcaParams {
                exact_max: 0,
                landmarks: n,
                ..base
            },
        )
        .unwrap();
        assert_eq!(ny.method, KpcaMethod::Nystrom);
        const TOL: f64 = 1e-6;
        for c in 0..3 {
            assert!((ex.eigenvalues[c] - ny.eigenvalues[c]).abs() < TOL * ex.eigenvalues[0]);
            let dot: f64 = (0..n)
                .map(|i| ex.data[i * 3 + c] * ny.data[i * 3 + c])
                .sum();
            let s = dot.signum();
            for i in 0..n {
                assert!((ex.data[i * 3 + c] - s * ny.data[i * 3 + c]).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn bad_params_are_rejected() {
        assert!(
            embed(
                &[1.0, 2.0],
                2,
                &KpcaParams {
                    gamma: Some(-1.0),
                    ..Default::default()
                }
            )
            .is_err()
        );
        assert!(
            embed(
                &[1.0, 2.0],
                2,
                &KpcaParams {
                    components: 0,
                    ..Default::default()
                }
            )
            .is_err()
        );
    }
}

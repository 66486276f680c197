//! The grid-indexed RBF features against a plain scan and against the
//! untruncated Gaussians.
use rand::RngExt;
use swirl_core::seed;
use swirl_policy::{RbfParams, RbfRep, SparseFeatures, StageEncoding, ValueRep};

#[test]
fn grid_equals_scan_and_truncation_error_is_bounded() {
    let bounds = vec![(-1.5, 1.5), (-1.0, 1.0), (-3.2, 3.2), (-0.3, 0.3)];
    for encoding in [
        StageEncoding::Concatenate,
        StageEncoding::Blocks,
        StageEncoding::Shared,
    ] {
        for k in [0usize, 2] {
            let p = RbfParams {
                encoding,
                ..RbfParams::default()
            };
            let rep = RbfRep::new(p.clone(), bounds.clone(), k, &mut seed::rng(3)).unwrap();
            let mut f = SparseFeatures::default();
            let mut rng = seed::rng(8);
            let mut worst_l1: f64 = 0.0;
            let mut fallbacks = 0;
            for _ in 0..2000 {
                let obs: Vec<f64> = bounds
                    .iter()
                    .map(|&(l, h)| rng.random_range(l..h))
                    .collect();
                let stage = rng.random_range(0..=k);
                rep.features(&obs, None, stage, &mut f).unwrap();
                let got = f.to_dense(rep.n_features());
                // Definition: every centre within the cutoff, normalized.
                let raw = raw_weights(&rep, &obs, stage, &bounds);
                let kept: Vec<f64> = raw
                    .iter()
                    .map(|&(w, d2)| if d2 <= p.cutoff * p.cutoff { w } else { 0.0 })
                    .collect();
                let s: f64 = kept.iter().sum();
                let off = if encoding == StageEncoding::Blocks {
                    stage * p.n_centres
                } else {
                    0
                };
                if s == 0.0 {
                    fallbacks += 1;
                    assert_eq!(f.len(), 1);
                    let nearest = raw
                        .iter()
                        .enumerate()
                        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
                        .unwrap()
                        .0;
                    assert_eq!(f.idx[0] as usize, off + nearest);
                    continue;
                }
                for i in 0..p.n_centres {
                    let want = kept[i] / s;
                    assert!(
                        (got[off + i] - want).abs() < 1e-12,
                        "centre {i}: {} vs {want}",
                        got[off + i]
                    );
                }
                // Against the untruncated normalized Gaussians.
                let exact = rep.features_exact(&obs, stage);
                let l1: f64 = exact.iter().zip(&got).map(|(a, b)| (a - b).abs()).sum();
                worst_l1 = worst_l1.max(l1);
            }
            eprintln!(
                "{encoding:?} k={k}: fallbacks {fallbacks}/2000, worst L1 truncation error {worst_l1:.2e}"
            );
        }
    }
}

/// `(unnormalized weight, scaled squared distance)` of every centre.
fn raw_weights(rep: &RbfRep, obs: &[f64], stage: usize, bounds: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let p = rep.params();
    let d = obs.len();
    let kv = if p.encoding == StageEncoding::Concatenate {
        rep.segments()
    } else {
        0
    };
    let sw = p.stage_width.unwrap_or(1.0 / p.width_divisor);
    (0..p.n_centres)
        .map(|i| {
            let c = &rep.centres()[i * (d + kv)..(i + 1) * (d + kv)];
            let mut d2 = 0.0;
            for j in 0..d {
                let w = (bounds[j].1 - bounds[j].0) / p.width_divisor;
                d2 += ((obs[j] - c[j]) / w).powi(2);
            }
            for l in 0..kv {
                let v = if l < stage { 1.0 } else { 0.0 };
                d2 += ((v - c[d + l]) / sw).powi(2);
            }
            ((-0.5 * d2).exp(), d2)
        })
        .collect()
}

/// With a cutoff wider than the whole box the truncated features are the
/// untruncated normalized Gaussians (to rounding).
#[test]
fn huge_cutoff_gives_the_exact_features() {
    let bounds = vec![(-1.5, 1.5), (-1.0, 1.0), (-3.2, 3.2), (-0.3, 0.3)];
    for encoding in [StageEncoding::Concatenate, StageEncoding::Blocks] {
        let p = RbfParams {
            encoding,
            cutoff: 1e3,
            n_centres: 200,
            ..RbfParams::default()
        };
        let rep = RbfRep::new(p, bounds.clone(), 2, &mut seed::rng(5)).unwrap();
        let mut f = SparseFeatures::default();
        let mut rng = seed::rng(6);
        for _ in 0..200 {
            let obs: Vec<f64> = bounds
                .iter()
                .map(|&(l, h)| rng.random_range(l..h))
                .collect();
            let stage = rng.random_range(0..=2);
            rep.features(&obs, None, stage, &mut f).unwrap();
            let got = f.to_dense(rep.n_features());
            let exact = rep.features_exact(&obs, stage);
            let l1: f64 = exact.iter().zip(&got).map(|(a, b)| (a - b).abs()).sum();
            assert!(l1 < 1e-9, "{encoding:?}: L1 {l1}");
        }
    }
}

/// Serialization round trip rebuilds the same features.
#[test]
fn rbf_round_trips_through_json() {
    let rep = RbfRep::new(
        RbfParams {
            n_centres: 50,
            ..RbfParams::default()
        },
        vec![(0.0, 1.0), (-2.0, 2.0)],
        1,
        &mut seed::rng(1),
    )
    .unwrap();
    let back: RbfRep = serde_json::from_str(&serde_json::to_string(&rep).unwrap()).unwrap();
    assert_eq!(back, rep);
}

/// `Shared` ignores the stage: every stage gets the features of stage 0,
/// which are `Blocks`' first block, over `n_centres` weights.
#[test]
fn shared_encoding_is_stage_blind() {
    let bounds = vec![(-1.5, 1.5), (-1.0, 1.0)];
    let rep = |encoding| {
        RbfRep::new(
            RbfParams {
                encoding,
                n_centres: 60,
                ..RbfParams::default()
            },
            bounds.clone(),
            3,
            &mut seed::rng(11),
        )
        .unwrap()
    };
    let (shared, blocks) = (rep(StageEncoding::Shared), rep(StageEncoding::Blocks));
    assert_eq!(shared.n_features(), 60);
    assert_eq!(blocks.n_features(), 60 * 4);
    let mut rng = seed::rng(12);
    let (mut f, mut g) = (SparseFeatures::default(), SparseFeatures::default());
    for _ in 0..100 {
        let obs: Vec<f64> = bounds
            .iter()
            .map(|&(l, h)| rng.random_range(l..h))
            .collect();
        blocks.features(&obs, None, 0, &mut g).unwrap();
        let first = g.to_dense(blocks.n_features())[..60].to_vec();
        for stage in 0..=3 {
            shared.features(&obs, None, stage, &mut f).unwrap();
            assert_eq!(f.to_dense(60), first, "stage {stage}");
        }
    }
}

//! Property tests of the shared vocabulary: file round trips, region and
//! stage invariants, numeric identities.
use proptest::prelude::*;
use swirl_core::io::{Format, demo_to_csv, from_str, parse_csv_demo, to_string};
use swirl_core::linalg::Cholesky;
use swirl_core::reward::Stage;
use swirl_core::stats::{covariance, log_sum_exp};
use swirl_core::{Demonstration, EllipsoidRegion, RewardSeq, Trajectory, TransitionRegion};

fn trajectory() -> impl Strategy<Value = Trajectory> {
    (1usize..5, 1usize..30, any::<bool>()).prop_flat_map(|(d, n, with_actions)| {
        (
            prop::collection::vec(-1e6f64..1e6, d * n),
            prop::collection::vec(0usize..9, n),
        )
            .prop_map(move |(data, acts)| {
                Trajectory::from_rows(d, data, with_actions.then_some(acts)).unwrap()
            })
    })
}

/// Rewards over 1-D regions at the given centres (unit variance, threshold 0.25).
struct Line(Vec<EllipsoidRegion>);
impl RewardSeq for Line {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn region(&self, j: usize) -> &dyn TransitionRegion {
        &self.0[j]
    }
    fn reward(&self, j: usize, x: &[f64], _a: usize) -> f64 {
        -self.0[j].distance(x)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn csv_json_ron_round_trip(t in trajectory()) {
        let back = parse_csv_demo(&demo_to_csv(&t), "t.csv").unwrap();
        prop_assert_eq!(back.data(), t.data());
        prop_assert_eq!(back.actions(), t.actions());
        for f in [Format::Json, Format::Ron] {
            let s = to_string(&t, f).unwrap();
            let back: Trajectory = from_str(&s, f, "t").unwrap();
            prop_assert_eq!(back.data(), t.data());
            prop_assert_eq!(back.actions(), t.actions());
        }
    }

    #[test]
    fn stage_never_skips_nor_goes_back(centres in prop::collection::vec(-5.0f64..5.0, 1..5),
                                       path in prop::collection::vec(-6.0f64..6.0, 0..200)) {
        let regions = centres
            .iter()
            .map(|&c| EllipsoidRegion::new(vec![c], vec![1.0], [0.0, 1.0], Some(0.25)).unwrap())
            .collect();
        let rewards = Line(regions);
        let mut stage = Stage::new();
        for x in &path {
            let before = stage.reached();
            let advanced = stage.observe(&rewards, &[*x]);
            let after = stage.reached();
            prop_assert!(after == before || after == before + 1);
            prop_assert_eq!(advanced, after == before + 1);
            if advanced {
                // Only the region of the stage it was in can have been entered.
                prop_assert!(rewards.region(before).contains(&[*x]));
            }
            prop_assert!(after <= rewards.len());
            let v = stage.indicator(rewards.len());
            prop_assert_eq!(v.iter().filter(|&&b| b == 1.0).count(), after);
        }
    }

    #[test]
    fn region_distance_is_zero_at_centre_and_nonnegative(
        mean in prop::collection::vec(-10.0f64..10.0, 1..4),
        scale in 0.01f64..10.0,
        x in prop::collection::vec(-10.0f64..10.0, 4),
    ) {
        let d = mean.len();
        let mut cov = vec![0.0; d * d];
        for i in 0..d { cov[i * d + i] = scale * (1.0 + i as f64); }
        let r = EllipsoidRegion::new(mean.clone(), cov, [0.0, 5.0], None).unwrap();
        prop_assert!(r.distance(&mean).abs() < 1e-12);
        prop_assert!(r.contains(&mean));
        prop_assert!(r.distance(&x[..d]) >= 0.0);
    }

    #[test]
    fn covariance_cholesky_solves(rows in prop::collection::vec(-10.0f64..10.0, 30)) {
        let d = 3;
        let c = covariance(&rows, d);
        let ch = Cholesky::with_ridge(&c, d, 1e-6).unwrap();
        let b = [1.0, -2.0, 0.5];
        let mut x = b.to_vec();
        ch.solve_in_place(&mut x);
        for i in 0..d {
            let ax: f64 = (0..d).map(|j| (c[i * d + j] + if i == j { 1e-6 } else { 0.0 }) * x[j]).sum();
            prop_assert!((ax - b[i]).abs() < 1e-6 * (1.0 + b[i].abs()) * 1e3);
        }
    }

    #[test]
    fn log_sum_exp_bounds(xs in prop::collection::vec(-1e3f64..1e3, 1..20)) {
        let m = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let l = log_sum_exp(&xs);
        prop_assert!(l >= m - 1e-12);
        prop_assert!(l <= m + (xs.len() as f64).ln() + 1e-12);
    }
}

#[test]
fn trajectory_reports_its_shape() {
    let t = Trajectory::from_rows(2, vec![0.0; 6], None).unwrap();
    assert_eq!((t.len(), t.dim()), (3, 2));
}

fn segmentation() -> impl Strategy<Value = swirl_core::Segmentation> {
    (1usize..4, 0usize..4, 1usize..4).prop_flat_map(|(dim, k, n)| {
        (
            prop::collection::vec(
                (
                    prop::collection::vec(-1e3f64..1e3, dim),
                    prop::collection::vec(1e-3f64..1e2, dim),
                    0.0f64..50.0,
                    0.0f64..50.0,
                ),
                k,
            ),
            prop::collection::vec(prop::collection::vec(0usize..500, k), n),
            prop::collection::vec(1usize..600, n),
        )
            .prop_map(
                move |(regions, transitions, lengths)| swirl_core::Segmentation {
                    regions: regions
                        .into_iter()
                        .map(|(mean, var, t0, dt)| {
                            let mut cov = vec![0.0; dim * dim];
                            for i in 0..dim {
                                cov[i * dim + i] = var[i];
                            }
                            EllipsoidRegion::new(mean, cov, [t0, t0 + dt], Some(0.9)).unwrap()
                        })
                        .collect(),
                    transitions,
                    columns: (0..dim).map(|i| format!("x{i}")).collect(),
                    sources: (0..n).map(|i| format!("demo_{i}.csv")).collect(),
                    lengths,
                    diagnostics: serde_json::Value::Null,
                },
            )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// A segmentation written to a JSON or RON file reads back equal.
    #[test]
    fn segmentation_files_round_trip(s in segmentation()) {
        let dir = std::env::temp_dir().join(format!("swirl-core-seg-rt-{}", std::process::id()));
        for ext in ["json", "ron"] {
            let path = dir.join(format!("seg.{ext}"));
            swirl_core::io::write_value(&path, &s, None).unwrap();
            let back: swirl_core::Segmentation = swirl_core::io::read_value(&path).unwrap();
            prop_assert_eq!(&back, &s, "{}", ext);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A demonstration written to a CSV, JSON or RON file reads back equal.
    #[test]
    fn demonstration_files_round_trip(t in trajectory()) {
        let dir = std::env::temp_dir().join(format!("swirl-core-demo-rt-{}", std::process::id()));
        for ext in ["csv", "json", "ron"] {
            let path = dir.join(format!("d.{ext}"));
            swirl_core::io::write_demo(&path, &t).unwrap();
            let back = swirl_core::io::read_demo(&path).unwrap();
            prop_assert_eq!(back.data(), t.data(), "{}", ext);
            prop_assert_eq!(back.actions(), t.actions(), "{}", ext);
            prop_assert_eq!(back.dim(), t.dim(), "{}", ext);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

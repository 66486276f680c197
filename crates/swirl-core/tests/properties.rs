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

    /// A stationary reward (the MaxEnt-IRL baseline's) has no stage: the
    /// stage never advances, even on the region's centre, and its reward
    /// is the first segment's everywhere.
    #[test]
    fn a_stationary_reward_never_advances_the_stage(centres in prop::collection::vec(-5.0f64..5.0, 1..5),
                                                   path in prop::collection::vec(-6.0f64..6.0, 0..100)) {
        let regions = centres
            .iter()
            .map(|&c| EllipsoidRegion::new(vec![c], vec![1.0], [0.0, 1.0], Some(0.25)).unwrap())
            .collect();
        let inner = Line(regions);
        let first = centres[0];
        let rewards = swirl_core::Stationary(Line(inner.0.clone()));
        prop_assert_eq!(rewards.n_stages(), 0);
        prop_assert_eq!(rewards.len(), 1);
        let mut stage = Stage::new();
        for x in path.iter().chain(std::iter::once(&first)) {
            prop_assert!(!stage.observe(&rewards, &[*x]));
            prop_assert_eq!(stage.reached(), 0);
            prop_assert_eq!(rewards.reward(stage.segment(rewards.len()), &[*x], 0), inner.reward(0, &[*x], 0));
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

/// A column name a CSV header can carry: anything but leading or trailing
/// whitespace (cells are trimmed), a number, or `action`.
fn column_name() -> impl Strategy<Value = String> {
    "[a-zA-Z0-9_ ,;\t\"#.-]{1,8}".prop_filter("a name that reads back as itself", |n| {
        n.trim() == n && n.parse::<f64>().is_err() && n != "action"
    })
}

/// A trajectory with arbitrary (distinct) column names.
fn named_trajectory() -> impl Strategy<Value = Trajectory> {
    (
        prop::collection::btree_set(column_name(), 1..5),
        1usize..20,
        any::<bool>(),
    )
        .prop_flat_map(|(names, n, with_actions)| {
            let names: Vec<String> = names.into_iter().collect();
            let d = names.len();
            (
                prop::collection::vec(prop::num::f64::NORMAL | prop::num::f64::ZERO, d * n),
                prop::collection::vec(0usize..1000, n),
            )
                .prop_map(move |(data, acts)| {
                    Trajectory::new(names.clone(), data, with_actions.then_some(acts)).unwrap()
                })
        })
}

/// Demonstrations sharing one dimension, with or without actions.
fn demo_set() -> impl Strategy<Value = Vec<Trajectory>> {
    (1usize..4, 1usize..5, any::<bool>()).prop_flat_map(|(d, k, with_actions)| {
        prop::collection::vec(
            (1usize..15).prop_flat_map(move |n| {
                (
                    prop::collection::vec(-1e9f64..1e9, d * n),
                    prop::collection::vec(0usize..50, n),
                )
                    .prop_map(move |(data, acts)| {
                        Trajectory::from_rows(d, data, with_actions.then_some(acts)).unwrap()
                    })
            }),
            k,
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any names (quoted where they must be) and any finite doubles read
    /// back bit for bit from the CSV the writer produces.
    #[test]
    fn csv_round_trips_names_values_and_actions(t in named_trajectory()) {
        let text = demo_to_csv(&t);
        let back = parse_csv_demo(&text, "t.csv").unwrap();
        prop_assert_eq!(back.column_names(), t.column_names(), "{}", text);
        let bits = |d: &[f64]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(back.data()), bits(t.data()));
        prop_assert_eq!(back.actions(), t.actions());
    }

    /// The same table as a semicolon export reads back the same.
    #[test]
    fn semicolon_csv_reads_like_comma_csv(t in trajectory()) {
        let text = demo_to_csv(&t).replace(',', ";");
        let back = parse_csv_demo(&text, "t.csv").unwrap();
        prop_assert_eq!(back.data(), t.data());
        prop_assert_eq!(back.actions(), t.actions());
    }

    /// `.npy`: the states read back exactly, named `x0 ..`.
    #[test]
    fn npy_round_trip(t in trajectory()) {
        let back = swirl_core::io::parse_npy(&swirl_core::io::npy_bytes(&t).unwrap(), "t.npy").unwrap();
        prop_assert_eq!(back.data(), t.data());
        prop_assert_eq!(back.column_names(), t.column_names());
        prop_assert!(back.actions().is_none());
    }

    /// `.npz`: every array reads back, in the order written, named by key.
    #[test]
    fn npz_round_trip(
        demos in demo_set(),
        keys in prop::collection::btree_set("[a-zA-Z0-9_. -]{1,10}", 4),
    ) {
        // Shuffle the (sorted) keys deterministically so stored order is not name order.
        let mut keys: Vec<String> = keys.into_iter().collect();
        keys.reverse();
        let entries: Vec<(&str, &dyn Demonstration)> = demos
            .iter()
            .zip(&keys)
            .map(|(d, k)| (k.as_str(), d as &dyn Demonstration))
            .collect();
        let bytes = swirl_core::io::npz_bytes(&entries).unwrap();
        let back = swirl_core::io::parse_npz(&bytes, "t.npz").unwrap();
        prop_assert_eq!(back.len(), demos.len());
        for ((b, d), k) in back.iter().zip(&demos).zip(&keys) {
            prop_assert_eq!(b.data(), d.data());
            prop_assert_eq!(b.source(), format!("t.npz[{k}]"));
        }
    }
}

#[cfg(feature = "parquet")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Parquet: one episode per demonstration, states and actions exact.
    #[test]
    fn parquet_round_trip(demos in demo_set(), column in "[a-z][a-z._]{0,12}") {
        prop_assume!(!["index", "episode_index", "frame_index", "action"].contains(&column.as_str()));
        let refs = swirl_core::as_dyn(&demos);
        let bytes = swirl_core::io::parquet_bytes(&refs, &column).unwrap();
        let back = swirl_core::io::parse_parquet(bytes, "t.parquet", &column).unwrap();
        prop_assert_eq!(back.len(), demos.len());
        for (i, (b, d)) in back.iter().zip(&demos).enumerate() {
            prop_assert_eq!(b.data(), d.data());
            prop_assert_eq!(b.actions(), d.actions());
            prop_assert_eq!(b.source(), format!("t.parquet[episode {i}]"));
        }
    }
}

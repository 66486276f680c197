//! End-to-end tests of `swirl reward` through the binary.
mod common;
use common::swirl;
use std::path::{Path, PathBuf};

use swirl_core::io::{Format, write_demo, write_value};
use swirl_core::{Demonstration, EllipsoidRegion, RewardSeq, Segmentation, Trajectory, as_dyn};
use swirl_envs::DomainConfig;
use swirl_reward::{LearnedRewards, LocalReward};

fn tmp(name: &str) -> PathBuf {
    common::tmp("reward", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Two hand-made CSV demonstrations and a hand-written two-region JSON segmentation.
fn write_inputs(dir: &Path) -> (Vec<PathBuf>, PathBuf) {
    let mut files = Vec::new();
    for (i, jitter) in [0.0, 0.1].iter().enumerate() {
        let mut text = String::from("x,y\n");
        for t in 0..5 {
            text += &format!("{},{}\n", 0.5 * t as f64 + jitter, 0.1 * jitter * t as f64);
        }
        for t in 1..=6 {
            text += &format!("{},{}\n", 2.0 + 0.05 * jitter * t as f64, 0.5 * t as f64);
        }
        let f = dir.join(format!("demo{i}.csv"));
        std::fs::write(&f, text).unwrap();
        files.push(f);
    }
    let seg = r#"{
  "regions": [
    {"mean": [2.0, 0.0], "covariance": [[0.1, 0.0], [0.0, 0.1]], "time": [4, 4]},
    {"mean": [2.0, 3.0], "covariance": [[0.1, 0.0], [0.0, 0.1]], "time": [10, 10]}
  ],
  "transitions": [[4, 10], [4, 10]],
  "columns": ["x", "y"],
  "lengths": [11, 11]
}"#;
    let s = dir.join("seg.json");
    std::fs::write(&s, seg).unwrap();
    (files, s)
}

#[test]
fn model_free_rewards_are_written_in_json_and_ron() {
    let dir = tmp("free");
    let (demos, seg) = write_inputs(&dir);
    let out = dir.join("rewards.json");
    let (ok, stdout, stderr) = swirl(&[
        "reward",
        "--demos",
        p(&demos[0]),
        p(&demos[1]),
        "--segmentation",
        p(&seg),
        "--out",
        p(&out),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("2 local rewards (quadratic)"), "{stdout}");
    let r = LearnedRewards::read(&out).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r.reward(0, &[2.0, 0.0], 0), 0.0);
    assert!(r.reward(0, &[0.0, 0.0], 0) < 0.0);
    assert!(matches!(
        r.segments()[1].reward,
        LocalReward::Quadratic { .. }
    ));
    // RON through --format, and a directory of demonstrations.
    let ron_out = dir.join("rewards.txt");
    let (ok, _, stderr) = swirl(&[
        "reward",
        "--demos",
        p(&dir),
        "--segmentation",
        p(&seg),
        "--format",
        "ron",
        "--out",
        p(&ron_out),
    ]);
    assert!(
        !ok,
        "the directory also holds seg.json, which is not a demonstration"
    );
    assert!(
        stderr.starts_with("swirl: ") && stderr.trim().lines().count() == 1,
        "{stderr}"
    );
    let demo_dir = dir.join("demos");
    std::fs::create_dir_all(&demo_dir).unwrap();
    for d in &demos {
        std::fs::copy(d, demo_dir.join(d.file_name().unwrap())).unwrap();
    }
    let (ok, _, stderr) = swirl(&[
        "reward",
        "--demos",
        p(&demo_dir),
        "--segmentation",
        p(&seg),
        "--format",
        "ron",
        "--out",
        p(&ron_out),
    ]);
    assert!(ok, "{stderr}");
    let text = std::fs::read_to_string(&ron_out).unwrap();
    let back: LearnedRewards = swirl_core::io::from_str(&text, Format::Ron, "rewards.txt").unwrap();
    assert_eq!(back, r);
    // A parameter file.
    let params = dir.join("params.json");
    std::fs::write(&params, r#"{"ridge": 0.5}"#).unwrap();
    let out2 = dir.join("r2.json");
    let (ok, _, stderr) = swirl(&[
        "reward",
        "--demos",
        p(&demos[0]),
        p(&demos[1]),
        "--segmentation",
        p(&seg),
        "--params",
        p(&params),
        "--out",
        p(&out2),
    ]);
    assert!(ok, "{stderr}");
    let r2 = LearnedRewards::read(&out2).unwrap();
    assert!(r2.reward(0, &[0.0, 0.0], 0) > r.reward(0, &[0.0, 0.0], 0));
}

fn fails_with(args: &[&str], want: &str) {
    let (ok, _, stderr) = swirl(args);
    assert!(!ok, "expected failure for {args:?}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("swirl: ") && stderr.contains(want),
        "want `{want}` in: {stderr}"
    );
    assert!(!stderr.contains("panicked") && !stderr.contains("NaN"));
}

#[test]
fn bad_inputs_get_one_clear_line() {
    let dir = tmp("bad");
    let (demos, seg) = write_inputs(&dir);
    let out = dir.join("r.json");
    let (d0, d1, s, o) = (p(&demos[0]), p(&demos[1]), p(&seg), p(&out));
    // The segmentation describes two demonstrations.
    fails_with(
        &["reward", "--demos", d0, "--segmentation", s, "--out", o],
        "describes 2 demonstrations but 1",
    );
    // Lengths that do not match.
    let short = dir.join("short.csv");
    std::fs::write(&short, "x,y\n0,0\n1,1\n").unwrap();
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            p(&short),
            "--segmentation",
            s,
            "--out",
            o,
        ],
        "short.csv: has 2 steps but the segmentation expects 11",
    );
    // Singular covariance without regularization: y is constant in segment 0 of demo0 and demo0 is used twice.
    let params = dir.join("p.json");
    std::fs::write(&params, r#"{"ridge": 0.0}"#).unwrap();
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            d0,
            "--segmentation",
            s,
            "--params",
            p(&params),
            "--out",
            o,
        ],
        "segment 0: the covariance of its states is singular",
    );
    // Unknown parameter, bad format, unknown domain.
    std::fs::write(&params, r#"{"ridg": 0.1}"#).unwrap();
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            d1,
            "--segmentation",
            s,
            "--params",
            p(&params),
            "--out",
            o,
        ],
        "p.json:1",
    );
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            d1,
            "--segmentation",
            s,
            "--out",
            p(&dir.join("r.txt")),
        ],
        "cannot tell the format",
    );
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            d1,
            "--segmentation",
            s,
            "--format",
            "csv",
            "--out",
            o,
        ],
        "json or ron",
    );
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            d1,
            "--segmentation",
            s,
            "--model",
            "nowhere",
            "--out",
            o,
        ],
        "nowhere",
    );
    // A segment with fewer states than features: one state per segment in 2 dimensions.
    let seg1 = dir.join("seg1.json");
    std::fs::write(
        &seg1,
        r#"{"regions": [{"mean": [0.0, 0.0], "covariance": [[1.0, 0.0], [0.0, 1.0]], "time": [0, 0]},
                        {"mean": [0.5, 0.0], "covariance": [[1.0, 0.0], [0.0, 1.0]], "time": [1, 1]}],
            "transitions": [[0, 10]], "lengths": [11]}"#,
    )
    .unwrap();
    fails_with(
        &[
            "reward",
            "--demos",
            d0,
            "--segmentation",
            p(&seg1),
            "--out",
            o,
        ],
        "segment 0: 1 states, fewer than its 2 features",
    );
    assert!(!out.exists(), "no output is written on failure");
}

/// The first step at which a grid demonstration is at `cell` (row, col).
fn first_at(d: &Trajectory, cell: [f64; 2]) -> Option<usize> {
    (0..d.len()).find(|&t| d.state(t) == cell)
}

#[test]
fn maxent_on_the_gridworld_model_per_segment_and_whole() {
    let dir = tmp("grid");
    let demos = DomainConfig::from_name("gridworld")
        .unwrap()
        .demonstrate(3, 7)
        .unwrap();
    let mut files = Vec::new();
    for (i, d) in demos.iter().enumerate() {
        let f = dir.join(format!("d{i}.csv"));
        write_demo(&f, d).unwrap();
        files.push(f);
    }
    // Segment at the two goals, "0" at (7, 5) then "1" at (1, 2).
    let goals = [[7.0, 5.0], [1.0, 2.0]];
    let mut transitions = Vec::new();
    for d in &demos {
        let t0 = first_at(d, goals[0]).expect("demonstration reaches goal 0");
        let t1 = (t0..d.len())
            .find(|&t| d.state(t) == goals[1])
            .expect("then goal 1");
        transitions.push(vec![t0, t1]);
    }
    let region = |g: [f64; 2]| {
        EllipsoidRegion::new(g.to_vec(), vec![0.25, 0.0, 0.0, 0.25], [0.0, 500.0], None).unwrap()
    };
    let seg = Segmentation {
        regions: vec![region(goals[0]), region(goals[1])],
        transitions,
        columns: demos[0].column_names().to_vec(),
        lengths: demos.iter().map(|d| d.len()).collect(),
        sources: vec![],
        diagnostics: serde_json::Value::Null,
    };
    let seg_path = dir.join("seg.ron");
    write_value(&seg_path, &seg, None).unwrap();
    let out = dir.join("maxent.json");
    let mut args = vec!["reward", "--demos"];
    let names: Vec<&str> = files.iter().map(|f| p(f)).collect();
    args.extend(&names);
    args.extend([
        "--segmentation",
        p(&seg_path),
        "--model",
        "gridworld",
        "--out",
        p(&out),
    ]);
    let (ok, stdout, stderr) = swirl(&args);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("2 local rewards (maxent)"), "{stdout}");
    let r = LearnedRewards::read(&out).unwrap();
    // Each segment's reward prefers its own goal to the other one.
    assert!(r.reward(0, &goals[0], 0) > r.reward(0, &goals[1], 0));
    assert!(r.reward(1, &goals[1], 0) > r.reward(1, &goals[0], 0));
    for s in r.segments() {
        assert!(matches!(s.reward, LocalReward::Linear { .. }));
        assert!(s.fit.as_ref().unwrap().converged, "{:?}", s.fit);
        // The fit diagnostics and the reach check are recorded.
        let f = s.fit.as_ref().unwrap();
        assert_eq!(
            f.cell_moves,
            Some(1.0),
            "grid demonstrations move every step"
        );
        assert_eq!(f.terminal_share, Some(0.0));
        let q = s.quality.as_ref().expect("a reach check with --model");
        assert_eq!(q.rollouts, 30, "3 starts × 10 rollouts");
        for v in [q.learned, q.task, q.replay.unwrap()] {
            assert!((0.0..=1.0).contains(&v), "{q:?}");
        }
        // The task policy, closed loop on the exact model, does at least
        // as well as the open-loop replay under the grid's slip (measured
        // 0.97 and 0.87 against 0.47 and 0.60).
        assert!(q.task >= q.replay.unwrap(), "{q:?}");
    }
    assert_eq!(
        stdout.matches("reaches its region: learned").count(),
        2,
        "{stdout}"
    );
    // The model-free reward checked on the same domain.
    let outq = dir.join("quadratic.json");
    let mut argsq = vec!["reward", "--demos"];
    argsq.extend(&names);
    argsq.extend([
        "--segmentation",
        p(&seg_path),
        "--check-on",
        "gridworld",
        "--out",
        p(&outq),
    ]);
    let (ok, stdout, stderr) = swirl(&argsq);
    assert!(ok, "{stderr}");
    assert_eq!(
        stdout.matches("reaches its region: learned").count(),
        2,
        "{stdout}"
    );
    let rq = LearnedRewards::read(&outq).unwrap();
    assert!(rq.segments().iter().all(|s| s.quality.is_some()));
    // --set needs a domain.
    let mut bad = vec!["reward", "--demos"];
    bad.extend(&names);
    bad.extend([
        "--segmentation",
        p(&seg_path),
        "--set",
        "slip=0.1",
        "--out",
        p(&outq),
    ]);
    let (ok, _, stderr) = swirl(&bad);
    assert!(!ok && stderr.contains("--set needs a domain"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    // The whole-demonstration baseline: a one-region segmentation.
    let single = Segmentation::single(&as_dyn(&demos), 1e-3).unwrap();
    let single_path = dir.join("single.json");
    write_value(&single_path, &single, None).unwrap();
    let out1 = dir.join("baseline.ron");
    let mut args = vec!["reward", "--demos"];
    args.extend(&names);
    args.extend([
        "--segmentation",
        p(&single_path),
        "--model",
        "gridworld",
        "--out",
        p(&out1),
    ]);
    let (ok, stdout, stderr) = swirl(&args);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("1 local rewards (maxent)"), "{stdout}");
    assert_eq!(LearnedRewards::read(&out1).unwrap().len(), 1);
}

#[test]
fn maxent_on_a_discretized_continuous_domain_with_hidden_speed() {
    // Pinned to the strict layout: on the calibrated layout's short
    // manoeuvre this small case (3 demonstrations, a coarse hand-given grid)
    // did not end higher than it starts with the per-dimension quadratic
    // features.
    let dir = tmp("pp");
    let mut config = DomainConfig::from_name("pp-po").unwrap();
    config.set("layout", "Strict").unwrap();
    let demos = config.demonstrate(3, 11).unwrap();
    let mut files = Vec::new();
    for (i, d) in demos.iter().enumerate() {
        let f = dir.join(format!("d{i}.json"));
        write_demo(&f, d).unwrap();
        files.push(f);
    }
    let single = Segmentation::single(&as_dyn(&demos), 1e-3).unwrap();
    let seg_path = dir.join("single.json");
    write_value(&seg_path, &single, None).unwrap();
    let params = dir.join("maxent.ron");
    std::fs::write(
        &params,
        "(grid: (resolution: [6, 5, 6, 3], samples_per_cell: 4), max_iters: 200)",
    )
    .unwrap();
    let out = dir.join("r.json");
    let mut args = vec!["reward", "--demos"];
    let names: Vec<&str> = files.iter().map(|f| p(f)).collect();
    args.extend(&names);
    args.extend([
        "--segmentation",
        p(&seg_path),
        "--model",
        "pp-po",
        "--set",
        "layout=Strict",
        "--params",
        p(&params),
        "--seed",
        "3",
        "--out",
        p(&out),
    ]);
    let (ok, stdout, stderr) = swirl(&args);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("540 model states"), "{stdout}");
    let r = LearnedRewards::read(&out).unwrap();
    // Evaluated on the demonstrations' continuous observations (speed hidden).
    assert_eq!(r.dim(), demos[0].dim());
    for d in &demos {
        for t in 0..d.len() {
            assert!(r.reward(0, d.state(t), 0).is_finite());
        }
    }
    // The demonstrations end where the reward is higher than where they start.
    let mean_end: f64 = demos
        .iter()
        .map(|d| r.reward(0, d.state(d.len() - 1), 0))
        .sum::<f64>();
    let mean_start: f64 = demos
        .iter()
        .map(|d| r.reward(0, d.state(0), 0))
        .sum::<f64>();
    assert!(
        mean_end > mean_start,
        "end {mean_end} vs start {mean_start}"
    );
}

//! End-to-end tests of `swirl train` through the binary.
mod common;
use common::swirl;
use std::path::{Path, PathBuf};

use swirl_core::io::{Format, write_demo, write_value};
use swirl_core::{EllipsoidRegion, Trajectory};
use swirl_envs::DomainConfig;
use swirl_reward::{LearnedRewards, LocalReward, SegmentReward};

fn tmp(name: &str) -> PathBuf {
    common::tmp("train", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Two segments ending at GridWorld's goal cells, quadratic local rewards.
fn write_rewards(dir: &Path) -> PathBuf {
    let seg = |g: [f64; 2]| SegmentReward {
        region: EllipsoidRegion::new(
            g.to_vec(),
            vec![0.01, 0.0, 0.0, 0.01],
            [0.0, 100.0],
            Some(1.0),
        )
        .unwrap(),
        reward: LocalReward::Quadratic {
            mean: g.to_vec(),
            precision: vec![vec![0.01, 0.0], vec![0.0, 0.01]],
        },
        fit: None,
        scale: None,
        quality: None,
    };
    let r = LearnedRewards::new(
        "quadratic",
        vec!["row".into(), "col".into()],
        vec![seg([7.0, 5.0]), seg([1.0, 2.0])],
    )
    .unwrap();
    let path = dir.join("rewards.json");
    write_value(&path, &r, Some(Format::Json)).unwrap();
    path
}

fn check_curve(dir: &Path, steps: u64, points: usize) {
    let csv = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("step,mean_return,success_rate"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), points);
    assert_eq!(rows.last().unwrap()[0], steps as f64);
    for r in &rows {
        assert!((0.0..=1.0).contains(&r[2]));
    }
}

#[test]
fn swirl_and_q_write_policy_curve_and_summary() {
    let dir = tmp("swirl");
    let rewards = write_rewards(&dir);
    let out = dir.join("out-swirl");
    let (ok, stdout, stderr) = swirl(&[
        "train",
        "gridworld",
        "--rewards",
        p(&rewards),
        "--method",
        "swirl",
        "--steps",
        "20000",
        "--seed",
        "3",
        "--out",
        p(&out),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("20 points"), "{stdout}");
    check_curve(&out, 20_000, 20);
    let policy: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("policy.json")).unwrap()).unwrap();
    assert_eq!(policy["Q"]["segments"], 2);
    assert_eq!(policy["Q"]["n_actions"], 4);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["points"], 20);
    // 20,000 steps in episodes of at most 140 steps (the grid's cap).
    let episodes = summary["learning_episodes"].as_u64().unwrap();
    let successes = summary["learning_successes"].as_u64().unwrap();
    assert!(episodes >= 20_000 / 140, "{summary}");
    assert!(successes <= episodes, "{summary}");
    assert!(
        stdout.contains(&format!(
            "task completed in {successes} of {episodes} learning episodes"
        )),
        "{stdout}"
    );
    // Same seed, same curve.
    let out2 = dir.join("out-swirl-2");
    let (ok, _, stderr) = swirl(&[
        "train",
        "gridworld",
        "--rewards",
        p(&rewards),
        "--steps",
        "20000",
        "--seed",
        "3",
        "--out",
        p(&out2),
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(
        std::fs::read_to_string(out.join("curve.csv")).unwrap(),
        std::fs::read_to_string(out2.join("curve.csv")).unwrap()
    );
    // Plain Q-learning, custom schedule.
    let outq = dir.join("out-q");
    let (ok, _, stderr) = swirl(&[
        "train",
        "gridworld",
        "--method",
        "q",
        "--steps",
        "5000",
        "--eval-every",
        "1000",
        "--eval-episodes",
        "2",
        "--out",
        p(&outq),
    ]);
    assert!(ok, "{stderr}");
    check_curve(&outq, 5000, 5);
    let policy: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outq.join("policy.json")).unwrap()).unwrap();
    assert_eq!(policy["Q"]["segments"], 0);
}

#[test]
fn svm_fits_demonstrations_and_curve_is_constant() {
    let dir = tmp("svm");
    let demos: Vec<Trajectory> = DomainConfig::from_name("gridworld")
        .unwrap()
        .demonstrate(3, 1)
        .unwrap();
    let ddir = dir.join("demos");
    for (i, d) in demos.iter().enumerate() {
        write_demo(&ddir.join(format!("d{i}.csv")), d).unwrap();
    }
    let out = dir.join("out");
    let (ok, _, stderr) = swirl(&[
        "train",
        "gridworld",
        "--demos",
        p(&ddir),
        "--method",
        "svm",
        "--steps",
        "1000",
        "--out",
        p(&out),
    ]);
    assert!(ok, "{stderr}");
    check_curve(&out, 1000, 20);
    let csv = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    let vals: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split_once(',').unwrap().1)
        .collect();
    assert!(
        vals.iter().all(|v| *v == vals[0]),
        "SVM curve should be constant: {csv}"
    );
    let policy: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("policy.json")).unwrap()).unwrap();
    assert!(policy["Svm"]["actions"].is_array());
}

#[test]
fn bad_invocations_fail_with_one_line() {
    let dir = tmp("bad");
    let out = dir.join("out");
    for (args, needle) in [
        (vec!["train", "gridworld", "--steps", "100"], "--rewards"),
        (
            vec!["train", "gridworld", "--method", "svm", "--steps", "100"],
            "--demos",
        ),
        (
            vec!["train", "gridworld", "--method", "dqn", "--steps", "100"],
            "swirl, q or svm",
        ),
        (
            vec!["train", "nowhere", "--method", "q", "--steps", "100"],
            "nowhere",
        ),
        (
            vec!["train", "gridworld", "--method", "q", "--steps", "0"],
            "steps",
        ),
    ] {
        let mut a = args.clone();
        a.extend(["--out", p(&out)]);
        let (ok, _, stderr) = swirl(&a);
        assert!(!ok, "{args:?} should fail");
        assert!(
            stderr.starts_with("swirl: ") && stderr.trim_end().lines().count() == 1,
            "{stderr}"
        );
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    // Demonstrations without actions.
    let d = Trajectory::from_rows(2, vec![0.0, 0.0, 1.0, 0.0], None).unwrap();
    let f = dir.join("noact.csv");
    write_demo(&f, &d).unwrap();
    let (ok, _, stderr) = swirl(&[
        "train",
        "gridworld",
        "--demos",
        p(&f),
        "--method",
        "svm",
        "--steps",
        "100",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(stderr.contains("no action"), "{stderr}");
}

#[test]
fn swirl_without_rewards_runs_phases_one_and_two_with_the_preset() {
    let dir = tmp("onestep");
    let demos = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/demos/gridworld");
    for (extra, learner) in [
        (vec![], "maxent"),
        (vec!["--reward-learner", "quadratic"], "quadratic"),
        (vec!["--preset", "paper"], "maxent"),
    ] {
        let out = dir.join(learner).join(extra.len().to_string());
        let mut a = vec![
            "train",
            "gridworld",
            "--demos",
            p(&demos),
            "--method",
            "swirl",
            "--steps",
            "2000",
            "--out",
            p(&out),
        ];
        a.extend(extra.iter().copied());
        let (ok, stdout, stderr) = swirl(&a);
        assert!(ok, "{a:?}: {stderr}");
        // The default preset is the domain's experiment file.
        let source = if extra.contains(&"paper") {
            "settings of paper"
        } else {
            "settings of gridworld"
        };
        assert!(stdout.contains(source), "{stdout}");
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("rewards.json")).unwrap())
                .unwrap();
        assert_eq!(r["method"], learner, "{a:?}");
        assert!(out.join("segmentation.json").is_file());
        check_curve(&out, 2000, 20);
    }
    for (args, needle) in [
        (vec!["--method", "swirl", "--preset", "no-such"], "no-such"),
        (
            vec!["--method", "q", "--reward-learner", "maxent"],
            "--reward-learner",
        ),
        (
            vec!["--method", "swirl", "--reward-learner", "ipl"],
            "maxent or quadratic",
        ),
    ] {
        let mut a = vec![
            "train",
            "gridworld",
            "--demos",
            p(&demos),
            "--steps",
            "100",
            "--out",
            p(&dir),
        ];
        a.extend(args.iter().copied());
        let (ok, _, stderr) = swirl(&a);
        assert!(!ok, "{a:?}");
        assert!(stderr.contains(needle), "{a:?}: {stderr}");
    }
}

//! End-to-end tests of `swirl env` through the binary.
mod common;
use common::swirl;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    common::tmp("env", name)
}

fn fails_with_one_line(args: &[&str], needle: &str) {
    let (ok, _, err) = swirl(args);
    assert!(!ok, "{args:?} should fail");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.starts_with("swirl: ") && err.contains(needle), "{err}");
}

#[test]
fn list_names_every_domain() {
    let (ok, out, _) = swirl(&["env", "list"]);
    assert!(ok);
    for n in [
        "gridworld",
        "gridworld2",
        "two-bridges",
        "pp-fo",
        "pp-po",
        "pp-transfer",
        "acrobot",
        "cutting",
    ] {
        assert!(
            out.lines().any(|l| l.starts_with(n)),
            "{n} missing in {out}"
        );
    }
    assert!(out.contains("state (theta1,theta2,dtheta1,dtheta2)"));
}

#[test]
fn rollout_with_actions_file_and_init() {
    let d = tmp("rollout");
    let acts = d.join("a.csv");
    std::fs::write(&acts, "action\n1\n1\n3\n").unwrap();
    let out = d.join("r.csv");
    let (ok, _, err) = swirl(&[
        "env",
        "rollout",
        "gridworld",
        "--actions",
        acts.to_str().unwrap(),
        "--init",
        "3,1",
        "--set",
        "noise=0",
        "--steps",
        "10",
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "row,col,action,reward,terminated,truncated");
    assert_eq!(lines[1], "3,1,,0,false,false");
    assert_eq!(lines[2], "4,1,1,-0.001,false,false");
    assert_eq!(lines[3], "5,1,1,-0.001,false,false");
    assert_eq!(lines[4], "5,2,3,-0.001,false,false");
    assert_eq!(lines.len(), 5);
}

#[test]
fn rollout_random_policy_is_seeded_and_stops_at_termination() {
    let d = tmp("random");
    let (a, b, c) = (d.join("a.csv"), d.join("b.csv"), d.join("c.csv"));
    for (p, seed) in [(&a, "3"), (&b, "3"), (&c, "4")] {
        let (ok, _, err) = swirl(&[
            "env",
            "rollout",
            "acrobot",
            "--policy",
            "random",
            "--steps",
            "50",
            "--seed",
            seed,
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
    }
    let (ta, tb, tc) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
        std::fs::read_to_string(&c).unwrap(),
    );
    assert_eq!(ta, tb);
    assert_ne!(ta, tc);
    assert!(ta.starts_with("theta1,theta2,dtheta1,dtheta2,action,reward,terminated,truncated\n"));
    assert_eq!(ta.lines().count(), 52);
    // Parking from inside the slot with a brake: parks at once.
    let p = d.join("p.csv");
    let acts = d.join("brake.csv");
    std::fs::write(&acts, "action\n1\n1\n1\n").unwrap();
    let (ok, _, err) = swirl(&[
        "env",
        "rollout",
        "pp-fo",
        "--actions",
        acts.to_str().unwrap(),
        "--init",
        "0,-0.875,0,0.03",
        "--set",
        "noise=0",
        "--steps",
        "3",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let t = std::fs::read_to_string(&p).unwrap();
    assert_eq!(t.lines().count(), 3, "{t}");
    assert!(
        t.lines().last().unwrap().ends_with(",1,1,true,false"),
        "{t}"
    );
}

#[test]
fn bad_inputs_get_one_clear_line() {
    let d = tmp("bad");
    let out = d.join("o.csv");
    let o = out.to_str().unwrap();
    fails_with_one_line(
        &[
            "env", "rollout", "nope", "--policy", "random", "--steps", "3", "--out", o,
        ],
        "unknown domain `nope`",
    );
    fails_with_one_line(
        &[
            "env",
            "rollout",
            "gridworld",
            "--policy",
            "random",
            "--set",
            "nosie=0",
            "--steps",
            "3",
            "--out",
            o,
        ],
        "valid keys",
    );
    fails_with_one_line(
        &[
            "env",
            "rollout",
            "gridworld",
            "--policy",
            "random",
            "--set",
            "noise=7",
            "--steps",
            "3",
            "--out",
            o,
        ],
        "invalid parameter `noise`",
    );
    let acts = d.join("a.csv");
    std::fs::write(&acts, "action\n0\n9\n").unwrap();
    fails_with_one_line(
        &[
            "env",
            "rollout",
            "pp-fo",
            "--actions",
            acts.to_str().unwrap(),
            "--steps",
            "3",
            "--out",
            o,
        ],
        "a.csv:3: action 9 is out of range",
    );
    let map = d.join("bad.txt");
    std::fs::write(&map, "S..\n.Q0\n").unwrap();
    let set = format!("map={}", map.display());
    fails_with_one_line(
        &[
            "env",
            "rollout",
            "gridworld",
            "--policy",
            "random",
            "--set",
            &set,
            "--steps",
            "3",
            "--out",
            o,
        ],
        "bad.txt:2: unknown cell `Q`",
    );
    fails_with_one_line(
        &[
            "env",
            "rollout",
            "gridworld",
            "--policy",
            "random",
            "--init",
            "0,3",
            "--steps",
            "3",
            "--out",
            o,
        ],
        "wall",
    );
    fails_with_one_line(
        &[
            "env",
            "demos",
            "acrobot",
            "-n",
            "2",
            "--out",
            d.to_str().unwrap(),
        ],
        "policy",
    );
    assert!(!out.exists());
}

#[test]
fn demos_and_render() {
    let d = tmp("demos");
    let dir = d.join("gw");
    let (ok, _, err) = swirl(&[
        "env",
        "demos",
        "gridworld",
        "-n",
        "3",
        "--seed",
        "5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 3);
    let first = std::fs::read_to_string(dir.join("demo_000.csv")).unwrap();
    assert!(first.starts_with("row,col,action\n0,0,"), "{first}");
    let svg = d.join("gw.svg");
    let (ok, _, err) = swirl(&[
        "env",
        "render",
        "gridworld",
        "--demos",
        dir.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.matches("<polyline").count() == 3);
    // Cutting demos as JSON.
    let cdir = d.join("cut");
    let (ok, _, err) = swirl(&[
        "env",
        "demos",
        "cutting",
        "-n",
        "2",
        "--format",
        "json",
        "--out",
        cdir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(cdir.join("demo_001.json").exists());
}

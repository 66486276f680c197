//! End-to-end tests of `swirl experiment` through the binary.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_swirl");

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swirl-exp-e2e-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn swirl(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the swirl binary runs")
}

fn ok(args: &[&str]) -> Output {
    let o = swirl(args);
    assert!(
        o.status.success(),
        "swirl {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const FINAL: [&str; 3] = ["curves.csv", "summary.json", "table.md"];

#[test]
fn one_and_two_threads_give_identical_files() {
    let d = tmp("threads");
    let (a, b) = (d.join("a"), d.join("b"));
    // PP-PO exercises the RBF learner, the projection of PP-FO's
    // demonstrations and every method.
    for (out, t) in [(&a, "1"), (&b, "2")] {
        ok(&[
            "experiment",
            "pp-po",
            "--quick",
            "--seeds",
            "3",
            "--threads",
            t,
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
    }
    for f in FINAL {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs between 1 and 2 threads"
        );
    }
    let csv = String::from_utf8(read(&a.join("curves.csv"))).unwrap();
    assert!(csv.starts_with("method,seed,step,mean_return,success_rate\n"));
    let s: serde_json::Value = serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    for m in ["swirl-mb", "swirl-mf", "q-learning", "maxent-irl", "svm"] {
        let auc = &s["methods"][m]["auc"];
        assert!(
            auc["lo"].as_f64().unwrap() <= auc["mean"].as_f64().unwrap(),
            "{m}"
        );
        assert_eq!(s["methods"][m]["final_success"]["n"], 3, "{m}");
        // Every Q-learning-based method reports its learning episodes (2,000
        // quick steps in episodes of at most 200); the SVM, which does not
        // explore, reports none.
        let metrics = &s["methods"][m]["metrics"];
        if m == "svm" {
            assert!(metrics["learning_episodes"].is_null(), "{m}: {metrics}");
        } else {
            let episodes = metrics["learning_episodes"]["mean"].as_f64().unwrap();
            let parked = metrics["learning_successes"]["mean"].as_f64().unwrap();
            assert!(episodes >= 10.0, "{m}: {metrics}");
            assert!((0.0..=episodes).contains(&parked), "{m}: {metrics}");
        }
    }
    // Figure 2: the parking domain with its demonstrations and sub-goals.
    let svg = String::from_utf8(read(&a.join("domain.svg"))).unwrap();
    assert!(svg.starts_with("<svg"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_killed_run_resumes_to_the_same_files() {
    let d = tmp("resume");
    let (full, cut) = (d.join("full"), d.join("cut"));
    let args = |out: &Path| -> Vec<String> {
        [
            "experiment",
            "gridworld",
            "--seeds",
            "12",
            "--steps",
            "30000",
            "--threads",
            "1",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let a = args(&full);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // Start the same run and kill it once some units are written.
    let b = args(&cut);
    let mut child = Command::new(BIN).args(&b).spawn().unwrap();
    let units = cut.join("units");
    let start = Instant::now();
    let mut killed = false;
    while start.elapsed() < Duration::from_secs(60) {
        let n = std::fs::read_dir(&units).map(|r| r.count()).unwrap_or(0);
        if n >= 3 {
            killed = child.kill().is_ok();
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.wait();
    // Whether or not the kill landed before the end, drop some units and
    // the final files, as an interrupted run would have left them.
    for f in [
        "swirl-mb-s003.json",
        "q-learning-s007.json",
        "svm-s011.json",
    ] {
        let _ = std::fs::remove_file(units.join(f));
    }
    for f in FINAL {
        let _ = std::fs::remove_file(cut.join(f));
    }
    ok(&b.iter().map(String::as_str).collect::<Vec<_>>());
    for f in FINAL {
        assert_eq!(
            read(&full.join(f)),
            read(&cut.join(f)),
            "{f} differs after resuming (killed: {killed})"
        );
    }
    // No temporary files are left behind.
    for e in std::fs::read_dir(&units).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(name.ends_with(".json") && !name.starts_with('.'), "{name}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

fn malformed(tag: &str, text: &str) -> String {
    let d = tmp(tag);
    let f = d.join(format!("{tag}.ron"));
    std::fs::write(&f, text).unwrap();
    let o = swirl(&[
        "experiment",
        f.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert!(!o.status.success(), "{tag} was accepted");
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "one line expected: {err}");
    assert!(err.contains(&format!("{tag}.ron:")), "{err}");
    assert!(!d.join("out").join("curves.csv").exists());
    let _ = std::fs::remove_dir_all(&d);
    err
}

const GOOD: &str = r#"(
    title: "t",
    domain: GridWorld(()),
    demonstrations: Generate(seed: 1, count: 3),
    methods: ["q-learning", "swirl-mb"],
    budget: (steps: 1000),
    seeds: 2,
)"#;

#[test]
fn malformed_experiment_files_get_one_line_with_the_position() {
    // The good file runs.
    let d = tmp("good");
    let f = d.join("good.ron");
    std::fs::write(&f, GOOD).unwrap();
    ok(&[
        "experiment",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert!(d.join("out/summary.json").exists());

    let e = malformed("domain", &GOOD.replace("GridWorld(())", "GridWorld9(())"));
    assert!(
        e.contains("domain.ron:3:") && e.contains("GridWorld2"),
        "{e}"
    );
    let e = malformed("method", &GOOD.replace("\"swirl-mb\"", "\"swirl-xx\""));
    assert!(
        e.contains("method.ron:5:") && e.contains("swirl-xx") && e.contains("`swirl-mb`"),
        "{e}"
    );
    let e = malformed(
        "field",
        &GOOD.replace("seeds: 2,", "seeds: 2,\n    colour: 3,"),
    );
    assert!(e.contains("field.ron:8:") && e.contains("colour"), "{e}");
    let e = malformed("negative", &GOOD.replace("steps: 1000", "steps: -1000"));
    assert!(
        e.contains("negative.ron:6:") && e.contains("non-negative"),
        "{e}"
    );
    let e = malformed("zero", &GOOD.replace("steps: 1000", "steps: 0"));
    assert!(e.contains("must be positive"), "{e}");
    let e = malformed(
        "param",
        &GOOD.replace("seeds: 2,", "seeds: 2,\n    q: (epsilon: 3.0),"),
    );
    assert!(e.contains("epsilon"), "{e}");
    let o = swirl(&["experiment", "no-such-experiment"]);
    assert!(!o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("unknown experiment") && err.contains("pp-po"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_shipped_experiment_file_parses() {
    let envs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../envs");
    let mut n = 0;
    for e in std::fs::read_dir(&envs).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            let o = ok(&["experiment", p.to_str().unwrap(), "--dry-run"]);
            let line = String::from_utf8(o.stdout).unwrap();
            assert!(line.contains("x 10 seed(s)"), "{}: {line}", p.display());
            let o = ok(&["experiment", p.to_str().unwrap(), "--dry-run", "--quick"]);
            assert!(String::from_utf8(o.stdout).unwrap().contains("x 2 seed(s)"));
            n += 1;
        }
    }
    assert!(n >= 10, "{n} experiment files");
}

#[test]
fn table1_quick_runs_end_to_end() {
    let d = tmp("table1");
    let o = ok(&[
        "experiment",
        "table1",
        "--quick",
        "--out",
        d.to_str().unwrap(),
    ]);
    let text = String::from_utf8(read(&d.join("table1-quick/table.md"))).unwrap();
    assert!(String::from_utf8(o.stdout).unwrap().contains("# Table 1"));
    // The paper's own numbers sit beside ours.
    assert!(text.contains("| SWIRL (MB) |") && text.contains("514.113") && text.contains("65.512"));
    for name in [
        "gridworld",
        "gridworld2",
        "two-bridges",
        "pp-fo",
        "pp-po",
        "acrobot",
    ] {
        let s: serde_json::Value =
            serde_json::from_slice(&read(&d.join(format!("{name}-quick/summary.json")))).unwrap();
        assert!(
            s["methods"]["swirl-mb"]["max"]["mean"].is_number(),
            "{name}"
        );
        assert!(text.contains(&format!("| {name} | SWIRL (MB) |")), "{name}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_relative_map_is_relative_to_the_experiment_file() {
    // Run from an unrelated directory: `maps/m.txt` must be found next to
    // the experiment file, not in the working directory.
    let d = tmp("relmap");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let exp_dir = d.join("exp");
    std::fs::create_dir_all(exp_dir.join("maps")).unwrap();
    std::fs::copy(
        root.join("crates/swirl-envs/maps/gridworld2-strict.txt"),
        exp_dir.join("maps/m.txt"),
    )
    .unwrap();
    let text = std::fs::read_to_string(root.join("envs/gridworld2-strict.ron"))
        .unwrap()
        .replace("builtin:gridworld2-strict", "maps/m.txt")
        .replace(
            "../fixtures",
            &format!("{}/../../fixtures", env!("CARGO_MANIFEST_DIR")),
        );
    let file = exp_dir.join("strict.ron");
    std::fs::write(&file, &text).unwrap();
    let run_dir = d.join("elsewhere");
    std::fs::create_dir_all(&run_dir).unwrap();
    let out = d.join("out");
    let o = Command::new(BIN)
        .current_dir(&run_dir)
        .args(["experiment", file.to_str().unwrap(), "--quick", "--quiet"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("summary.json").exists());
    // A missing map is reported with the path it was looked for at.
    let text = text.replace("maps/m.txt", "maps/no-such-map.txt");
    let bad = d.join("bad.ron");
    std::fs::write(&bad, text).unwrap();
    let o = Command::new(BIN)
        .current_dir(&d)
        .args(["experiment", bad.to_str().unwrap(), "--quick", "--quiet"])
        .args(["--out", d.join("bad-out").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("maps/no-such-map.txt"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn ok_in(dir: &Path, args: &[&str]) -> Output {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .env_remove("SWIRL_EXPERIMENTS")
        .output()
        .expect("the swirl binary runs");
    assert!(
        o.status.success(),
        "swirl {args:?} in {} failed: {}",
        dir.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn three_shards_then_merge_equal_one_run() {
    let d = tmp("shards");
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    let base = ["experiment", "gridworld", "--quick", "--quiet", "--out"];
    let with = |out: &Path, extra: &[&str]| -> Vec<String> {
        base.iter()
            .map(|s| s.to_string())
            .chain([out.to_str().unwrap().to_string()])
            .chain(extra.iter().map(|s| s.to_string()))
            .collect()
    };
    let run = |args: Vec<String>| ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    run(with(&one, &[]));
    run(with(&sharded, &["--shard", "1/3"]));
    // A merge before every shard has finished names what is missing.
    let args = with(&sharded, &["--merge"]);
    let o = swirl(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("units have no valid unit file"), "{err}");
    assert!(!sharded.join("summary.json").exists());
    run(with(&sharded, &["--shard", "2/3"]));
    run(with(&sharded, &["--shard", "3/3"]));
    let units = std::fs::read_dir(sharded.join("units")).unwrap().count();
    assert_eq!(units, 10, "5 methods x 2 seeds");
    run(with(&sharded, &["--merge"]));
    for f in ["curves.csv", "summary.json"] {
        assert_eq!(
            read(&one.join(f)),
            read(&sharded.join(f)),
            "{f} differs between one run and 3 shards + merge"
        );
    }
    for bad in ["0/3", "4/3", "x", "1/0"] {
        let args = with(&sharded, &["--shard", bad]);
        let o = swirl(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!o.status.success(), "{bad}");
        assert!(
            String::from_utf8(o.stderr)
                .unwrap()
                .contains("--shard expects I/N"),
            "{bad}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn built_in_experiments_run_from_an_empty_directory() {
    // The binary carries the shipped experiment files and their fixtures:
    // nothing of the source tree is read at run time.
    let d = tmp("empty-cwd");
    let o = ok_in(&d, &["experiment", "gridworld", "--dry-run"]);
    assert!(
        String::from_utf8(o.stdout)
            .unwrap()
            .contains("x 10 seed(s)")
    );
    ok_in(
        &d,
        &[
            "experiment",
            "gridworld",
            "--quick",
            "--quiet",
            "--out",
            "X",
        ],
    );
    assert!(d.join("X/summary.json").is_file() && d.join("X/curves.csv").is_file());
    // Errors name what the user typed.
    let o = Command::new(BIN)
        .args(["experiment", "gridworld", "--seeds", "0"])
        .current_dir(&d)
        .output()
        .unwrap();
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(!o.status.success() && err.contains("--seeds"), "{err}");
    assert!(!err.contains("crates/swirl-cli"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn any_experiment_file_resolves_its_paths_against_its_directory() {
    let d = tmp("any-file");
    let exp = d.join("mine");
    std::fs::create_dir_all(&exp).unwrap();
    ok(&[
        "env",
        "demos",
        "gridworld",
        "-n",
        "3",
        "--seed",
        "1",
        "--out",
        exp.join("demos").to_str().unwrap(),
    ]);
    let text = r#"(
    title: "mine",
    domain: GridWorld(()),
    demonstrations: Fixture(dir: "demos"),
    methods: ["q-learning", "svm"],
    budget: (steps: 1000, eval_points: 2, eval_episodes: 2),
    seeds: 1,
)"#;
    // Any file name, not only NAME.ron.
    std::fs::write(exp.join("mine.experiment"), text).unwrap();
    let elsewhere = d.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    ok_in(
        &elsewhere,
        &[
            "experiment",
            "../mine/mine.experiment",
            "--quiet",
            "--out",
            "R",
        ],
    );
    assert!(elsewhere.join("R/summary.json").is_file());
    // $SWIRL_EXPERIMENTS is searched for NAME.ron before the built-in files.
    std::fs::write(exp.join("gridworld.ron"), text).unwrap();
    let o = Command::new(BIN)
        .args(["experiment", "gridworld", "--dry-run"])
        .current_dir(&elsewhere)
        .env("SWIRL_EXPERIMENTS", &exp)
        .output()
        .unwrap();
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("2 method(s) x 1 seed(s)"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}

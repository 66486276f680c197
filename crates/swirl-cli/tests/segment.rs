//! End-to-end tests of `swirl segment` and `swirl inspect` through the binary.
mod common;
use common::swirl;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    common::tmp("seg", name)
}

fn fixture(case: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/synthetic")
        .join(case)
        .display()
        .to_string()
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

/// Fails with exactly one line on stderr containing every needle, and
/// writes no output file.
fn fails(dir: &Path, demos: &[String], extra: &[&str], needles: &[&str]) {
    let out = dir.join("seg.json");
    let mut args: Vec<String> = vec!["segment".into()];
    args.extend(demos.iter().cloned());
    args.push("--out".into());
    args.push(p(&out));
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, _, err) = swirl(&refs);
    assert!(!ok, "{args:?} should fail");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.starts_with("swirl: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
    assert!(!out.exists(), "no output file on failure");
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("seg.json"))
        .collect();
    assert!(leftovers.is_empty(), "temporary output left behind");
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    p(&f)
}

fn good_csv(n: usize) -> String {
    let mut s = String::from("x,y\n");
    for t in 0..n {
        let x = if t < n / 2 {
            t as f64 * 0.1
        } else {
            (n / 2) as f64 * 0.1
        };
        let y = if t < n / 2 {
            0.0
        } else {
            (t - n / 2) as f64 * 0.1
        };
        s.push_str(&format!("{x},{}\n", y + 0.001 * ((t * 7919) % 13) as f64));
    }
    s
}

#[test]
fn no_demonstration_given() {
    let d = tmp("none");
    fails(&d, &[], &[], &["no demonstration given"]);
}

#[test]
fn missing_file() {
    let d = tmp("missing");
    let f = p(&d.join("nope.csv"));
    fails(&d, std::slice::from_ref(&f), &[], &[&f, "no such file"]);
}

#[test]
fn empty_file() {
    let d = tmp("empty");
    let f = write(&d, "empty.csv", "");
    fails(&d, std::slice::from_ref(&f), &[], &[&f, "empty"]);
}

#[test]
fn ragged_rows() {
    let d = tmp("ragged");
    let f = write(&d, "ragged.csv", "x,y\n1,2\n3\n4,5\n");
    fails(
        &d,
        std::slice::from_ref(&f),
        &[],
        &[&format!("{f}:3:"), "expected 2 cells"],
    );
}

#[test]
fn non_numeric_cell() {
    let d = tmp("nonnum");
    let f = write(&d, "bad.csv", "x,y\n1,2\n3,abc\n");
    fails(
        &d,
        std::slice::from_ref(&f),
        &[],
        &[&format!("{f}:3:"), "not a number"],
    );
}

#[test]
fn nan_and_infinite_values() {
    let d = tmp("nan");
    let f = write(&d, "nan.csv", "x,y\n1,2\n3,NaN\n");
    fails(
        &d,
        std::slice::from_ref(&f),
        &[],
        &[&format!("{f}:3:"), "not finite"],
    );
    let g = write(&d, "inf.csv", "x,y\n1,2\n3,4\ninf,1\n");
    fails(
        &d,
        std::slice::from_ref(&g),
        &[],
        &[&format!("{g}:4:"), "not finite"],
    );
    let h = write(
        &d,
        "nan.json",
        "{\"columns\": [\"x\"], \"states\": [[1.0], [NaN]]}",
    );
    fails(&d, std::slice::from_ref(&h), &[], &[&h]);
}

#[test]
fn different_columns() {
    let d = tmp("cols");
    let a = write(&d, "a.csv", &good_csv(20));
    let b = write(&d, "b.csv", "x,z\n1,2\n3,4\n5,6\n");
    fails(&d, &[a, b.clone()], &[], &[&b, "differ"]);
}

#[test]
fn window_longer_than_a_demonstration() {
    let d = tmp("window");
    let a = write(&d, "a.csv", &good_csv(30));
    let b = write(&d, "short.csv", "x,y\n1,2\n3,4\n5,6\n");
    fails(
        &d,
        &[a, b.clone()],
        &["--window", "5"],
        &[&b, "window of 5"],
    );
}

#[test]
fn bad_parameters_and_formats() {
    let d = tmp("params");
    let a = write(&d, "a.csv", &good_csv(30));
    fails(
        &d,
        std::slice::from_ref(&a),
        &["--prune", "1.5"],
        &["`prune`"],
    );
    fails(
        &d,
        std::slice::from_ref(&a),
        &["--kernel", "poly"],
        &["--kernel"],
    );
    // A value the parameters file gives and the segmenter rejects names the
    // file and the field.
    let params = write(&d, "p.ron", "(denoise_width: 4)");
    fails(
        &d,
        std::slice::from_ref(&a),
        &["--params", &params],
        &["p.ron", "`denoise_width`"],
    );
    let out = d.join("seg.txt");
    let (ok, _, err) = swirl(&["segment", &a, "--out", &p(&out)]);
    assert!(
        !ok && err.contains("seg.txt") && err.trim_end().lines().count() == 1,
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn fixture_directory_gives_the_documented_json_shape() {
    let d = tmp("fixture");
    let out = d.join("seg.json");
    let (ok, stdout, err) = swirl(&["segment", &fixture("lin-3x2"), "--out", &p(&out)]);
    assert!(ok, "{err}");
    assert!(stdout.contains("2 regions"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let regions = v["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2);
    for r in regions {
        assert_eq!(r["mean"].as_array().unwrap().len(), 2);
        assert_eq!(r["covariance"].as_array().unwrap().len(), 2);
        assert_eq!(r["time"].as_array().unwrap().len(), 2);
    }
    let tr = v["transitions"].as_array().unwrap();
    assert_eq!(tr.len(), 3);
    assert!(tr.iter().all(|t| t.as_array().unwrap().len() == 2));
    // It reads back as a Segmentation.
    let s: swirl_core::Segmentation = swirl_core::io::read_value(&out).unwrap();
    assert_eq!(s.len(), 2);
}

#[test]
fn ron_output_and_flags() {
    let d = tmp("ron");
    let out = d.join("seg.out");
    let (ok, _, err) = swirl(&[
        "segment",
        &fixture("lin-5x3"),
        "--out",
        &p(&out),
        "--format",
        "ron",
        "--window",
        "3",
        "--seed",
        "7",
        "--prune",
        "0.8",
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let s: swirl_core::Segmentation =
        swirl_core::io::from_str(&text, swirl_core::io::Format::Ron, "x").unwrap();
    assert_eq!(s.len(), 3);
    assert_eq!(s.transitions.len(), 5);
}

#[test]
fn awkward_but_valid_input_works() {
    let d = tmp("awkward");
    // A single demonstration.
    let single = write(&d, "single.csv", &good_csv(40));
    let out = d.join("single.json");
    let (ok, _, err) = swirl(&["segment", &single, "--out", &p(&out)]);
    assert!(ok && out.exists(), "{err}");
    // Constant columns: left out with a warning (printed with -v).
    let out = d.join("const.json");
    let (ok, _, err) = swirl(&[
        "segment",
        &fixture("lin-5x3-const"),
        "--out",
        &p(&out),
        "-v",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("`c0` is constant"), "{err}");
    // Very different lengths: the same path at speeds differing by 5x.
    let mut long = String::from("x,y\n");
    let mut short = String::from("x,y\n");
    for t in 0..250 {
        let s = t as f64 / 249.0;
        long.push_str(&format!(
            "{},{}\n",
            s.min(0.5) * 2.0,
            (s - 0.5).max(0.0) * 2.0
        ));
    }
    for t in 0..50 {
        let s = t as f64 / 49.0;
        short.push_str(&format!(
            "{},{}\n",
            s.min(0.5) * 2.0,
            (s - 0.5).max(0.0) * 2.0 + 0.01
        ));
    }
    let a = write(&d, "long.csv", &long);
    let b = write(&d, "short.csv", &short);
    let out = d.join("lengths.json");
    let (ok, _, err) = swirl(&["segment", &a, &b, "--out", &p(&out)]);
    assert!(ok, "{err}");
    let s: swirl_core::Segmentation = swirl_core::io::read_value(&out).unwrap();
    assert_eq!(s.lengths, vec![250, 50]);
    assert!(s.transitions[0].iter().all(|&t| t < 250) && s.transitions[1].iter().all(|&t| t < 50));
}

#[test]
fn inspect_prints_lengths_dims_and_ranges() {
    let (ok, out, err) = swirl(&["inspect", &fixture("lin-5x3-const")]);
    assert!(ok, "{err}");
    assert!(out.contains("5 demonstrations, 4 columns"), "{out}");
    assert!(out.contains("c0") && out.contains("(constant)"), "{out}");
    assert!(out.contains("lengths: min"), "{out}");
    let (ok, _, err) = swirl(&["inspect"]);
    assert!(!ok && err.contains("no demonstration given"), "{err}");
}

/// A segmentation in which no region survives pruning is written (it is
/// valid) but never silently: one warning line says so and names the
/// settings that decide it, without `--verbose`.
#[test]
fn no_region_is_said_on_stderr() {
    let dir = tmp("no-region");
    let out = dir.join("seg.json");
    let (ok, stdout, err) = swirl(&[
        "segment",
        &fixture("lin-5x3-noisecol"),
        "--out",
        &p(&out),
        "--plain",
    ]);
    assert!(ok, "{err}");
    assert!(stdout.starts_with("0 regions"), "{stdout}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("swirl: warning: no region") && err.contains("5 of the 5 demonstrations"),
        "{err}"
    );
    let seg: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(seg["regions"].as_array().map(Vec::len), Some(0));
    // With regions, nothing is printed on stderr unless asked.
    let (ok, _, err) = swirl(&["segment", &fixture("lin-5x3-noisecol"), "--out", &p(&out)]);
    assert!(ok && err.is_empty(), "{err}");
}

/// A number of regions the seed decides is said on stderr without
/// `--verbose` and kept in `diagnostics.warnings`: the committed Acrobot
/// demonstrations with their preset, where the seed ensemble's three runs
/// find 3, 4 and 1 regions (`docs/SEGMENTATION.md`, *Limits*); a stable
/// case says nothing.
#[test]
fn an_unstable_number_of_regions_is_said() {
    let d = tmp("unstable");
    let demos = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/demos/acrobot")
        .display()
        .to_string();
    let out = d.join("seg.json");
    let (ok, _, err) = swirl(&["segment", &demos, "--preset", "acrobot", "--out", &p(&out)]);
    assert!(ok, "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].starts_with("swirl: warning: unstable number of regions")
            && lines[0].contains("3 / 4 / 1"),
        "{err}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["regions"].as_array().unwrap().len(), 3);
    let w = v["diagnostics"]["warnings"].as_array().unwrap();
    assert!(w.iter().any(|m| {
        m.as_str()
            .unwrap()
            .starts_with(swirl_segment::UNSTABLE_COUNT)
    }));

    let out = d.join("stable.json");
    let (ok, _, err) = swirl(&["segment", &fixture("lin-3x2"), "--out", &p(&out)]);
    assert!(ok, "{err}");
    assert!(!err.contains("unstable"), "{err}");
}

/// `--set FIELD=VALUE` sets one field of the parameters on top of the
/// preset and the other flags (the output's `diagnostics.params` says so,
/// and the result is the one of a parameters file with that field); an
/// unknown field or a value of the wrong type is one line and a non-zero
/// exit, with no output written.
#[test]
fn set_changes_one_field_and_rejects_what_is_not_one() {
    let d = tmp("set");
    let demos = fixture("lin-5x3");
    let out = d.join("set.json");
    let (ok, _, err) = swirl(&[
        "segment",
        &demos,
        "--merge-threshold",
        "5",
        "--set",
        "merge_threshold=3.2",
        "--set",
        "pause_min_steps=null",
        "--set",
        "time_split=always",
        "--out",
        &p(&out),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let prm = &v["diagnostics"]["params"];
    assert_eq!(prm["merge_threshold"], serde_json::json!(3.2));
    assert!(prm["pause_min_steps"].is_null());
    assert_eq!(prm["time_split"], serde_json::json!("always"));
    // The same parameters from a file give the same segmentation.
    let file = d.join("params.json");
    std::fs::write(&file, serde_json::to_string(prm).unwrap()).unwrap();
    let out2 = d.join("file.json");
    let (ok, _, err) = swirl(&["segment", &demos, "--params", &p(&file), "--out", &p(&out2)]);
    assert!(ok, "{err}");
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&out2).unwrap()
    );
    for (arg, says) in [
        ("no_such_field=1", "`no_such_field` is not a field"),
        ("merge_threshold=abc", "invalid --set `merge_threshold=abc`"),
        ("merge_threshold", "expected FIELD=VALUE"),
        ("window=0", "window"),
    ] {
        let bad = d.join("bad.json");
        let (ok, _, err) = swirl(&["segment", &demos, "--set", arg, "--out", &p(&bad)]);
        assert!(!ok, "{arg}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(says), "{arg}: {err}");
        assert!(!bad.exists(), "{arg}");
    }
}

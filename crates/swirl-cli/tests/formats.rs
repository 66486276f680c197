//! The demonstration formats through the binary: the same demonstrations as
//! CSV files, as an `.npz` written by numpy and as a LeRobot-layout Parquet
//! file written by pyarrow (`fixtures/formats/make.py`) give the same
//! segmentation, byte for byte apart from the `sources` it records.
mod common;
use common::swirl;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

/// Run `swirl segment` on `demos` (plus `extra`); the output file's text.
fn segment(dir: &Path, name: &str, demos: &[String], extra: &[&str]) -> String {
    let out = dir.join(name);
    let mut args: Vec<String> = vec!["segment".into()];
    args.extend(demos.iter().cloned());
    args.extend(["--out".into(), p(&out), "--seed".into(), "7".into()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stdout, stderr) = swirl(&args);
    assert!(ok, "swirl {args:?} failed: {stderr}");
    assert!(
        stdout.contains("from 5 demonstrations (384 steps)"),
        "{stdout}"
    );
    std::fs::read_to_string(&out).unwrap()
}

/// The text with its `"sources": [...]` block cut out, and that block's strings.
fn split_sources(text: &str) -> (String, Vec<String>) {
    let start = text.find("\n  \"sources\": [").expect("a sources field");
    let end = start + 1 + text[start + 1..].find("\n  ]").expect("end of sources") + 4;
    let block = &text[start..end];
    let sources = block
        .lines()
        .skip(2)
        .filter_map(|l| l.trim().trim_end_matches(',').strip_prefix('"'))
        .map(|s| s.trim_end_matches('"').to_string())
        .collect();
    (format!("{}{}", &text[..start], &text[end..]), sources)
}

#[test]
fn csv_npz_and_parquet_give_the_same_segmentation() {
    let dir = common::tmp("formats", "same");
    let csv_dir = root().join("fixtures/synthetic/lin-5x3");
    let formats = root().join("fixtures/formats");
    let a = segment(&dir, "csv.json", &[p(&csv_dir)], &[]);
    let b = segment(&dir, "npz.json", &[p(&formats.join("lin-5x3.npz"))], &[]);
    let c = segment(
        &dir,
        "parquet.json",
        &[p(&formats.join("lin-5x3.parquet"))],
        &["--column", "observation.state"],
    );
    // The default column is LeRobot's `observation.state`.
    let d = segment(
        &dir,
        "parquet-default.json",
        &[p(&formats.join("lin-5x3.parquet"))],
        &[],
    );
    let (a, sa) = split_sources(&a);
    let (b, sb) = split_sources(&b);
    let (c, sc) = split_sources(&c);
    let (d, _) = split_sources(&d);
    assert!(a.contains("\"regions\""), "{a}");
    assert_eq!(a, b, "the .npz segmentation differs from the CSV one");
    assert_eq!(a, c, "the Parquet segmentation differs from the CSV one");
    assert_eq!(c, d);
    assert_eq!(sa.len(), 5);
    for i in 0..5 {
        assert!(sa[i].ends_with(&format!("demo_{i:02}.csv")), "{}", sa[i]);
        assert!(
            sb[i].ends_with(&format!("lin-5x3.npz[demo_{i:02}]")),
            "{}",
            sb[i]
        );
        assert!(
            sc[i].ends_with(&format!("lin-5x3.parquet[episode {i}]")),
            "{}",
            sc[i]
        );
    }
}

/// Fails with one line on stderr containing every needle; writes nothing.
fn fails(args: &[&str], out: &Path, needles: &[&str]) {
    let (ok, _, stderr) = swirl(args);
    assert!(!ok, "swirl {args:?} should fail");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "`{n}` not in: {stderr}");
    }
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn bad_inputs_fail_with_one_line_and_write_nothing() {
    let dir = common::tmp("formats", "bad");
    let out = dir.join("seg.json");
    let o = p(&out);
    let formats = root().join("fixtures/formats");
    let parquet = p(&formats.join("lin-5x3.parquet"));
    fails(
        &[
            "segment",
            &parquet,
            "--out",
            &o,
            "--column",
            "observation.image",
        ],
        &out,
        &[
            "lin-5x3.parquet",
            "missing column `observation.image`",
            "episode_index",
        ],
    );
    let csv = p(&root().join("fixtures/synthetic/lin-5x3"));
    fails(
        &[
            "segment",
            &csv,
            "--out",
            &o,
            "--column",
            "observation.state",
        ],
        &out,
        &[
            "demo_00.csv",
            "only Parquet files have a state column",
            "observation.state",
        ],
    );
    fails(
        &["inspect", &p(&formats.join("lin-5x3.npz")), "--column", "x"],
        &out,
        &["lin-5x3.npz", "(this is a .npz file)"],
    );
    // An .npy of the wrong rank, and one with a NaN.
    let flat = dir.join("flat.npy");
    std::fs::write(&flat, npy("(2,)", &[1.0, 2.0])).unwrap();
    fails(
        &["segment", &p(&flat), "--out", &o],
        &out,
        &["flat.npy", "expected a 2-D array", "shape (2,)"],
    );
    let nan = dir.join("nan.npy");
    std::fs::write(&nan, npy("(1, 2)", &[1.0, f64::NAN])).unwrap();
    fails(
        &["segment", &p(&nan), "--out", &o],
        &out,
        &["nan.npy", "row 0, column 1 (`x1`): value NaN is not finite"],
    );
}

/// An `.npy` file of little-endian doubles with the given shape.
fn npy(shape: &str, data: &[f64]) -> Vec<u8> {
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    for v in data {
        bytes.extend(v.to_le_bytes());
    }
    bytes
}

#[test]
fn inspect_reads_every_format() {
    let formats = root().join("fixtures/formats");
    for f in ["lin-5x3.npz", "lin-5x3.parquet"] {
        let (ok, stdout, stderr) = swirl(&["inspect", &p(&formats.join(f))]);
        assert!(ok, "{stderr}");
        assert!(
            stdout.starts_with("5 demonstrations, 2 columns: x0, x1"),
            "{stdout}"
        );
    }
    // A directory picks up .npz and .parquet files too.
    let (ok, stdout, stderr) = swirl(&["inspect", &p(&formats)]);
    assert!(ok, "{stderr}");
    assert!(stdout.starts_with("10 demonstrations"), "{stdout}");
}

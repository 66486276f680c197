//! Acceptance on the committed synthetic fixtures: with default parameters
//! Phase I finds the true number of sub-goals and matches the true switch
//! times with F1 ≥ 0.9 on every case.
use std::path::{Path, PathBuf};

use swirl_core::{as_dyn, io};
use swirl_segment::synthetic::Truth;
use swirl_segment::{SegmentParams, TscSegmenter, score};

const MIN_F1: f64 = 0.9;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/synthetic")
}

#[test]
fn every_fixture_case_is_segmented_correctly() {
    let root = fixtures();
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("fixtures/synthetic exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    assert!(
        cases.len() >= 10,
        "expected at least 10 fixture cases, found {}",
        cases.len()
    );
    let seg = TscSegmenter::new(SegmentParams::default()).unwrap();
    println!("| case | demos | columns | true k | found k | precision | recall | F1 |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut failures = Vec::new();
    for dir in &cases {
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let truth: Truth = io::read_value(&root.join(format!("{name}.truth.json"))).unwrap();
        let demos = io::read_demos(std::slice::from_ref(dir)).unwrap();
        assert_eq!(demos.len(), truth.switches.len(), "{name}");
        let s = seg.run(&as_dyn(&demos)).unwrap();
        s.check_against(&as_dyn(&demos)).unwrap();
        let lens: Vec<usize> = demos.iter().map(swirl_core::Demonstration::len).collect();
        let sc = score::score(&s.transitions, &truth.switches, &lens);
        println!(
            "| {name} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} |",
            demos.len(),
            s.columns.len(),
            truth.subgoals,
            s.len(),
            sc.precision,
            sc.recall,
            sc.f1
        );
        if sc.f1 < MIN_F1 || s.len() != truth.subgoals {
            failures.push(format!(
                "{name}: k {} vs {}, F1 {:.3}",
                s.len(),
                truth.subgoals,
                sc.f1
            ));
        }
    }
    assert!(failures.is_empty(), "failing cases: {failures:?}");
}

#[test]
fn fixtures_match_their_generator() {
    // The committed files are what the documented command writes.
    let root = fixtures();
    for case in swirl_segment::synthetic::fixture_specs() {
        let truth: Truth = io::read_value(&root.join(format!("{}.truth.json", case.name))).unwrap();
        let g = swirl_segment::synthetic::generate(&case.spec).unwrap();
        assert_eq!(truth.switches, g.switches, "{}", case.name);
        assert_eq!(truth.spec.as_ref(), Some(&case.spec), "{}", case.name);
    }
}

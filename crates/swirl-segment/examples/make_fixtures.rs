//! Write the synthetic fixture suite: one folder per case with its
//! demonstrations (`<case>/demo_00.csv`, ..) and the ground truth beside it
//! (`<case>.truth.json`), so that the folder itself can be handed to
//! `swirl segment` (a directory stands for every demonstration file in it).
//!
//! ```text
//! cargo run --release -p swirl-segment --example make_fixtures -- fixtures/synthetic
//! ```
//!
//! Values are written with 6 decimals; the cases are defined by
//! `swirl_segment::synthetic::fixture_specs()`.
use std::fmt::Write as _;
use std::path::PathBuf;

use swirl_core::Demonstration;
use swirl_segment::synthetic::{Dynamics, Truth, fixture_specs, generate};

fn main() {
    let out: PathBuf = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fixtures/synthetic".into())
        .into();
    for case in fixture_specs() {
        let dir = out.join(case.name);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).expect("remove old case");
        }
        std::fs::create_dir_all(&dir).expect("create case folder");
        let g = generate(&case.spec).expect("valid spec");
        for (i, d) in g.demos.iter().enumerate() {
            let cols = d.columns().expect("named columns");
            let mut s = cols.join(",");
            s.push('\n');
            for t in 0..d.len() {
                let row: Vec<String> = d.state(t).iter().map(|v| format!("{v:.6}")).collect();
                let _ = writeln!(s, "{}", row.join(","));
            }
            std::fs::write(dir.join(format!("demo_{i:02}.csv")), s).expect("write demo");
        }
        let truth = Truth {
            subgoals: case.spec.subgoals,
            switches: g.switches.clone(),
            nonlinear: case.spec.dynamics == Dynamics::Arc,
            spec: Some(case.spec.clone()),
        };
        let text = serde_json::to_string_pretty(&truth).expect("truth json");
        std::fs::write(out.join(format!("{}.truth.json", case.name)), text + "\n")
            .expect("write truth");
        println!(
            "{}: {} demos, {} sub-goals",
            dir.display(),
            g.demos.len(),
            case.spec.subgoals
        );
    }
}

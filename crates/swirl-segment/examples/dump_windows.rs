//! Write the window features of the benchmark data sets as CSV, for the
//! scikit-learn side-by-side (`tools/bench_segment.py`).
//!
//! ```text
//! cargo run --release -p swirl-segment --example dump_windows -- /tmp/swirl-bench-windows
//! ```
use std::fmt::Write as _;

use swirl_core::as_dyn;
use swirl_segment::synthetic::bench_demos;
use swirl_segment::{SegmentParams, TscSegmenter};

fn main() {
    let dir = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/swirl-bench-windows".into()),
    );
    std::fs::create_dir_all(&dir).expect("output folder");
    let seg = TscSegmenter::new(SegmentParams::default()).expect("params");
    for (name, n, t, p) in [("5x200x4", 5, 200, 4), ("20x1000x6", 20, 1000, 6)] {
        let demos = bench_demos(n, t, p, 1);
        let (f, d) = seg.window_features(&as_dyn(&demos)).expect("features");
        let mut s = String::new();
        for row in f.chunks(d) {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
            let _ = writeln!(s, "{}", cells.join(","));
        }
        let path = dir.join(format!("{name}.csv"));
        std::fs::write(&path, s).expect("write");
        println!("{}: {} windows x {d}", path.display(), f.len() / d);
    }
}

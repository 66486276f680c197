//! Segmentation files (Phase I output, read by `swirl reward` and the
//! experiment engine): JSON or RON through `swirl_core::io::from_str`.
//!
//! The first byte picks the format (even: JSON, odd: RON). A file that
//! parses must write back and read back equal; it is then checked against
//! demonstrations of the lengths and dimension it records (as `swirl
//! reward` does) and, when it fits them, its segments are cut and the
//! model-free reward learner runs on it. None of it may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::io::{Format, from_str, to_string};
use swirl_core::{Demonstration, Segmentation, Trajectory, TransitionRegion, as_dyn};
use swirl_reward::{QuadraticLearner, QuadraticParams};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let format = if pick % 2 == 0 {
        Format::Json
    } else {
        Format::Ron
    };
    let Ok(s) = from_str::<Segmentation>(text, format, "fuzz") else {
        return;
    };
    let written = to_string(&s, format).unwrap();
    let back: Segmentation = from_str(&written, format, "fuzz").unwrap();
    assert_eq!(back, s);

    for r in &s.regions {
        let c = r.center().to_vec();
        assert!(r.contains(&c));
        assert!(r.distance(&c) >= 0.0);
        let _ = r.contains_at(&c, 0);
    }
    // Demonstrations the file could describe: the recorded lengths (else
    // one step past the last transition), the regions' dimension.
    let dim = s.regions.first().map_or(1, |r| r.dim());
    if dim > 8 || s.transitions.len() > 8 {
        return;
    }
    let mut demos = Vec::new();
    for (i, tr) in s.transitions.iter().enumerate() {
        let len = s
            .lengths
            .get(i)
            .copied()
            .unwrap_or_else(|| tr.iter().max().map_or(1, |&t| t.saturating_add(1)));
        if len == 0 || len > 64 {
            return;
        }
        let states: Vec<f64> = (0..len * dim)
            .map(|k| ((k * 31 + i * 7) % 5) as f64)
            .collect();
        let cols = (0..dim).map(|j| format!("x{j}")).collect();
        demos.push(Trajectory::new(cols, states, None).unwrap());
    }
    let dd = as_dyn(&demos);
    if s.check_against(&dd).is_ok() {
        for i in 0..demos.len() {
            let ranges = s.segment_ranges(i);
            assert_eq!(ranges.len(), s.regions.len());
            for r in ranges {
                assert!(r.start < r.end && r.end <= demos[i].len());
            }
        }
        if let Ok(learner) = QuadraticLearner::new(QuadraticParams::default()) {
            let _ = learner.learn_rewards(&dd, &s);
        }
        let _ = s.marginal(&[0]);
    }
});

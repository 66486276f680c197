//! Demonstration readers: CSV, JSON and RON (`swirl_core::io::parse_demo`).
//!
//! The first byte picks the format (mod 3: CSV, JSON, RON); the rest is the
//! file's bytes, read as a file would be (not UTF-8 is an I/O error, so it is
//! skipped). Parsing must return a demonstration or an error, never panic; a
//! demonstration read from JSON or RON must write back and read back equal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::Demonstration;
use swirl_core::io::{Format, check_same_columns, demo_to_csv, from_str, parse_demo, to_string};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let format = [Format::Csv, Format::Json, Format::Ron][pick as usize % 3];
    let Ok(t) = parse_demo(text, format, "fuzz") else {
        return;
    };
    assert!(t.len() > 0 && t.dim() > 0);
    for i in 0..t.len() {
        assert_eq!(t.state(i).len(), t.dim());
        assert!(t.state(i).iter().all(|v| v.is_finite()));
        let _ = t.action(i);
    }
    check_same_columns(&[t.clone(), t.clone()]).unwrap();
    let _ = demo_to_csv(&t);
    if format != Format::Csv {
        let written = to_string(&t, format).unwrap();
        let back: swirl_core::Trajectory = from_str(&written, format, "fuzz").unwrap();
        assert_eq!(back.data(), t.data());
        assert_eq!(back.actions(), t.actions());
        assert_eq!(back.columns(), t.columns());
    }
});

//! Binary demonstration readers: `.npy`, `.npz` and LeRobot Parquet
//! (`swirl_core::io::{parse_npy, parse_npz, parse_parquet}`).
//!
//! The first byte picks the reader (mod 3); the rest is the file's bytes.
//! Each must return demonstrations or an error, never panic (the Parquet
//! reader turns a panic inside the `parquet` crate into an error, so the
//! panic hook here only keeps that caught panic from aborting; a panic that
//! escapes a reader still aborts the run). Every demonstration read is
//! non-empty, rectangular and finite, and writes back and reads back equal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::Demonstration;
use swirl_core::io::{
    DEFAULT_STATE_COLUMN, npy_bytes, npz_bytes, parse_npy, parse_npz, parse_parquet,
};

fn check(t: &swirl_core::Trajectory) {
    assert!(t.len() > 0 && t.dim() > 0);
    for i in 0..t.len() {
        assert_eq!(t.state(i).len(), t.dim());
        assert!(t.state(i).iter().all(|v| v.is_finite()));
    }
}

fuzz_target!(|data: &[u8]| {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| std::panic::set_hook(Box::new(|_| {})));
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    match pick % 3 {
        0 => {
            if let Ok(t) = parse_npy(rest, "fuzz.npy") {
                check(&t);
                let back = parse_npy(&npy_bytes(&t).unwrap(), "back.npy").unwrap();
                assert_eq!(back.data(), t.data());
            }
        }
        1 => {
            if let Ok(ts) = parse_npz(rest, "fuzz.npz") {
                for t in &ts {
                    check(t);
                }
                let names: Vec<String> = (0..ts.len()).map(|i| format!("arr_{i}")).collect();
                let arrays: Vec<(&str, &dyn Demonstration)> = names
                    .iter()
                    .zip(&ts)
                    .map(|(n, t)| (n.as_str(), t as &dyn Demonstration))
                    .collect();
                if let Ok(bytes) = npz_bytes(&arrays) {
                    let back = parse_npz(&bytes, "back.npz").unwrap();
                    assert_eq!(back.len(), ts.len());
                    for (a, b) in back.iter().zip(&ts) {
                        assert_eq!(a.data(), b.data());
                    }
                }
            }
        }
        _ => {
            if let Ok(ts) = parse_parquet(rest.to_vec(), "fuzz.parquet", DEFAULT_STATE_COLUMN) {
                for t in &ts {
                    check(t);
                }
            }
        }
    }
});

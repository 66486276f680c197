//! Helpers shared by the end-to-end tests of the `swirl` binary.
#![allow(dead_code)]
use std::path::PathBuf;
use std::process::Command;

/// Run `swirl` with `args`: (success, stdout, stderr).
pub fn swirl(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_swirl"))
        .args(args)
        .output()
        .expect("run swirl");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh, empty temporary directory for one test of one test file.
pub fn tmp(area: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swirl-{area}-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

//! Embeds the shipped experiment files (`envs/*.ron` of the repository)
//! and the demonstration fixtures they name into the `swirl-lab` library,
//! and so into the `swirl` binary: an installed binary runs `swirl
//! experiment NAME` without the source tree.
//!
//! The files are read from this crate's `shipped/` directory: in the
//! repository, `shipped/envs` and `shipped/fixtures/demos` are links to the
//! repository's `envs/` and `fixtures/demos/`; the published package (and
//! the Python source distribution, which carries this crate) holds copies
//! of them, so every build embeds the same files.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo")).join("shipped.rs");
    let root = manifest.join("../..");
    let in_repo = root
        .join("crates/swirl-lab")
        .canonicalize()
        .ok()
        .zip(manifest.canonicalize().ok())
        .is_some_and(|(a, b)| a == b);
    println!(
        "cargo::rustc-env=SWIRL_SOURCE_HASH={}",
        source_hash(&root, &manifest, in_repo)
    );
    let shipped = manifest.join("shipped");
    let envs = shipped.join("envs");
    let mut files: Vec<(String, PathBuf)> = vec![];
    if envs.is_dir() {
        println!("cargo::rerun-if-changed={}", envs.display());
        let mut rons: Vec<PathBuf> = std::fs::read_dir(&envs)
            .expect("envs/ is readable")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "ron"))
            .collect();
        rons.sort();
        let mut dirs: Vec<String> = vec![];
        for p in &rons {
            let text = std::fs::read_to_string(p).expect("experiment file is readable");
            let name = p.file_name().unwrap().to_string_lossy();
            files.push((format!("envs/{name}"), p.clone()));
            for d in fixture_dirs(&text) {
                if let Some(v) = virtual_join("envs", &d)
                    && !dirs.contains(&v)
                {
                    dirs.push(v);
                }
            }
        }
        for v in dirs {
            let dir = shipped.join(&v);
            if !dir.is_dir() {
                continue; // reported at run time, naming the experiment
            }
            println!("cargo::rerun-if-changed={}", dir.display());
            let mut demo_files: Vec<PathBuf> = std::fs::read_dir(&dir)
                .expect("fixture directory is readable")
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.extension()
                            .is_some_and(|x| x == "csv" || x == "json" || x == "ron")
                })
                .collect();
            demo_files.sort();
            for f in demo_files {
                let name = f.file_name().unwrap().to_string_lossy().into_owned();
                files.push((format!("{v}/{name}"), f));
            }
        }
    }
    let mut code = format!(
        "/// Whether the build found the shipped files (`shipped/envs`) to embed.\n\
         pub const EMBEDS_FILES: bool = {};\n\
         /// Built-in files: (virtual path, contents), sorted by path.\n\
         pub static FILES: &[(&str, &str)] = &[\n",
        envs.is_dir()
    );
    files.sort();
    for (v, p) in &files {
        let abs = p.canonicalize().expect("embedded file exists");
        let _ = writeln!(
            code,
            "    ({v:?}, include_str!({:?})),",
            abs.display().to_string()
        );
    }
    code.push_str("];\n");
    write_if_changed(&out, &code);
}

/// The `dir` of every `Fixture(...)` in an experiment file (outside `//` comments).
fn fixture_dirs(text: &str) -> Vec<String> {
    let mut dirs = vec![];
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let Some(at) = code.find("Fixture") else {
            continue;
        };
        let rest = &code[at..];
        let Some(d) = rest.find("dir:") else { continue };
        let rest = &rest[d + 4..];
        let Some(q) = rest.find('"') else { continue };
        let rest = &rest[q + 1..];
        if let Some(end) = rest.find('"') {
            dirs.push(rest[..end].to_string());
        }
    }
    dirs
}

/// `base/rel` with `.` and `..` resolved, `None` if it leaves the root.
fn virtual_join(base: &str, rel: &str) -> Option<String> {
    let mut parts: Vec<&str> = base.split('/').filter(|s| !s.is_empty()).collect();
    for c in rel.split('/') {
        match c {
            "" | "." => {}
            ".." => {
                parts.pop()?;
            }
            c => parts.push(c),
        }
    }
    Some(parts.join("/"))
}

fn write_if_changed(path: &Path, text: &str) {
    if std::fs::read_to_string(path).is_ok_and(|t| t == text) {
        return;
    }
    std::fs::write(path, text).expect("OUT_DIR is writable");
}

/// FNV-1a 64 over the sources that determine an experiment's results: in
/// the repository, every `.rs` file under the `src/` of swirl-core,
/// swirl-segment, swirl-reward, swirl-policy, swirl-envs and swirl-lab
/// (paths and contents, in name order); outside it, this crate's own
/// sources and version. A results directory computed by another build is
/// then recomputed instead of reused (docs/EXPERIMENTS.md).
fn source_hash(root: &Path, manifest: &Path, in_repo: bool) -> String {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let dirs: Vec<PathBuf> = if in_repo {
        [
            "swirl-core",
            "swirl-segment",
            "swirl-reward",
            "swirl-policy",
            "swirl-envs",
            "swirl-lab",
        ]
        .iter()
        .map(|c| root.join("crates").join(c).join("src"))
        .collect()
    } else {
        vec![manifest.join("src")]
    };
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(std::env::var("CARGO_PKG_VERSION")
        .unwrap_or_default()
        .as_bytes());
    for d in &dirs {
        println!("cargo::rerun-if-changed={}", d.display());
        let mut files = Vec::new();
        walk(d, &mut files);
        for f in files {
            let rel = f.strip_prefix(root).unwrap_or(&f);
            eat(rel.to_string_lossy().as_bytes());
            eat(&std::fs::read(&f).unwrap_or_default());
        }
    }
    format!("{h:016x}")
}

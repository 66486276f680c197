//! The experiment files and demonstration fixtures built into the binary
//! (by `build.rs`, from `shipped/envs/*.ron` and the fixture directories
//! they name: links to the repository's `envs/` and `fixtures/demos/`, and
//! copies of them in the published package), addressed by virtual paths such as
//! `envs/gridworld.ron` and `fixtures/demos/gridworld/demo-00.csv`.
use swirl_core::io::{self, Format};
use swirl_core::{Error, Result, Trajectory};

include!(concat!(env!("OUT_DIR"), "/shipped.rs"));

/// The text of the built-in file at `path`.
pub fn file(path: &str) -> Option<&'static str> {
    FILES
        .binary_search_by(|(p, _)| (*p).cmp(path))
        .ok()
        .map(|i| FILES[i].1)
}

/// The names of the built-in experiments (`envs/NAME.ron`), sorted.
pub fn experiment_names() -> Vec<String> {
    FILES
        .iter()
        .filter_map(|(p, _)| p.strip_prefix("envs/")?.strip_suffix(".ron"))
        .filter(|n| !n.contains('/'))
        .map(str::to_string)
        .collect()
}

/// The built-in experiment file `envs/NAME.ron`.
pub fn experiment(name: &str) -> Option<&'static str> {
    file(&format!("envs/{name}.ron"))
}

/// `base/rel` with `.` and `..` resolved; `None` if it climbs above the root
/// or is absolute.
pub fn join(base: &str, rel: &str) -> Option<String> {
    if rel.starts_with('/') {
        return None;
    }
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

/// The demonstrations of the built-in directory `dir`, in name order.
/// `None` if no demonstration file of that directory is built in.
pub fn demos(dir: &str) -> Option<Result<Vec<Trajectory>>> {
    let prefix = format!("{}/", dir.trim_end_matches('/'));
    let files: Vec<&(&str, &str)> = FILES
        .iter()
        .filter(|(p, _)| {
            p.strip_prefix(&prefix)
                .is_some_and(|rest| !rest.contains('/'))
        })
        .collect();
    if files.is_empty() {
        return None;
    }
    let read = || -> Result<Vec<Trajectory>> {
        let mut out = Vec::with_capacity(files.len());
        for (p, text) in files {
            let src = format!("built-in {p}");
            let format = Format::from_path(std::path::Path::new(p))
                .ok_or_else(|| Error::input(&src, "unknown demonstration format"))?;
            out.push(io::parse_demo(text, format, &src)?);
        }
        io::check_same_columns(&out)?;
        Ok(out)
    };
    Some(read())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_are_sorted_for_lookup() {
        assert!(FILES.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn join_resolves_parent_components() {
        assert_eq!(
            join("envs", "../fixtures/demos/gridworld").as_deref(),
            Some("fixtures/demos/gridworld")
        );
        assert_eq!(join("envs", "./a/./b/").as_deref(), Some("envs/a/b"));
        assert_eq!(join("envs", "../../x"), None);
        assert_eq!(join("envs", "/abs"), None);
    }

    #[test]
    fn every_built_in_experiment_finds_its_fixture() {
        // Every build with `shipped/` (the repository, the published package,
        // the Python source distribution) embeds every shipped experiment
        // file; each fixture directory it names is built in and parses.
        let names = experiment_names();
        assert_eq!(names.is_empty(), !EMBEDS_FILES, "{names:?}");
        if EMBEDS_FILES {
            assert!(names.iter().any(|n| n == "gridworld"), "{names:?}");
        }
        for n in &names {
            let text = experiment(n).unwrap();
            let file: crate::spec::ExperimentFile = io::from_str(text, Format::Ron, n).unwrap();
            if let crate::spec::Demonstrations::Fixture { dir, .. } = &file.demonstrations {
                let v = join("envs", dir).unwrap();
                let d = demos(&v).unwrap_or_else(|| panic!("{n}: {v} not built in"));
                assert!(!d.unwrap().is_empty(), "{n}");
            }
        }
    }
}

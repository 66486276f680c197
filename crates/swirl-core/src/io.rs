//! Reading and writing demonstrations and phase outputs.
//!
//! Demonstration files (see `docs/FORMATS.md`):
//! - **CSV**: a header row naming the columns, one row per time step, an
//!   optional integer `action` column. Cells are separated by commas (or `;`
//!   or tabs, sniffed from the header); blank lines and lines starting with
//!   `#` are skipped.
//! - **JSON** / **RON**: `{columns: [..], states: [[..], ..], actions: [..]}`
//!   (`actions` optional).
//! - **NumPy**: `.npy` (one 2-D array, one demonstration) and `.npz` (one
//!   demonstration per array, in stored order, named by key).
//! - **Parquet** (feature `parquet`): the LeRobot layout, one row per frame,
//!   one demonstration per episode.
//!
//! A directory stands for the demonstration files it holds (any of those
//! extensions), in name order. Every error names the file and, where it can,
//! the line. Every write goes to a temporary file renamed into place, so a
//! failed run never leaves a partial output looking complete.
use std::path::{Path, PathBuf};

use serde::{Serialize, de::DeserializeOwned};

use crate::demo::{Demonstration, Trajectory};
use crate::error::{Error, Result};

mod csv_reader;
mod numpy;
#[cfg(feature = "parquet")]
mod parquet;
pub use csv_reader::{demo_to_csv, parse_csv_demo, sniff_delimiter};
pub use numpy::{
    check_demo_shape, default_columns, demo_from_array, npy_bytes, npz_bytes, parse_npy, parse_npz,
    read_npy, read_npz, write_npy, write_npz,
};
#[cfg(feature = "parquet")]
pub use parquet::{parquet_bytes, parse_parquet, read_parquet, write_parquet};

/// Serialization format of a phase output or demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values (demonstrations and curves only).
    Csv,
    /// JSON.
    Json,
    /// Rusty Object Notation.
    Ron,
}

impl Format {
    /// The format a path's extension names, if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(Format::Csv),
            "json" => Some(Format::Json),
            "ron" => Some(Format::Ron),
            _ => None,
        }
    }
    /// Parse a `--format` value.
    pub fn parse(s: &str) -> Option<Format> {
        match s.to_ascii_lowercase().as_str() {
            "csv" => Some(Format::Csv),
            "json" => Some(Format::Json),
            "ron" => Some(Format::Ron),
            _ => None,
        }
    }
}

/// Write `bytes` to `path` atomically: a temporary file beside it, then a rename.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Serialize a value as JSON or RON text.
pub fn to_string<T: Serialize>(value: &T, format: Format) -> Result<String> {
    match format {
        Format::Json => {
            serde_json::to_string_pretty(value).map_err(|e| Error::Invalid(e.to_string()))
        }
        Format::Ron => ron_options()
            .to_string_pretty(value, ron::ser::PrettyConfig::default())
            .map_err(|e| Error::Invalid(e.to_string())),
        Format::Csv => Err(Error::Invalid(
            "this output cannot be written as CSV".into(),
        )),
    }
}

/// Parse JSON or RON text; errors carry `source:line:column`.
pub fn from_str<T: DeserializeOwned>(text: &str, format: Format, source: &str) -> Result<T> {
    match format {
        // A check of the parsed value (`try_from`) reports no position
        // (line 0): the message then names the file only.
        Format::Json => serde_json::from_str(text).map_err(|e| Error::Input {
            file: source.to_string(),
            line: (e.line() > 0).then_some(e.line()),
            message: if e.line() > 0 {
                format!(
                    "column {}: {}",
                    e.column(),
                    strip_json_position(&e.to_string())
                )
            } else {
                strip_json_position(&e.to_string())
            },
        }),
        Format::Ron => ron_options().from_str(text).map_err(|e| Error::Input {
            file: source.to_string(),
            line: Some(e.span.start.line),
            message: format!("column {}: {}", e.span.start.col, e.code),
        }),
        Format::Csv => Err(Error::input(source, "expected a JSON or RON file")),
    }
}

fn strip_json_position(s: &str) -> String {
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s.to_string(),
    }
}

/// Write a value as JSON or RON (format from `format`, else the extension), atomically.
pub fn write_value<T: Serialize>(path: &Path, value: &T, format: Option<Format>) -> Result<()> {
    let format = format.or_else(|| Format::from_path(path)).ok_or_else(|| {
        Error::input(
            path.display().to_string(),
            "cannot tell the format: use a .json or .ron extension or --format",
        )
    })?;
    let mut text = to_string(value, format)?;
    text.push('\n');
    atomic_write(path, text.as_bytes())
}

/// Read a JSON or RON value, format from the extension.
pub fn read_value<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let src = path.display().to_string();
    let format = match Format::from_path(path) {
        Some(f @ (Format::Json | Format::Ron)) => f,
        _ => return Err(Error::input(&src, "expected a .json or .ron file")),
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    from_str(&text, format, &src)
}

/// The file formats a demonstration can be read from, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemoFormat {
    /// `.csv` (also `;`- or tab-separated; see [`parse_csv_demo`]).
    Csv,
    /// `.json`.
    Json,
    /// `.ron`.
    Ron,
    /// `.npy`: one 2-D array, one demonstration.
    Npy,
    /// `.npz`: one demonstration per array.
    Npz,
    /// `.parquet`: LeRobot layout, one demonstration per episode (needs the
    /// `parquet` feature).
    Parquet,
}

impl DemoFormat {
    /// Every format, in the order messages list them.
    pub const ALL: [DemoFormat; 6] = [
        DemoFormat::Csv,
        DemoFormat::Json,
        DemoFormat::Ron,
        DemoFormat::Npy,
        DemoFormat::Npz,
        DemoFormat::Parquet,
    ];

    /// The format a path's extension names (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<DemoFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        DemoFormat::ALL.into_iter().find(|f| f.extension() == ext)
    }

    /// The extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            DemoFormat::Csv => "csv",
            DemoFormat::Json => "json",
            DemoFormat::Ron => "ron",
            DemoFormat::Npy => "npy",
            DemoFormat::Npz => "npz",
            DemoFormat::Parquet => "parquet",
        }
    }
}

const KNOWN_EXTENSIONS: &str = ".csv, .json, .ron, .npy, .npz or .parquet";

/// Options of [`read_demos_with`] and [`read_demo_file`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct ReadOptions {
    /// The list column holding the state in a Parquet file (default
    /// [`DEFAULT_STATE_COLUMN`]). Only Parquet files have such a column:
    /// naming one for another format is an error.
    pub column: Option<String>,
}

impl ReadOptions {
    /// Choose the Parquet state column.
    pub fn with_column(mut self, column: impl Into<String>) -> Self {
        self.column = Some(column.into());
        self
    }
}

/// The Parquet column read as the state when none is chosen (LeRobot's name).
pub const DEFAULT_STATE_COLUMN: &str = "observation.state";

/// Read the demonstrations one file holds: one for CSV, JSON, RON and
/// `.npy`; one per array for `.npz`; one per episode for Parquet.
pub fn read_demo_file(path: &Path, options: &ReadOptions) -> Result<Vec<Trajectory>> {
    let src = path.display().to_string();
    let format = DemoFormat::from_path(path).ok_or_else(|| {
        Error::input(
            &src,
            format!("unknown demonstration format: expected {KNOWN_EXTENSIONS}"),
        )
    })?;
    if let Some(c) = &options.column
        && format != DemoFormat::Parquet
    {
        return Err(Error::input(
            &src,
            format!(
                "the state column `{c}` was chosen, but only Parquet files have a state column to choose (this is a .{} file)",
                format.extension()
            ),
        ));
    }
    let text = || std::fs::read_to_string(path).map_err(|e| Error::io(path, e));
    Ok(match format {
        DemoFormat::Csv => vec![parse_demo(&text()?, Format::Csv, &src)?],
        DemoFormat::Json => vec![parse_demo(&text()?, Format::Json, &src)?],
        DemoFormat::Ron => vec![parse_demo(&text()?, Format::Ron, &src)?],
        DemoFormat::Npy => vec![read_npy(path)?],
        DemoFormat::Npz => read_npz(path)?,
        DemoFormat::Parquet => read_parquet_file(path, options)?,
    })
}

#[cfg(feature = "parquet")]
fn read_parquet_file(path: &Path, options: &ReadOptions) -> Result<Vec<Trajectory>> {
    read_parquet(
        path,
        options.column.as_deref().unwrap_or(DEFAULT_STATE_COLUMN),
    )
}

#[cfg(not(feature = "parquet"))]
fn read_parquet_file(path: &Path, _options: &ReadOptions) -> Result<Vec<Trajectory>> {
    Err(Error::input(
        path.display().to_string(),
        "this build cannot read Parquet: swirl-core was built without its `parquet` feature",
    ))
}

/// Read a file holding exactly one demonstration (any format, by extension).
pub fn read_demo(path: &Path) -> Result<Trajectory> {
    let mut demos = read_demo_file(path, &ReadOptions::default())?;
    if demos.len() != 1 {
        return Err(Error::input(
            path.display().to_string(),
            format!(
                "holds {} demonstrations where one was expected",
                demos.len()
            ),
        ));
    }
    Ok(demos.remove(0))
}

/// Parse one demonstration from its text (`source` names it in errors and
/// becomes its [`Demonstration::source`]).
pub fn parse_demo(text: &str, format: Format, source: &str) -> Result<Trajectory> {
    if text.trim().is_empty() {
        return Err(Error::input(source, "empty file"));
    }
    let t: Trajectory = match format {
        Format::Csv => return parse_csv_demo(text, source),
        f => from_str(text, f, source)?,
    };
    if t.is_empty() {
        return Err(Error::input(source, "no states"));
    }
    Ok(t.with_source(source))
}

/// Check that demonstrations share their columns (the first one's); the
/// error names the first that differs.
pub fn check_same_columns(demos: &[Trajectory]) -> Result<()> {
    for i in 1..demos.len() {
        same_columns(&demos[0], &demos[i])?;
    }
    Ok(())
}

fn same_columns(first: &Trajectory, d: &Trajectory) -> Result<()> {
    if first.column_names() == d.column_names() {
        return Ok(());
    }
    Err(Error::input(
        d.source(),
        format!(
            "columns [{}] differ from [{}] of {}",
            d.column_names().join(","),
            first.column_names().join(","),
            first.source()
        ),
    ))
}

/// Write one demonstration (format by extension: `.csv`, `.json`, `.ron`,
/// or `.npy`, which keeps the states only), atomically.
pub fn write_demo(path: &Path, d: &dyn Demonstration) -> Result<()> {
    match DemoFormat::from_path(path) {
        Some(DemoFormat::Csv) => atomic_write(path, demo_to_csv(d).as_bytes()),
        Some(DemoFormat::Json) => write_value(path, &Trajectory::from_demo(d), Some(Format::Json)),
        Some(DemoFormat::Ron) => write_value(path, &Trajectory::from_demo(d), Some(Format::Ron)),
        Some(DemoFormat::Npy) => write_npy(path, d),
        _ => Err(Error::input(
            path.display().to_string(),
            "cannot write one demonstration in this format: expected .csv, .json, .ron or .npy",
        )),
    }
}

/// Expand paths: a directory stands for its demonstration files in name order.
pub fn expand_demo_paths(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| Error::io(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && DemoFormat::from_path(f).is_some())
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(Error::input(
                    p.display().to_string(),
                    format!("directory holds no demonstration files ({KNOWN_EXTENSIONS})"),
                ));
            }
            out.extend(files);
        } else if !p.exists() {
            return Err(Error::input(
                p.display().to_string(),
                "no such file or directory",
            ));
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Read demonstrations from files and directories, checking that there is
/// at least one and that all share the same columns.
pub fn read_demos(paths: &[PathBuf]) -> Result<Vec<Trajectory>> {
    read_demos_with(paths, &ReadOptions::default())
}

/// [`read_demos`] with options: files and directories (a directory stands
/// for its demonstration files in name order), each file giving one or more
/// demonstrations in its own order (see [`read_demo_file`]).
pub fn read_demos_with(paths: &[PathBuf], options: &ReadOptions) -> Result<Vec<Trajectory>> {
    if paths.is_empty() {
        return Err(Error::Invalid("no demonstration given".into()));
    }
    let files = expand_demo_paths(paths)?;
    let mut demos: Vec<Trajectory> = Vec::with_capacity(files.len());
    for f in &files {
        for d in read_demo_file(f, options)? {
            if let Some(first) = demos.first() {
                same_columns(first, &d)?;
            }
            demos.push(d);
        }
    }
    Ok(demos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_and_ron_errors_carry_lines() {
        let e = from_str::<Trajectory>(
            "{\n\"columns\": [\"x\"],\n\"states\": [[1.0], [1.0, 2.0]]\n}",
            Format::Json,
            "d.json",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("d.json:"), "{e}");
        let e = from_str::<Trajectory>(
            "(columns: [\"x\"],\n states: [[1.0], [oops]])",
            Format::Ron,
            "d.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("d.ron:2:"), "{e}");
        let t: Trajectory = from_str(
            "(columns: [\"x\"], states: [[1.0], [2.0]], actions: [0, 1])",
            Format::Ron,
            "d.ron",
        )
        .unwrap();
        assert_eq!(t.action(1), Some(1));
    }
}

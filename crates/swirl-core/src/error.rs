//! The error type shared by the phase traits.
//!
//! Phase crates keep their own error enums and convert them into [`Error`]
//! at the trait boundary, so a pipeline can report any phase's failure as
//! one line.
use std::fmt;

/// Result alias used throughout the toolkit's traits.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// An error any phase can report. Every variant displays as one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Bad input data: the file (or other source), the line if known, what is wrong.
    #[error("{}", Located { file, line: *line, message })]
    Input {
        /// File name or other description of where the data came from.
        file: String,
        /// 1-based line number, when the problem is on one line.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A parameter failed validation.
    #[error("invalid parameter `{name}`: {message}")]
    Param {
        /// Parameter name as the user spells it.
        name: String,
        /// What is expected.
        message: String,
    },
    /// Inputs that are individually valid but do not fit together.
    #[error("{0}")]
    Invalid(String),
    /// A numerical failure (singular matrix, divergence, non-finite value).
    #[error("numerical failure: {0}")]
    Numeric(String),
    /// An I/O failure on a named path.
    #[error("{path}: {source}")]
    Io {
        /// The path being read or written.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An error from a phase crate, already formatted as one line.
    #[error("{0}")]
    Phase(Box<dyn std::error::Error + Send + Sync>),
}

struct Located<'a> {
    file: &'a str,
    line: Option<usize>,
    message: &'a str,
}

impl fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file, line, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl Error {
    /// Bad input at a known line of a source.
    pub fn input_at(source: impl Into<String>, line: usize, message: impl Into<String>) -> Self {
        Error::Input {
            file: source.into(),
            line: Some(line),
            message: message.into(),
        }
    }
    /// Bad input in a source, not tied to one line.
    pub fn input(source: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input {
            file: source.into(),
            line: None,
            message: message.into(),
        }
    }
    /// A parameter error.
    pub fn param(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Param {
            name: name.into(),
            message: message.into(),
        }
    }
    /// An I/O error on a path.
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn input_error_is_one_line_with_location() {
        let e = Error::input_at("a.csv", 3, "expected 2 cells, found 3");
        assert_eq!(e.to_string(), "a.csv:3: expected 2 cells, found 3");
        let e = Error::input("a.csv", "empty file");
        assert_eq!(e.to_string(), "a.csv: empty file");
    }
    #[test]
    fn errors_are_send_sync() {
        fn check<T: Send + Sync>() {}
        check::<Error>();
    }
}

//! The error type of Phase I.

/// Everything that can go wrong in Phase I. Every variant displays as one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SegmentError {
    /// A parameter failed validation.
    #[error("invalid parameter `{name}`: {message}")]
    Param {
        /// Parameter name as the user spells it (the field name).
        name: &'static str,
        /// What is expected.
        message: String,
    },
    /// Bad input data, located at a source (file name) when known.
    #[error("{}{message}", if source_name.is_empty() { String::new() } else { format!("{source_name}: ") })]
    Input {
        /// Where the data came from (a file name), possibly empty.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A numerical failure (non-finite value, failed factorization).
    #[error("numerical failure: {0}")]
    Numeric(String),
}

impl SegmentError {
    /// `Ok` when `v` is positive and finite, else a parameter error naming `name`.
    pub(crate) fn require_positive(name: &'static str, v: f64) -> Result<(), SegmentError> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(SegmentError::param(
                name,
                format!("must be positive and finite, got {v}"),
            ))
        }
    }

    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        SegmentError::Param {
            name,
            message: message.into(),
        }
    }
    pub(crate) fn input(source_name: impl Into<String>, message: impl Into<String>) -> Self {
        SegmentError::Input {
            source_name: source_name.into(),
            message: message.into(),
        }
    }
}

impl From<SegmentError> for swirl_core::Error {
    fn from(e: SegmentError) -> Self {
        match e {
            SegmentError::Param { name, message } => swirl_core::Error::param(name, message),
            SegmentError::Input {
                source_name,
                message,
            } if !source_name.is_empty() => swirl_core::Error::input(source_name, message),
            SegmentError::Numeric(m) => swirl_core::Error::Numeric(m),
            other => swirl_core::Error::Phase(Box::new(other)),
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = SegmentError> = std::result::Result<T, E>;

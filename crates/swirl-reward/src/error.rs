//! The error type of Phase II.
use swirl_core::Error;

/// Everything that can go wrong while learning rewards. Every variant
/// displays as one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RewardError {
    /// A parameter failed validation.
    #[error("invalid parameter `{name}`: {message}")]
    Param {
        /// Parameter name as the user spells it.
        name: String,
        /// What is expected.
        message: String,
    },
    /// Inputs that do not fit together (dimensions, segmentation, model).
    #[error("{0}")]
    Invalid(String),
    /// A problem with one segment's data.
    #[error("segment {segment}: {message}")]
    Segment {
        /// 0-based segment index.
        segment: usize,
        /// What is wrong.
        message: String,
    },
    /// A numerical failure (singular covariance, non-finite value).
    #[error("numerical failure: {0}")]
    Numeric(String),
    /// MaxEnt-IRL was asked to run without a dynamics model.
    #[error(
        "MaxEnt-IRL needs a dynamics model of the domain; give one (e.g. `--model DOMAIN`) or use the model-free quadratic reward"
    )]
    NoModel,
    /// An error reported by swirl-core (segmentation check, model validation, I/O).
    #[error(transparent)]
    Core(#[from] Error),
}

impl RewardError {
    /// A parameter error.
    pub fn param(name: impl Into<String>, message: impl Into<String>) -> Self {
        RewardError::Param {
            name: name.into(),
            message: message.into(),
        }
    }
    /// A segment error.
    pub fn segment(segment: usize, message: impl Into<String>) -> Self {
        RewardError::Segment {
            segment,
            message: message.into(),
        }
    }
}

impl From<RewardError> for Error {
    fn from(e: RewardError) -> Self {
        match e {
            RewardError::Core(c) => c,
            RewardError::Param { name, message } => Error::Param { name, message },
            RewardError::Numeric(m) => Error::Numeric(m),
            RewardError::Invalid(m) => Error::Invalid(m),
            other => Error::Phase(Box::new(other)),
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = RewardError> = std::result::Result<T, E>;

//! The error type of this crate.

/// Everything that can go wrong while learning or loading a policy.
/// Every variant displays as one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// A parameter failed validation.
    #[error("invalid parameter `{name}`: {message}")]
    Param {
        /// Parameter name as the user spells it.
        name: &'static str,
        /// What is expected.
        message: String,
    },
    /// Inputs that are individually valid but do not fit together
    /// (environment, rewards, demonstrations, representation).
    #[error("{0}")]
    Invalid(String),
    /// Bad demonstration data, naming its source.
    #[error("{source_name}: {message}")]
    Input {
        /// Where the data came from (a file name or "demonstration i").
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A numerical failure (non-finite value, divergence).
    #[error("numerical failure: {0}")]
    Numeric(String),
    /// An error reported by swirl-core (budget validation, I/O).
    #[error("{0}")]
    Core(#[from] swirl_core::Error),
}

impl PolicyError {
    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        PolicyError::Param {
            name,
            message: message.into(),
        }
    }
}

impl From<PolicyError> for swirl_core::Error {
    fn from(e: PolicyError) -> Self {
        match e {
            PolicyError::Param { name, message } => swirl_core::Error::param(name, message),
            PolicyError::Invalid(m) => swirl_core::Error::Invalid(m),
            PolicyError::Input {
                source_name,
                message,
            } => swirl_core::Error::input(source_name, message),
            PolicyError::Numeric(m) => swirl_core::Error::Numeric(m),
            PolicyError::Core(e) => e,
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = PolicyError> = std::result::Result<T, E>;

//! The error type of the domains crate.

/// Everything that can go wrong when building, configuring or driving a domain.
/// Every variant displays as one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// A map file is malformed: `file:line: message`.
    #[error("{file}:{line}: {message}")]
    Map {
        /// Map file (or built-in map name).
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A map file as a whole is unusable (no start, no goal, unreadable).
    #[error("{file}: {message}")]
    MapFile {
        /// Map file (or built-in map name).
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {message}")]
    Param {
        /// Parameter name.
        name: String,
        /// What is expected.
        message: String,
    },
    /// `--set key=value` names a key the domain does not have.
    #[error("domain `{domain}` has no parameter `{key}`; valid keys: {valid}")]
    UnknownKey {
        /// Domain name.
        domain: String,
        /// The key given.
        key: String,
        /// Comma-separated valid keys.
        valid: String,
    },
    /// An unknown domain name.
    #[error(
        "unknown domain `{0}`; known domains: gridworld, gridworld2, two-bridges, pp-fo, pp-po, pp-transfer, acrobot, cutting"
    )]
    UnknownDomain(String),
    /// A state given to `set_state` does not fit the domain.
    #[error("{0}")]
    State(String),
    /// A demonstrator failed (planner found no path, domain needs a policy...).
    #[error("{0}")]
    Demo(String),
}

impl EnvError {
    /// A parameter error.
    pub fn param(name: impl Into<String>, message: impl Into<String>) -> Self {
        EnvError::Param {
            name: name.into(),
            message: message.into(),
        }
    }
}

impl From<EnvError> for swirl_core::Error {
    fn from(e: EnvError) -> Self {
        match e {
            EnvError::Map {
                file,
                line,
                message,
            } => swirl_core::Error::input_at(file, line, message),
            EnvError::MapFile { file, message } => swirl_core::Error::input(file, message),
            EnvError::Param { name, message } => swirl_core::Error::param(name, message),
            other => swirl_core::Error::Phase(Box::new(other)),
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = EnvError> = std::result::Result<T, E>;

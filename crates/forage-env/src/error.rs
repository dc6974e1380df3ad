//! The environment's one error type.
//!
//! Every variant's message is complete on its own (it names the file, option or
//! field and says what was expected), so a lower-level error it wraps is part of
//! the text, not a separate `source()`: printing the chain never says a thing twice.

/// What went wrong while building or loading part of the environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// A value out of range or inconsistent; the message names the field.
    #[error("{0}")]
    Invalid(String),
    /// A file could not be read.
    #[error("{what} `{path}`: {error}")]
    Read {
        /// What the file was for, e.g. "cannot read config".
        what: String,
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// A scenario TOML that does not parse or has unknown keys.
    #[error("{origin}: invalid config: {error}")]
    Toml {
        /// The file name (or other origin) of the text.
        origin: String,
        /// The parser's message (line, column, key).
        error: toml::de::Error,
    },
    /// A scenario given as JSON that does not parse or has unknown keys.
    #[error("{origin}: invalid config: {error}")]
    Json {
        /// Where the text came from.
        origin: String,
        /// The parser's message (key, line, column).
        error: serde_json::Error,
    },
    /// A rule base that does not parse or does not fit a robot controller.
    #[error("{origin}: {message}")]
    Rules {
        /// The FLL file (or other origin) of the text.
        origin: String,
        /// What is wrong with it.
        message: String,
    },
    /// A policy file that cannot drive the foraging task.
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
    /// A network that does not fit the task.
    #[error(transparent)]
    Mlp(#[from] crate::policy::MlpError),
    /// A message with the file or option it concerns put in front.
    #[error("{context}: {error}")]
    In {
        /// The file, option or field the error concerns.
        context: String,
        /// The error.
        error: Box<EnvError>,
    },
}

impl EnvError {
    /// This error with `context` (a file, option or field) put in front of its message.
    pub fn context(self, context: impl Into<String>) -> EnvError {
        EnvError::In {
            context: context.into(),
            error: Box::new(self),
        }
    }
}

impl From<crate::sim::ConfigError> for EnvError {
    fn from(e: crate::sim::ConfigError) -> EnvError {
        EnvError::Invalid(e.to_string())
    }
}

/// The environment's result type.
pub type Result<T, E = EnvError> = std::result::Result<T, E>;

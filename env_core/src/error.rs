//! The one error type of the core; the Python bindings map each kind to its own exception.

use std::path::PathBuf;

/// Everything that can go wrong in `env_core`, by kind.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A configuration value is missing, unknown or out of range; `field` is its dotted path.
    #[error("invalid config field `{field}`: {message}")]
    Config {
        /// Dotted path of the offending field, e.g. `lidar.beams`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A configuration key that no table of the schema has; `field` is its dotted path.
    #[error("unknown config field `{field}`: {allowed}")]
    UnknownField {
        /// Dotted path of the key given, e.g. `world.upsample`.
        field: String,
        /// The keys its table accepts.
        allowed: String,
    },
    /// A configuration document could not be parsed at all.
    #[error("cannot parse config {origin}: {message}")]
    ConfigSyntax {
        /// File path or scenario name the text came from.
        origin: String,
        /// The parser's explanation.
        message: String,
    },
    /// A named scenario or file does not exist.
    #[error("not found: {what}")]
    NotFound {
        /// The missing scenario or path, with the alternatives where known.
        what: String,
    },
    /// A map file exists but is malformed, empty or too large.
    #[error("map file {path}: {message}")]
    MapFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An action has the wrong shape, a non-finite value or an out-of-range index.
    #[error("invalid action: {0}")]
    Action(String),
    /// A robot (or world) index is out of range.
    #[error("{0}")]
    Index(String),
    /// A grid or buffer would not fit in memory: `bytes` were asked for `what`.
    #[error("cannot allocate {bytes} bytes for {what}: out of memory")]
    OutOfMemory {
        /// What was being allocated (e.g. "a 8000×8000 world").
        what: String,
        /// The size asked for.
        bytes: u64,
    },
    /// The call is not allowed in the simulator's current state (e.g. `step` before `reset`).
    #[error("{0}")]
    State(String),
    /// An operating-system error while reading or writing a file.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl CoreError {
    /// Shorthand for a [`CoreError::Config`].
    pub fn config(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Config { field: field.into(), message: message.into() }
    }
}

/// Result alias used across the core.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

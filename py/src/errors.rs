//! One mapping from core errors to Python exceptions, each kind its own class.

use env_core::CoreError;
use pyo3::create_exception;
use pyo3::exceptions::{
    PyFileNotFoundError, PyIndexError, PyMemoryError, PyOSError, PyRuntimeError, PyValueError,
};
use pyo3::PyErr;

create_exception!(
    frontier_gym._core,
    ConfigError,
    PyValueError,
    "A scenario value is unknown, missing or out of range; the message names the field."
);
create_exception!(
    frontier_gym._core,
    MapFileError,
    PyValueError,
    "A map file is malformed, empty or too large."
);
create_exception!(
    frontier_gym._core,
    ActionError,
    PyValueError,
    "An action has the wrong shape, a non-finite value or an out-of-range index."
);
create_exception!(
    frontier_gym._core,
    StateError,
    PyRuntimeError,
    "The call is not allowed now, e.g. step() before reset() or after the episode ended."
);

create_exception!(
    frontier_gym._core,
    InternalError,
    PyRuntimeError,
    "A bug in the simulator (a Rust panic), caught at the boundary; reset the environment."
);

/// Core errors as Python exceptions (orphan rule: a wrapper, converted with `?`).
pub struct Error(pub CoreError);

impl From<CoreError> for Error {
    fn from(e: CoreError) -> Self {
        Self(e)
    }
}

/// The longest run of non-space characters a message shows: a value someone typed (a key, a
/// path, a string) is cut there, so that no message echoes megabytes.
pub const MAX_WORD: usize = 120;

/// `text` on one line: control characters (a newline in a value someone typed) escaped, and
/// every word longer than [`MAX_WORD`] characters cut to its start and an ellipsis.
fn one_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len().min(4096));
    let mut word = 0;
    for c in text.chars() {
        if c == ' ' {
            word = 0;
            out.push(c);
            continue;
        }
        word += 1;
        if word < MAX_WORD {
            if c.is_control() {
                out.extend(c.escape_default());
            } else {
                out.push(c);
            }
        } else if word == MAX_WORD {
            out.push('…');
        }
    }
    out
}

impl From<Error> for PyErr {
    fn from(Error(e): Error) -> Self {
        let msg = one_line(&e.to_string());
        match e {
            CoreError::Config { .. }
            | CoreError::UnknownField { .. }
            | CoreError::ConfigSyntax { .. } => ConfigError::new_err(msg),
            CoreError::MapFile { .. } => MapFileError::new_err(msg),
            CoreError::Action(_) => ActionError::new_err(msg),
            CoreError::State(_) => StateError::new_err(msg),
            CoreError::Index(_) => PyIndexError::new_err(msg),
            CoreError::OutOfMemory { .. } => PyMemoryError::new_err(msg),
            CoreError::NotFound { .. } => PyFileNotFoundError::new_err(msg),
            CoreError::Io { .. } => PyOSError::new_err(msg),
        }
    }
}

/// Run `f`, turning a Rust panic into an [`InternalError`] (an `Exception`, unlike pyo3's
/// `PanicException`) instead of aborting or poisoning Python.
pub fn guard<T>(f: impl FnOnce() -> Result<T, CoreError>) -> Result<T, PyErr> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(|e| Error(e).into()),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(InternalError::new_err(format!(
                "internal error in the simulator: {what}; the environment must be reset"
            )))
        }
    }
}

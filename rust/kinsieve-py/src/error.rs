//! Core errors as Python exceptions, and the two exception classes a caller can catch by kind.
//!
//! `CheckpointError` and `ParameterError` are defined here, once, so that every layer (this
//! binding and the Python package, which re-exports them from `kinsieve.errors`) raises the
//! same classes. Both subclass `ValueError`: code that catches `ValueError` still catches them.

use kinsieve_core::Error;
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::{create_exception, intern};

// The module is the public home, so that tracebacks and reprs show `kinsieve.errors.…` and
// pickle finds the class there.
create_exception!(
    kinsieve.errors,
    CheckpointError,
    PyValueError,
    "A checkpoint that cannot be read: not a kinsieve checkpoint, of another format version \
     or kind, truncated or corrupted, or holding a state (or a spec) that no run can have. \
     The message says which. A ValueError."
);

create_exception!(
    kinsieve.errors,
    ParameterError,
    PyValueError,
    "A parameter out of its domain. The attribute ``parameter`` is its name as the caller \
     spells it (``\"phi0\"``, ``\"columns\"``); the message says what is allowed. A ValueError."
);

/// A `ParameterError` with `message` as its text and `parameter` set to `name`.
pub fn parameter_error(name: &str, message: impl Into<String>) -> PyErr {
    let err = ParameterError::new_err(message.into());
    Python::attach(
        |py| match err.value(py).setattr(intern!(py, "parameter"), name) {
            Ok(()) => err,
            Err(failed) => failed,
        },
    )
}

/// Newtype so the core's error can become a `PyErr` (orphan rule).
pub struct CoreError(pub Error);

impl From<Error> for CoreError {
    fn from(e: Error) -> Self {
        CoreError(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(CoreError(e): CoreError) -> PyErr {
        match &e {
            Error::InvalidParameter { name, .. } => parameter_error(name, e.to_string()),
            Error::Checkpoint { .. } => CheckpointError::new_err(e.to_string()),
            Error::TooLarge { .. } => PyMemoryError::new_err(e.to_string()),
            Error::Interrupted => PyKeyboardInterrupt::new_err(e.to_string()),
        }
    }
}

/// Convert a core result, preferring a Python error raised during the run (e.g. the
/// `KeyboardInterrupt` that stopped it, or an exception from a progress callback).
pub fn finish<T>(result: kinsieve_core::Result<T>, raised: Option<PyErr>) -> Result<T, PyErr> {
    match (result, raised) {
        (Err(Error::Interrupted), Some(err)) => Err(err),
        (r, _) => r.map_err(|e| CoreError(e).into()),
    }
}

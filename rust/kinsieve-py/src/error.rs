//! Core errors as Python exceptions.

use kinsieve_core::Error;
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyValueError};
use pyo3::PyErr;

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
            Error::InvalidParameter { .. } => PyValueError::new_err(e.to_string()),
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

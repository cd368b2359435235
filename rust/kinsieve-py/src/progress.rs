//! Between chunks of a detached computation: check for Ctrl-C and report progress.

use std::ops::ControlFlow;

use pyo3::prelude::*;

/// Carries an optional Python callback `progress(done, total)` into detached code and keeps
/// the first Python error raised there (KeyboardInterrupt included) for the caller to re-raise.
pub struct Bridge {
    callback: Option<Py<PyAny>>,
    /// The error that stopped the computation, if any.
    pub raised: Option<PyErr>,
}

impl Bridge {
    /// A bridge calling `callback` (if any) at every check.
    pub fn new(callback: Option<Py<PyAny>>) -> Bridge {
        Bridge {
            callback,
            raised: None,
        }
    }

    /// Attach briefly to the interpreter: handle signals, call the callback. `Break` stops the
    /// computation; the reason is kept in `raised`.
    pub fn check(&mut self, done: u64, total: u64) -> ControlFlow<()> {
        let outcome = Python::attach(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(callback) = &self.callback {
                callback.call1(py, (done, total))?;
            }
            Ok(())
        });
        match outcome {
            Ok(()) => ControlFlow::Continue(()),
            Err(err) => {
                self.raised = Some(err);
                ControlFlow::Break(())
            }
        }
    }
}

//! The one error type of the core. Messages say what to change.

use std::fmt;

/// Everything that can go wrong in the core, phrased for the person who called it.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its domain; `reason` says what is allowed.
    InvalidParameter {
        /// The parameter's name as the user spells it.
        name: &'static str,
        /// What is wrong and what would be accepted.
        reason: String,
    },
    /// The request would need more memory than is available (see [`crate::memory`]).
    TooLarge {
        /// What would be allocated.
        what: &'static str,
        /// The parameter to reduce, as the user spells it.
        reduce: &'static str,
        /// How many bytes it would take.
        bytes: u128,
        /// How many bytes were available when it was asked for.
        available: u128,
    },
    /// The caller's progress callback asked the run to stop.
    Interrupted,
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(name: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => write!(f, "{name}: {reason}"),
            Error::TooLarge {
                what,
                reduce,
                bytes,
                available,
            } => write!(
                f,
                "{what} would need {} but only {} of memory is available; reduce {reduce}",
                human_bytes(*bytes),
                human_bytes(*available)
            ),
            Error::Interrupted => write!(f, "the run was interrupted"),
        }
    }
}

impl std::error::Error for Error {}

/// Bytes as GiB (one decimal), or MiB below a GiB.
fn human_bytes(bytes: u128) -> String {
    let gib = bytes as f64 / (1u64 << 30) as f64;
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.0} MiB", gib * 1024.0)
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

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
    /// The request would need more memory than is sensible to allocate.
    TooLarge {
        /// What would be allocated.
        what: &'static str,
        /// How many bytes it would take.
        bytes: u128,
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

/// Largest allocation the core agrees to make in one piece (64 GiB); beyond it the
/// request is refused up front instead of failing deep inside the allocator.
pub const MAX_BYTES: u128 = 64 << 30;

/// Refuse a request of `bytes` bytes for `what` when it exceeds [`MAX_BYTES`].
pub fn check_size(what: &'static str, bytes: u128) -> Result<()> {
    if bytes > MAX_BYTES {
        Err(Error::TooLarge { what, bytes })
    } else {
        Ok(())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => write!(f, "{name}: {reason}"),
            Error::TooLarge { what, bytes } => write!(
                f,
                "{what} would need {:.1} GiB (limit {} GiB); use fewer rows, columns or records",
                *bytes as f64 / (1u64 << 30) as f64,
                MAX_BYTES >> 30
            ),
            Error::Interrupted => write!(f, "the run was interrupted"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

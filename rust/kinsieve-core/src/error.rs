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
    /// A checkpoint cannot be read: not one, another version or kind, truncated, corrupted,
    /// or holding a state no run can have; `reason` says which. Shown as `checkpoint: …`,
    /// the name the front ends give the saved state.
    Checkpoint {
        /// What is wrong with the checkpoint.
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
            Error::Checkpoint { reason } => write!(f, "checkpoint: {reason}"),
            Error::TooLarge {
                what,
                reduce,
                bytes,
                available,
            } => {
                let (need, have) = distinct_sizes(*bytes, *available);
                if bytes > available {
                    write!(
                        f,
                        "{what} would need {need} but only {have} of memory is available; \
                         reduce {reduce}"
                    )
                } else {
                    // the allocator said no although the figures said yes
                    write!(
                        f,
                        "{what} would need {need}, which the system refused although {have} \
                         of memory is available; reduce {reduce}"
                    )
                }
            }
            Error::Interrupted => write!(f, "the run was interrupted"),
        }
    }
}

impl std::error::Error for Error {}

/// Two sizes as [`human_bytes`] shows them, with as many more decimals as it takes for them
/// to differ (up to three), or as exact byte counts when even that shows one text twice.
fn distinct_sizes(bytes: u128, available: u128) -> (String, String) {
    for extra in 0..=3 {
        let (need, have) = (human_bytes(bytes, extra), human_bytes(available, extra));
        if need != have || bytes == available {
            return (need, have);
        }
    }
    (format!("{bytes} bytes"), format!("{available} bytes"))
}

/// Bytes as GiB (one decimal), or MiB below a GiB (none), with `extra` more decimals.
fn human_bytes(bytes: u128, extra: usize) -> String {
    let gib = bytes as f64 / (1u64 << 30) as f64;
    if gib >= 1.0 {
        format!("{gib:.*} GiB", 1 + extra)
    } else {
        format!("{:.*} MiB", extra, gib * 1024.0)
    }
}

/// A number as messages show it: the shortest text that reads back as the same `f64`, in
/// scientific notation below 1e-4 and from 1e16 on (as Python's `repr` does), where `{}`
/// would write every digit (`-1e-300` would be 300 zeros).
pub fn short(value: f64) -> Short {
    Short(value)
}

/// What [`short`] returns: displays its number in the short form.
#[derive(Debug, Clone, Copy)]
pub struct Short(f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = self.0;
        let scientific = format!("{value:e}");
        let exponent = scientific
            .split_once('e')
            .and_then(|(_, exponent)| exponent.parse::<i32>().ok());
        match exponent {
            Some(e) if value != 0.0 && !(-4..16).contains(&e) => f.write_str(&scientific),
            _ => write!(f, "{value}"),
        }
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    fn too_large(bytes: u128, available: u128) -> String {
        Error::TooLarge {
            what: "this run",
            reduce: "columns",
            bytes,
            available,
        }
        .to_string()
    }

    #[test]
    fn sizes_that_round_alike_get_the_digits_that_tell_them_apart() {
        // 1.397 and 1.388 GiB are both "1.4 GiB" to one decimal
        let message = too_large(1_500_000_000, 1_490_000_000);
        assert!(
            message.contains("would need 1.40 GiB but only 1.39 GiB of memory is available"),
            "{message}"
        );
        let message = too_large(1 << 30 | 3, 1 << 30);
        assert!(
            message.contains("1073741827 bytes but only 1073741824 bytes"),
            "{message}"
        );
        let message = too_large(100 << 20, 50 << 20);
        assert!(message.contains("100 MiB but only 50 MiB"), "{message}");
        assert!(message.ends_with("; reduce columns"), "{message}");
    }

    #[test]
    fn an_allocation_refused_despite_the_figures_says_so() {
        let message = too_large(100 << 20, 1 << 31);
        assert!(
            message.contains("100 MiB, which the system refused although 2.0 GiB"),
            "{message}"
        );
        assert!(message.ends_with("of memory is available; reduce columns"));
    }

    #[test]
    fn numbers_in_messages_are_short() {
        let shown = |v: f64| short(v).to_string();
        assert_eq!(shown(-1e-300), "-1e-300");
        assert_eq!(shown(1.5e300), "1.5e300");
        assert_eq!(shown(0.1), "0.1");
        assert_eq!(shown(-0.00012), "-0.00012");
        assert_eq!(shown(0.3 + 0.6), "0.8999999999999999");
        assert_eq!(shown(123456.0), "123456");
        assert_eq!(shown(1e16), "1e16");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(-0.0), "-0");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
        assert_eq!(shown(5e-324), "5e-324");
        for v in [-1e-300, 0.1, 0.3 + 0.6, 1e16, 5e-324, 7.25e-5] {
            assert_eq!(shown(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }
}

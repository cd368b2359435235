//! How much memory a request may take: the one check every allocation that grows with the
//! input passes before it happens, and fallible allocation as the second line of defence.
//!
//! The limit is what the process can really get, read when asked: on Linux the smaller of the
//! memory the kernel reports available (`MemAvailable` in `/proc/meminfo`) and what is left of
//! the address-space limit (`RLIMIT_AS`, the soft "Max address space" of `/proc/self/limits`,
//! minus the current `VmSize` of `/proc/self/status`). Where the system says neither,
//! [`FALLBACK_BYTES`] is the limit. Even a request that passes the check is allocated with
//! `try_reserve_exact`, so an allocator that still says no gives [`Error::TooLarge`], never an
//! abort.

use std::fs;

use crate::error::{Error, Result};

/// The limit where the system does not say how much memory is available (64 GiB).
pub const FALLBACK_BYTES: u128 = 64 << 30;

/// Bytes the process may still allocate, read from the system now.
pub fn available_bytes() -> u128 {
    let free = read_kib_field("/proc/meminfo", "MemAvailable:");
    let address_space = address_space_limit().map(|limit| {
        let used = read_kib_field("/proc/self/status", "VmSize:").unwrap_or(0);
        limit.saturating_sub(used)
    });
    [free, address_space]
        .into_iter()
        .flatten()
        .min()
        .unwrap_or(FALLBACK_BYTES)
}

/// Requests up to this size pass [`check_size`] without asking the system: reading its figures
/// costs three file reads, more than such an allocation, and small lattices are built by the
/// million in the statistical tests. They are still allocated fallibly.
pub const UNCHECKED_BYTES: u128 = 1 << 20;

/// Refuse a request of `bytes` bytes for `what` when it exceeds the memory available; the
/// error tells the caller to reduce the parameter `reduce`.
pub fn check_size(what: &'static str, reduce: &'static str, bytes: u128) -> Result<()> {
    if bytes <= UNCHECKED_BYTES {
        return Ok(());
    }
    let available = available_bytes();
    if bytes > available {
        Err(Error::TooLarge {
            what,
            reduce,
            bytes,
            available,
        })
    } else {
        Ok(())
    }
}

/// Refuse a request made of several parts that are alive together, `(parameter, bytes)` each,
/// when their sum exceeds the memory available; the error names the parameter of the largest
/// part.
pub fn check_total(what: &'static str, parts: &[(&'static str, u128)]) -> Result<()> {
    let total = parts.iter().map(|&(_, bytes)| bytes).sum();
    let reduce = parts
        .iter()
        .max_by_key(|&&(_, bytes)| bytes)
        .map_or("the size", |&(name, _)| name);
    check_size(what, reduce, total)
}

/// A vector of `len` default values, checked against the memory available and allocated
/// fallibly, so that running out of memory is an error rather than an abort.
pub fn zeroed_vec<T: Clone + Default>(
    what: &'static str,
    reduce: &'static str,
    len: usize,
) -> Result<Vec<T>> {
    filled_vec(what, reduce, len, T::default())
}

/// A vector of `len` copies of `value`, checked and allocated like [`zeroed_vec`].
pub fn filled_vec<T: Clone>(
    what: &'static str,
    reduce: &'static str,
    len: usize,
    value: T,
) -> Result<Vec<T>> {
    let mut out = empty_vec(what, reduce, len)?;
    out.resize(len, value);
    Ok(out)
}

/// A copy of `items`, checked and allocated like [`zeroed_vec`].
pub fn copied_vec<T: Clone>(
    what: &'static str,
    reduce: &'static str,
    items: &[T],
) -> Result<Vec<T>> {
    let mut out = empty_vec(what, reduce, items.len())?;
    out.extend_from_slice(items);
    Ok(out)
}

/// An empty vector with room for `len` values, checked and allocated like [`zeroed_vec`].
pub fn empty_vec<T>(what: &'static str, reduce: &'static str, len: usize) -> Result<Vec<T>> {
    let bytes = len as u128 * std::mem::size_of::<T>() as u128;
    check_size(what, reduce, bytes)?;
    let mut out = Vec::new();
    out.try_reserve_exact(len).map_err(|_| Error::TooLarge {
        what,
        reduce,
        bytes,
        available: available_bytes(),
    })?;
    Ok(out)
}

/// The soft address-space limit in bytes, `None` when unlimited or unknown.
pub(crate) fn address_space_limit() -> Option<u128> {
    let limits = fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line.trim_start_matches("Max address space")
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The value of a `Name:   123 kB` line of a `/proc` file, in bytes.
fn read_kib_field(path: &str, field: &str) -> Option<u128> {
    let text = fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    let kib: u128 = line[field.len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    Some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn available_memory_is_positive_and_bounded() {
        let available = available_bytes();
        assert!(available > 0);
        if cfg!(target_os = "linux") {
            let total = read_kib_field("/proc/meminfo", "MemTotal:").unwrap();
            assert!(available <= total, "{available} > MemTotal {total}");
        }
    }

    #[test]
    fn requests_beyond_the_available_memory_name_the_parameter_to_reduce() {
        let err = check_size("the records", "record_every", 1 << 80).unwrap_err();
        assert!(matches!(
            err,
            Error::TooLarge {
                reduce: "record_every",
                ..
            }
        ));
        assert!(err.to_string().contains("record_every"), "{err}");
        let err = check_total("this run", &[("columns", 1 << 80), ("height", 1)]).unwrap_err();
        assert!(err.to_string().contains("columns"), "{err}");
        assert!(check_total("this run", &[("columns", 1 << 10)]).is_ok());
    }

    #[test]
    fn fallible_vectors_are_zeroed_or_refused() {
        assert_eq!(zeroed_vec::<u64>("a test", "len", 3).unwrap(), vec![0; 3]);
        assert!(matches!(
            zeroed_vec::<u64>("a test", "len", usize::MAX / 8),
            Err(Error::TooLarge { .. })
        ));
    }
}

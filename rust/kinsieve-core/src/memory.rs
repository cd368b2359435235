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
use crate::lattice::Lattice;
use crate::observe::{record_count, BYTES_PER_GATE};
use crate::pool::{check_threads, resolved_threads, with_threads};
use crate::run::{tally_bytes, TALLY_BYTES};
use crate::simd::MAX_WIDTH;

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

/// Bytes per column word besides its `height` lattice words: the automaton's random stream
/// (32) and freeze state (16); rounded up.
const STATE_BYTES_PER_WORD: u128 = 64;

/// Bytes per bond: its height and probability (in the caller and in the core) and the
/// automaton's threshold and watch slot; rounded up.
const BYTES_PER_BOND: u128 = 96;

/// Bytes per recorded row of a run of `species` sizes: the core's count per bit plane and the
/// fraction every front end derives from it; with more than two species also the count of
/// each species and its fraction.
fn recorded_row_bytes(species: usize) -> u128 {
    match species as u128 {
        0..=2 => 16,
        s => 8 * (s - 1) + 16 * s,
    }
}

/// The size of an automaton run, for [`check_run`].
#[derive(Debug, Clone, Copy)]
pub struct RunSize {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub columns: usize,
    /// Steps planned.
    pub steps: u64,
    /// Steps between records.
    pub record_every: u64,
    /// Gates timed (0 for none).
    pub gates: usize,
    /// Whether the final lattice is handed back as `height × columns` bytes.
    pub keep_lattice: bool,
    /// Worker threads (`None`: rayon's global pool).
    pub threads: Option<usize>,
    /// Species of the lattice (2 for small and large); S − 1 bit planes per row.
    pub species: usize,
}

/// Refuse, before anything is allocated, a run whose lattice, automaton state, lockstep
/// copies, records, gates, chunk tallies and final lattice together exceed the memory
/// available; the error names the parameter behind the largest part. (The balanced
/// initialiser checks its own working memory.)
pub fn check_run(size: &RunSize) -> Result<()> {
    check_threads(size.threads)?;
    if address_space_limit().is_some() {
        // The run's workers reserve address space as they start: start them (the pool is kept
        // for the run) so that the limit's reading below counts them.
        with_threads(size.threads, || Ok(()))?;
    }
    let records = record_count(size.steps, size.record_every)? as u128;
    let words = Lattice::column_words_for(size.columns) as u128;
    let h = size.height as u128;
    let planes = size.species.max(2) as u128 - 1;
    let workers = resolved_threads(size.threads) as u128;
    // gates share bonds: at most height - 1 are watched
    let watched = size.gates.min(size.height.saturating_sub(1));
    let tally = tally_bytes(1, size.height, watched, size.record_every).max(TALLY_BYTES as u128);
    let tallies = words.min(4 * workers + 1);
    // every worker copies the group of column words it advances in lockstep (row-interleaved)
    let lockstep_copies = words.min(workers * MAX_WIDTH as u128) * 8 * h * planes;
    let final_lattice = if size.keep_lattice {
        h * size.columns as u128
    } else {
        0
    };
    check_total(
        "this run",
        &[
            (
                "columns or height",
                words * (8 * h * planes + STATE_BYTES_PER_WORD),
            ),
            ("columns or height", lockstep_copies),
            ("height", h * BYTES_PER_BOND),
            (
                "record_every",
                records * (h * recorded_row_bytes(size.species) + 16),
            ),
            ("the number of gates", size.gates as u128 * BYTES_PER_GATE),
            ("threads", tallies * tally * planes),
            ("columns", final_lattice),
        ],
    )
}

/// The soft address-space limit in bytes, `None` when unlimited or unknown.
fn address_space_limit() -> Option<u128> {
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
    fn run_sizes_count_every_part_and_name_the_largest() {
        let size = RunSize {
            height: 2,
            columns: 1 << 20,
            steps: 10,
            record_every: 1,
            gates: 0,
            keep_lattice: false,
            threads: Some(1),
            species: 2,
        };
        assert!(check_run(&size).is_ok());
        let many_records = RunSize {
            steps: 1 << 60,
            ..size
        };
        let err = check_run(&many_records).unwrap_err();
        assert!(err.to_string().contains("record_every"), "{err}");
        let many_columns = RunSize {
            columns: usize::MAX / 2,
            ..size
        };
        let err = check_run(&many_columns).unwrap_err();
        assert!(err.to_string().contains("columns"), "{err}");
        let too_many_threads = RunSize {
            threads: Some(1 << 20),
            ..size
        };
        assert!(matches!(
            check_run(&too_many_threads),
            Err(Error::InvalidParameter {
                name: "threads",
                ..
            })
        ));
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

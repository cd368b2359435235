//! The memory budget of an automaton run: what a run of a given size holds at once (lattice,
//! state, lockstep copies, records, gates, chunk tallies, the final lattice), checked with the
//! memory guard before anything is allocated. Above the run loop and the guard, so that the
//! guard itself depends on nothing but the system.

use crate::error::Result;
use crate::lattice::Lattice;
use crate::memory::{address_space_limit, check_total};
use crate::observe::{record_count, BYTES_PER_GATE};
use crate::pool::{check_threads, resolved_threads, with_threads};
use crate::run::{tally_bytes, TALLY_BYTES};
use crate::simd::MAX_WIDTH;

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
    /// Worker threads (`None`: one per core).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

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
}
